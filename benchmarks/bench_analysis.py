"""Analysis cost against simulation cost, side by side in one run (issue 4, item 6).

Runs the paper's tube (``workflows/tube.toml``: N = 225, 100 000 steps) with
``granwaves run``, then times ``granwaves.analysis`` on that run directory from its
in-run fields (``fields.npz``): wave speeds (both methods, block errors), the
flux-density curve with its bootstrap, the r scan, kinetic/dynamic. Printed:

  analysis / simulation        : numerical analysis (best of --repeats, warm) against
                                 the simulation's wall time (manifest ``wall_s``);
                                 the brief's budget is 5 %;
  analysis + figures / sim     : the same plus drawing flux_density.png and waves.png;
  CLI / simulation             : the whole ``granwaves analyze DIR --no-figures``
                                 command (Python start-up and imports included).

    python benchmarks/bench_analysis.py [--run-dir DIR] [--repeats 5] [--steps 100000]

With ``--run-dir`` an existing run is analysed (its manifest gives the simulation time).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


def _granwaves() -> list[str]:
    exe = BIN / "granwaves"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "granwaves"]


def simulate(out: Path, steps: int) -> float:
    """Run the paper's tube; return the simulation's wall time from the manifest."""
    spec = HERE.parent / "workflows" / "tube.toml"
    cmd = [*_granwaves(), "run", str(spec), "-o", str(out), "--quiet", "--no-plot"]
    cmd += ["--set", f"run.steps={steps}"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return float(json.loads((out / "manifest.json").read_text())["wall_s"])


def tube_arguments(description: str) -> argparse.Namespace:
    """--run-dir, --steps, --repeats: the options of the benchmarks timed on the tube."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--run-dir", type=Path, help="use this run instead of simulating")
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=5)
    return ap.parse_args()


def tube_run(args: argparse.Namespace, tmp: str) -> tuple[Path, float]:
    """The run to time and its simulation seconds: --run-dir's (from its manifest), else
    a fresh paper's tube in ``tmp``."""
    if args.run_dir:
        return args.run_dir, float(
            json.loads((args.run_dir / "manifest.json").read_text())["wall_s"]
        )
    run_dir = Path(tmp) / "tube"
    return run_dir, simulate(run_dir, args.steps)


def time_analysis(run_dir: Path, repeats: int) -> tuple[float, float]:
    """Best-of-``repeats`` seconds of the analysis, without and with the figures."""
    from granwaves.analysis.fieldsio import load_run
    from granwaves.analysis.figures import plot_flux_density, plot_waves
    from granwaves.analysis.pipeline import analyze_runs

    run = load_run(run_dir)
    analyze_runs([run])  # warm caches (numpy FFT plans, imports)
    plain, with_figs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            t0 = time.perf_counter()
            a = analyze_runs([run])
            t1 = time.perf_counter()
            plot_flux_density(a, Path(tmp) / "f.png")
            plot_waves(a.runs[0], Path(tmp) / "w.png")
            t2 = time.perf_counter()
            plain.append(t1 - t0)
            with_figs.append(t2 - t0)
    return min(plain), min(with_figs)


def time_cli(run_dir: Path, repeats: int) -> float:
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            cmd = [*_granwaves(), "analyze", str(run_dir), "-o", tmp, "--no-figures"]
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            out.append(time.perf_counter() - t0)
    return statistics.median(out)


def main() -> int:
    args = tube_arguments(__doc__.splitlines()[0])
    with tempfile.TemporaryDirectory() as tmp:
        run_dir, sim = tube_run(args, tmp)
        analysis, with_figs = time_analysis(run_dir, args.repeats)
        cli = time_cli(run_dir, max(1, args.repeats // 2))
    print(f"simulation (manifest wall_s)     {sim:8.3f} s")
    print(f"analysis (best of {args.repeats})           {analysis:8.3f} s")
    print(f"analysis + figures               {with_figs:8.3f} s")
    print(f"granwaves analyze --no-figures   {cli:8.3f} s (whole command)")
    print(f"analysis / simulation            {100 * analysis / sim:7.2f} %  (budget 5 %)")
    print(f"analysis + figures / simulation  {100 * with_figs / sim:7.2f} %")
    print(f"CLI / simulation                 {100 * cli / sim:7.2f} %")
    return 0 if analysis <= 0.05 * sim else 1


if __name__ == "__main__":
    raise SystemExit(main())
