"""The default run against plain LAMMPS, measured side by side in one run (issue 13).

Ratios printed (whole commands, start-up included, the paper's tube N = 225,
100 000 steps, dump and bins as the deck writes them):
  granwaves run / lmp            : ``granwaves run workflows/tube.toml`` with its pictures
                                   (density.png, velocity.png) against
                                   ``lmp -in deck.lmp`` on the same deck;
  granwaves run --no-plot / lmp  : the same without pictures.

The three variants alternate; each granwaves run is divided by the lmp run beside it
and the median of these paired ratios is printed with a bootstrap 95% interval (the
machine's speed drifts; pairing cancels the drift). Target: <= 1.10 with pictures
(aim 1.05).

    python benchmarks/bench_run.py [--steps 100000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


def timed(cmd: list[str], cwd: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    lmp, gw = str(BIN / "lmp"), str(BIN / "granwaves")
    spec = str(HERE.parent / "workflows" / "tube.toml")
    sets = ["--set", f"run.steps={args.steps}"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        subprocess.run(
            [gw, "deck", spec, "-o", str(tmp / "lmp"), *sets],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        variants = {
            "lmp -in deck.lmp": ([lmp, "-in", "deck.lmp", "-screen", "none"], tmp / "lmp"),
            "granwaves run": ([gw, "run", spec, "-o", str(tmp / "gw"), "--quiet", *sets], tmp),
            "granwaves run --no-plot": (
                [gw, "run", spec, "-o", str(tmp / "gwnp"), "--quiet", "--no-plot", *sets],
                tmp,
            ),
        }
        times: dict[str, list[float]] = {k: [] for k in variants}
        for _ in range(args.repeats):
            for name, (cmd, cwd) in variants.items():
                times[name].append(timed(cmd, cwd))
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"paper's tube N=225, {args.steps} steps, median of {args.repeats} alternating runs")
    for k, v in med.items():
        print(f"  {k:<24} {v:7.3f} s   (runs: {', '.join(f'{t:.2f}' for t in times[k])})")
    base = times["lmp -in deck.lmp"]
    for name, label in (("granwaves run", "(pictures)"), ("granwaves run --no-plot", "--no-plot ")):
        ratios = [a / b for a, b in zip(times[name], base, strict=True)]
        lo, hi = median_interval(ratios)
        print(
            f"granwaves run {label} / lmp : {statistics.median(ratios):.3f} "
            f"(median of the {len(ratios)} paired ratios; 95% interval {lo:.3f} ... {hi:.3f})"
        )


def median_interval(values: list[float], draws: int = 2000) -> tuple[float, float]:
    """A bootstrap 95% interval of the median (the machine's noise, not a model of it)."""
    rng = random.Random(0)
    meds = sorted(statistics.median(rng.choices(values, k=len(values))) for _ in range(draws))
    return meds[int(0.025 * draws)], meds[int(0.975 * draws) - 1]


if __name__ == "__main__":
    main()
