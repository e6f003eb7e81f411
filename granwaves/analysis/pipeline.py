"""Runs -> :class:`~granwaves.analysis.result.Analysis`: the analysis behind ``analyze``.

Per run (after dropping the transient, :data:`DEFAULT_SKIP` of the record, the same
default for ``granwaves waves``): validity (:mod:`.validity`), centre-of-mass velocity
with its error, flow regime, waves with block errors (:mod:`.waves`), the run's own
flux-density curve, and each wave's kinetic test (:mod:`.kinetic`). Over the runs of a
point: wave branches (:mod:`.branches`), the mean flow with its between-run error, the
fraction of runs in each regime, and the pooled flux-density curve with its consistency
test (the paper pools N = 150 ... 337, Fig. ``fig:fdtube``). Invalid runs are analysed
and listed, but excluded from branches, regimes' steady statistics and pooled curves.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from granwaves.analysis import NOT_ENOUGH_DATA, direction_of
from granwaves.analysis.branches import build_branches
from granwaves.analysis.character import characterise
from granwaves.analysis.components import track_components
from granwaves.analysis.equilibrium import from_bins, fundamental_diagram
from granwaves.analysis.fieldsio import Run, load_run
from granwaves.analysis.flux import (
    FluxDensityCurve,
    FluxOptions,
    flux_density_curve,
    flux_samples,
    residence_window,
)
from granwaves.analysis.identity import distinct_runs
from granwaves.analysis.kinetic import chord_slope, compare, judge
from granwaves.analysis.options import AnalysisOptions
from granwaves.analysis.physical_waves import build_waves, dispersion, split_tracked
from granwaves.analysis.provenance import options_record
from granwaves.analysis.regimes import (
    INVALID,
    REGIMES,
    flow_regime,
    stagnant_zones,
)
from granwaves.analysis.result import Analysis, FluxDensity, RunAnalysis, WaveTest, write_outputs
from granwaves.analysis.tracking import track_regions
from granwaves.analysis.validity import check_validity
from granwaves.analysis.wave_methods import column_methods
from granwaves.analysis.wavecore import NotEnoughData
from granwaves.analysis.waves import WaveResult, measure_waves
from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.rundir import read_manifest
from granwaves.stats import autocorrelation_time, block_mean, mean_over_runs


def density_contrast(fields: Fields) -> float:
    """Time-averaged standard deviation over bins of the density about each bin's mean."""
    n = fields.density
    if n.size == 0:
        return math.nan
    return float(np.nanmean(np.nanstd(n - n.mean(axis=0), axis=1)))


def own_curve(fields: Fields, label: str, opts: FluxOptions) -> FluxDensityCurve | None:
    """The run's own flux-density curve (None when no bin passes the filter)."""
    try:
        return flux_density_curve([flux_samples(fields, opts, label)], opts)
    except InputError:
        return None


def _wave_tests(
    fields: Fields,
    res: WaveResult,
    curve: FluxDensityCurve | None,
    flow: tuple[float, float | None],
    opts: AnalysisOptions,
) -> list[WaveTest]:
    """Each wave (strong ones, then weak candidates) judged by :func:`.kinetic.judge`."""
    strong = [w for w in res.waves if w["speed"] is not None]
    resolvable = opts.waves.max_bins_per_sample * fields.dy / fields.dt
    weak = [
        {"speed": c["speed"], "stderr": None, "method": c["method"]}
        for c in res.weak
        if abs(c["speed"]) <= resolvable  # a faster weak candidate is an aliased image
    ]
    if not strong and not weak:
        return []
    speeds = [float(w["speed"]) for w in strong + weak]
    chars = characterise(fields, speeds, opts.character)
    tangent = curve.slope_at(fields.mean_density()) if curve is not None else (None, None)
    chord_value, chord_err, states = chord_slope(fields, res.tau)
    chord = (chord_value, chord_err)
    record_s = fields.nt * fields.dt
    tests = []
    for rank, (w, c) in enumerate(zip(strong + weak, chars, strict=True)):
        is_weak = rank >= len(strong)
        each = {m.name: ({} if is_weak else w.get(m.name) or {}) for m in column_methods()}
        speed, err = float(w["speed"]), w["stderr"]
        vs_flow = compare(speed, err, *flow)
        vs_tan = compare(speed, err, *tangent)
        vs_chord = compare(speed, err, *chord)
        g, ge = c.growth_rate, c.growth_rate_stderr
        verdict, reasons = judge(vs_flow, vs_tan, vs_chord, g, ge, record_s)
        character = c.as_dict()
        character["correlation_verdict"] = character.pop("verdict")
        tests.append(
            WaveTest(
                direction=direction_of(speed),
                speed=speed,
                speed_err=err,
                method=w["method"],
                strength=1.0 / (1.0 + rank),
                weak=is_weak,
                method_speeds={m: (f.get("speed"), f.get("stderr")) for m, f in each.items()},
                methods_agree=w.get("agree"),
                vs_flow=vs_flow,
                vs_tangent=vs_tan,
                vs_chord=vs_chord,
                dilute_density=states.dilute if states else None,
                dense_density=states.dense if states else None,
                growth_rate=g if math.isfinite(g) else None,
                growth_rate_err=ge if math.isfinite(ge) else None,
                correlation=c.correlation if math.isfinite(c.correlation) else None,
                correlation_err=c.correlation_stderr
                if math.isfinite(c.correlation_stderr)
                else None,
                verdict=verdict,
                reasons=reasons,
                character=character,
            )
        )
    return tests


def analyze_run(run: Run, opts: AnalysisOptions | None = None) -> RunAnalysis:
    """One run: validity, mean flow, regime, waves and their kinetic tests."""
    opts = opts or AnalysisOptions()
    fields = run.fields.skip_transient(opts.skip)
    validity = check_validity(fields, run.model, run.manifest)
    v_cm = fields.cm_velocity()
    flow = block_mean(v_cm)
    tau_flow = autocorrelation_time(v_cm)
    regime = flow_regime(fields)
    if not validity.valid:
        regime = {
            **regime,
            "regime": INVALID,
            "regime_if_valid": regime.get("regime"),
            "reason": validity.invalid_reason,
        }
    curve = own_curve(fields, run.name, opts.flux)
    res: WaveResult | None = None
    tests: list[WaveTest] = []
    try:
        res = measure_waves(fields, opts.waves, fields_tau=tau_flow)
        status = reason = res.status
        tests = _wave_tests(fields, res, curve, (flow.mean, flow.err), opts)
    except NotEnoughData as exc:
        status = NOT_ENOUGH_DATA  # one word, in analysis.json and the sweep table alike
        # without the file name: the same run gives the same table row wherever it ran
        reason = f"{NOT_ENOUGH_DATA}: {str(exc).replace(f'{fields.source}: ', '', 1)}"
    slope, slope_err = curve.slope_at(fields.mean_density()) if curve else (None, None)
    tracking, components, patterns = _tracked(fields, res, opts)
    return RunAnalysis(
        label=run.name,
        path=str(run.path),
        fields_origin=run.fields_origin,
        engine=(run.manifest or {}).get("engine"),
        N=run.particle_count,
        skip=opts.skip,
        fields=fields,
        validity=validity,
        mean_flow=flow,
        tau_density=res.tau if res is not None else None,
        regime=regime,
        stagnant_zones=stagnant_zones(fields) if res is not None else None,
        density_contrast=density_contrast(fields),
        wave_status=status,
        wave_status_reason=reason,
        waves=res,
        tests=tests,
        curve=curve,
        flux_slope=slope,
        flux_slope_err=slope_err,
        slopes_by_degree=curve.slopes_by_degree(fields.mean_density()) if curve else {},
        tracking=tracking,
        dispersion=patterns,
        components=components,
    )


def _tracked(fields: Fields, res: WaveResult | None, opts: AnalysisOptions):
    """Dense/dilute regions tracked (:mod:`.tracking`) in the density and in each
    direction's component (:mod:`.components`), and the omega(k) patterns
    (:mod:`.physical_waves`) of a run whose waves were measured."""
    if res is None:
        return None, {}, []
    return (
        track_regions(fields, opts.tracking),
        track_components(fields, opts.tracking),
        dispersion(fields, opts.waves.fourier_snr),
    )


def _pooled_curve(
    runs: list[RunAnalysis], opts: FluxOptions
) -> tuple[FluxDensityCurve | None, list[str]]:
    notes = []
    samples = [flux_samples(r.fields, opts, r.label) for r in runs]
    if not all(s.filter_applied for s in samples) and not math.isinf(opts.r):
        missing = [s.label for s in samples if not s.filter_applied]
        notes.append(
            "steady-state filter not applied to "
            + ", ".join(missing)
            + ": no wall_fy/mass/gravity in the fields"
        )
    try:
        return flux_density_curve(samples, opts), notes
    except InputError as exc:
        notes.append(str(exc))
        return None, notes


def pooling_consistency(
    pooled: FluxDensityCurve, own: list[FluxDensityCurve | None], labels: list[str]
) -> dict:
    """Do the runs share one j(n)? chi2 of each run's group means against the pooled ones.

    The paper pools N = 150 ... 337 on the claim that "for the intermediate values of
    n_i all the systems give good estimates, which agree with each other"; this tests it.
    """
    chi2, dof, per = 0.0, 0, {}
    for label, c in zip(labels, own, strict=True):
        if c is None or pooled.n.size == 0:
            continue
        idx = np.clip(np.searchsorted(pooled.n, c.n), 0, pooled.n.size - 1)
        near = np.abs(pooled.n[idx] - c.n) < 1e-6 * (1 + c.n)
        if not np.any(near):
            continue
        z = (c.j[near] - pooled.j[idx[near]]) / c.err[near]
        chi2 += float((z * z).sum())
        dof += int(near.sum())
        per[label] = float((z * z).mean())
    return {"chi2_dof": chi2 / dof if dof else None, "groups": dof, "per_run_chi2_dof": per}


def _r_scan(runs: list[RunAnalysis], opts: AnalysisOptions) -> list[dict]:
    """Slope at each mean density for several thresholds r (the paper's check)."""
    rows = []
    for r in opts.r_scan:
        fo = replace(opts.flux, r=r, n_boot=min(opts.flux.n_boot, 200))
        curve, _ = _pooled_curve(runs, fo)
        row: dict = {"r": r if math.isfinite(r) else "inf"}
        if curve is not None and curve.fit is not None:
            row["kept_fraction"] = curve.kept_fraction
            row["slopes"] = [list(curve.slope_at(x.mean_density)) for x in runs]
        else:
            row["slopes"] = None
        rows.append(row)
    return rows


def flux_density(runs: list[RunAnalysis], opts: AnalysisOptions) -> FluxDensity:
    """Pooled curve of the valid runs, each run's own, and the consistency test."""
    valid = [r for r in runs if r.valid] or runs
    curve, notes = _pooled_curve(valid, opts.flux)
    result = FluxDensity(curve, [r.curve for r in runs], [r.label for r in runs], opts.flux, notes)
    if len(runs) > len(valid) or not all(r.valid for r in valid):
        result.notes.append(
            "invalid runs excluded from the pooled curve: "
            + ", ".join(r.label for r in runs if not r.valid)
        )
    if curve is not None:
        result.force_window_samples = [
            opts.flux.force_window or residence_window(r.fields) for r in valid
        ]
    result.r_sensitivity = _r_scan(valid, opts) if opts.r_scan else []
    if len(valid) > 1 and curve is not None:
        result.pooling = pooling_consistency(
            curve, [r.curve for r in valid], [r.label for r in valid]
        )
        if result.one_curve is False:
            result.notes.append(
                f"not one curve: the runs' curves differ (chi2/dof = "
                f"{result.pooling['chi2_dof']:.3g} against the pooled curve); each run is "
                "compared with its own curve's slope ('flux_slope')"
            )
        for r in valid:
            r.flux_slope_pooled, r.flux_slope_pooled_err = curve.slope_at(r.mean_density)
    return result


def regime_fractions(runs: list[RunAnalysis], failed: int = 0) -> dict[str, float]:
    """Fraction of runs in each regime (failed runs count as invalid)."""
    total = len(runs) + failed
    if total == 0:
        return {}
    counts = {k: 0 for k in REGIMES}
    for r in runs:
        key = r.regime.get("regime") or "undetermined"
        counts[key] = counts.get(key, 0) + 1
    counts[INVALID] += failed
    return {k: v / total for k, v in counts.items() if v}


def analyze_runs(
    runs: list[Run], opts: AnalysisOptions | None = None, failed: int = 0, equilibrium=None
) -> Analysis:
    """Analyse the runs of one point (seeds, replicas) or several pooled points.

    ``failed``: runs of the point that failed after starting (e.g. LAMMPS "Lost atoms");
    they count as invalid in the regime fractions. ``equilibrium``: the J(n) the tracked
    fronts are tested on (:mod:`.equilibrium`); default: the homogeneous states of
    these runs if they span three densities, else their steady-state bins.
    """
    opts = opts or AnalysisOptions()
    t0 = time.perf_counter()
    distinct = distinct_runs(runs)  # a run listed twice, linked or copied counts once
    runs = distinct.runs
    per_run = [analyze_run(r, opts) for r in runs]
    valid = [r for r in per_run if r.valid]
    record = float(np.mean([r.record_s for r in valid])) if valid else math.nan
    analysis = Analysis(
        runs=per_run,
        branches=build_branches(per_run, record),
        flux_density=flux_density(per_run, opts),
        mean_flow=mean_over_runs(
            [r.mean_flow.mean for r in valid], [r.mean_flow.err for r in valid]
        ),
        regime_fractions=regime_fractions(per_run, failed),
    )
    analysis.provenance = {
        "analysis_options": options_record(opts),
        "run_identity": {
            "duplicates_dropped": distinct.duplicates,
            "replica_groups": distinct.replica_groups,
        },
        "integrity": {str(r.path): r.integrity.to_json() for r in runs if r.integrity},
    }
    analysis.notices = distinct.notices + [
        f"{r.path}: analysed with modified files ({'; '.join(r.integrity.modified)})"
        for r in runs
        if r.integrity is not None and r.integrity.accepted
    ]
    set_waves(analysis, equilibrium)
    analysis.timing["analysis_s"] = time.perf_counter() - t0
    return analysis


def set_waves(analysis: Analysis, equilibrium=None) -> None:
    """One row per physical wave (:mod:`.physical_waves`), the fronts tested on
    ``equilibrium`` or the J(n) of the analysis' own runs (:func:`analyze_runs`)."""
    t0 = time.perf_counter()
    eq = equilibrium or fundamental_diagram(analysis.runs)
    eq = eq or from_bins(analysis.flux_density.pooled)
    analysis.equilibrium = eq
    analysis.waves, analysis.spectral_patterns = split_tracked(build_waves(analysis.runs, eq))
    analysis.timing["waves_s"] = time.perf_counter() - t0


def analyze_point(
    run_dirs: list[str | Path], opts: AnalysisOptions | None = None, accept_modified: bool = False
) -> Analysis:
    """The runs of one sweep point -> branches, mean flow (between-run error), regime
    fractions and growth rates. Directories of failed runs count as invalid; modified
    files are refused unless ``accept_modified`` (:mod:`granwaves.integrity`)."""
    runs, failed = [], 0
    for d in run_dirs:
        manifest = read_manifest(Path(d), strict=True)
        if manifest is not None and manifest.get("status") == "failed":
            failed += 1
            continue
        runs.append(load_run(d, accept_modified))
    return analyze_runs(runs, opts, failed)


def analyze_directory(
    run_dir: str | Path, figures: bool = True, opts: AnalysisOptions | None = None
) -> dict:
    """Analyze one run directory and write the outputs into it (used by ``sweep``).

    Bad input raises InputError; a run too short for a wave speed is not an error
    here: analysis.json says "not enough data" and the flux-density part is kept.
    """
    run = load_run(run_dir)
    return write_outputs(analyze_runs([run], opts), Path(run_dir), figures=figures)
