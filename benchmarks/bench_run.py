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
import subprocess
import sys
import tempfile
from pathlib import Path

from side_by_side import alternate, paired_median, print_medians

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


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
        times = alternate(variants, args.repeats)
    title = f"paper's tube N=225, {args.steps} steps, median of {args.repeats} alternating runs"
    print_medians(times, title)
    base = times["lmp -in deck.lmp"]
    for name, label in (("granwaves run", "(pictures)"), ("granwaves run --no-plot", "--no-plot ")):
        ratio, lo, hi = paired_median(times[name], base)
        print(
            f"granwaves run {label} / lmp : {ratio:.3f} "
            f"(median of the {len(base)} paired ratios; 95% interval {lo:.3f} ... {hi:.3f})"
        )


if __name__ == "__main__":
    main()
