"""Tracking + the physical-wave merge against the simulation, side by side in one run
(issue 23, item 4b).

Runs the paper's default tube (``workflows/tube.toml``: N = 225, 100 000 steps) with
``granwaves run``, then times, on that run's in-run fields (best of --repeats, warm):

  tracking                 : ``analysis.tracking.track_regions`` (Otsu threshold,
                             labels, links, track fits, both dense and dilute regions)
  components               : ``analysis.components.track_components`` (the up- and
                             down-going components' fan filter and their tracking)
  dispersion               : ``analysis.physical_waves.dispersion`` (omega(k) lines)
  merge                    : ``analysis.physical_waves.build_waves`` (per run and
                             across runs, kinetic front tests)
  tracks.png               : drawing the tracks over the density picture and the
                             components

and prints each against the simulation's wall time (manifest ``wall_s``); the budget of
tracking + components + dispersion + merge is 5 %.

    python benchmarks/bench_tracking.py [--run-dir DIR] [--repeats 5] [--steps 100000]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_analysis import tube_arguments, tube_run  # noqa: E402


def best(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> int:
    from granwaves.analysis import DEFAULT_SKIP
    from granwaves.analysis.components import track_components
    from granwaves.analysis.fieldsio import load_run
    from granwaves.analysis.physical_waves import build_waves, dispersion
    from granwaves.analysis.pipeline import analyze_runs
    from granwaves.analysis.tracking import track_regions
    from granwaves.analysis.tracking_plot import plot_tracks

    args = tube_arguments(__doc__.splitlines()[0])
    with tempfile.TemporaryDirectory() as tmp:
        run_dir, sim = tube_run(args, tmp)
        run = load_run(run_dir)
        fields = run.fields.skip_transient(DEFAULT_SKIP)
        analysis = analyze_runs([run])  # warm: imports, FFT plans
        eq = analysis.equilibrium
        t_track = best(lambda: track_regions(fields), args.repeats)
        t_comp = best(lambda: track_components(fields), args.repeats)
        t_disp = best(lambda: dispersion(fields), args.repeats)
        t_merge = best(lambda: build_waves(analysis.runs, eq), args.repeats)
        tr = analysis.runs[0].tracking
        parts = {d: (c.fields, c.tracking) for d, c in analysis.runs[0].components.items()}
        t_plot = best(
            lambda: plot_tracks(fields, tr, Path(tmp) / "t.png", components=parts), args.repeats
        )
    total = t_track + t_comp + t_disp + t_merge
    print(f"simulation (manifest wall_s)          {sim:8.3f} s")
    print(f"tracking (best of {args.repeats})               {t_track:8.4f} s")
    print(f"components (fan filter + tracking)    {t_comp:8.4f} s")
    print(f"dispersion omega(k)                   {t_disp:8.4f} s")
    print(f"physical-wave merge + front tests     {t_merge:8.4f} s")
    print(f"tracks.png                            {t_plot:8.4f} s")
    print(f"tracking + merge / simulation         {100 * total / sim:7.2f} %  (budget 5 %)")
    print(f"... with tracks.png                   {100 * (total + t_plot) / sim:7.2f} %")
    return 0 if total <= 0.05 * sim else 1


if __name__ == "__main__":
    raise SystemExit(main())
