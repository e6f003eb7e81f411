"""Analysis of run fields: wave speeds, the flux-density curve, kinetic vs dynamic.

After J. Lee, "Density waves in the flows of granular media", section "Waves without
static friction" (Fig. ``fig:fdtube``, Table ``table:vdense``) and the hopper section.

Modules (matplotlib is imported only by figures; dumps are binned by granwaves.dumpbins):

* :mod:`.fieldsio`   load and validate ``fields.npz`` / a run directory
* :mod:`.synthetic`  fields with known answers (tests, benchmarks)
* :mod:`.waves`      wave speeds by both methods, block errors, pairing, aliasing guard
* :mod:`.xcorr`      method 1: space-time correlation, slant stack, ridge tracking
* :mod:`.spectral`   method 2: 2-D Fourier phase velocities (phase steps if open)
* :mod:`.wavecore`   shared: options, fluctuations, time blocks, fan filter, the Wave record
* :mod:`.wave_methods`  the registry of wave-speed methods every output loops over
* :mod:`.flux`       steady-state filter, flux-density curve, fit, slope (eq. ``eq:kvel``)
* :mod:`.character`  kinetic or dynamic (correlation, contrast growth)
* fields from a LAMMPS dump: :class:`granwaves.dumpbins.DumpFields`, an MDAnalysis ``AnalysisBase``
* :mod:`.figures`    matplotlib figures (Agg)
* :mod:`.validity`   invalid runs: Hertz overlap at the impact speeds reached
* :mod:`.regimes`    steady / accelerating / static from v_cm(t) with its error
* :mod:`.kinetic`    tangent and chord slopes, kinetic / dynamic / advected verdicts
* :mod:`.branches`   waves grouped into branches across runs (seeds, replicas)
* :mod:`.tracking`   method 3: dense and dilute regions tracked (the paper's "slopes of
  high density regions"), births, deaths, splits, merges; ``tracking_plot``: tracks.png
* :mod:`.physical_waves`  one row per physical wave: omega(k) patterns, branches merged
* :mod:`.equilibrium`  J(n) of homogeneous states; the kinetic test of tracked fronts
* :mod:`.synthetic_fronts`  Lighthill-Whitham, advected, dynamic and rigid test classes
* :mod:`.longrun`    long-lived states: mean flow across seeds, change points
* :mod:`.pipeline`   runs -> :class:`.result.Analysis` (``analyze_runs``, ``analyze_point``)
* :mod:`.options`    :class:`~.options.AnalysisOptions`, the options of one analysis
* :mod:`.result`     the typed result, its one ``to_json`` and its files (``write_outputs``)
* :mod:`.tables`     ``branches.csv``, ``wave_speeds.csv``, ``flux_density.csv``, sweep columns
* statistics shared with the report and validate: :mod:`granwaves.stats`
"""

#: fraction of the record dropped as transient, by ``analyze`` and ``waves`` alike
DEFAULT_SKIP = 0.1

#: the wave status of a run too short for a wave speed (``wave_status_reason`` says why)
NOT_ENOUGH_DATA = "not enough data"


def direction_of(speed: float) -> str:
    """The one sign convention of every command (docs/design.md): speeds are lab-frame,
    positive up, and a wave is "up" if and only if its reported speed is > 0."""
    return "up" if speed > 0 else "down"
