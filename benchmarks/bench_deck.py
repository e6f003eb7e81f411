"""Deck speed, measured side by side in one run (issue 2, item 9).

Ratios printed:
  tuned / naive     : ``lmp -in deck.lmp`` (granwaves' deck) against a straightforward
                      hand-written deck of the same tube (benchmarks/naive_tube.lmp:
                      skin 0.05, check every step, dump every 100), same data file;
  granwaves / lmp   : ``granwaves run --no-plot`` (whole command, start-up included)
                      against ``lmp -in deck.lmp`` (whole command) on the same run;
  plot cost         : the extra seconds ``granwaves run`` spends drawing the two PNGs.

Paper's tube, N = 225, 100 000 steps by default. The variants alternate and the
median of --repeats runs is used, because these machines are noisy.

    python benchmarks/bench_deck.py [--steps 100000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from side_by_side import alternate, print_medians

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    lmp, gw = str(BIN / "lmp"), str(BIN / "granwaves")
    spec = HERE.parent / "workflows" / "tube.toml"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base = tmp / "base"
        subprocess.run(
            [gw, "run", str(spec), "-o", str(base), "--quiet", "--no-plot", "--set", "run.steps=0"],
            check=True,
        )
        for name in ("tuned", "naive", "gw", "gwplot"):
            (tmp / name).mkdir()
            shutil.copy(base / "particles.data", tmp / name)
        shutil.copy(base / "deck.lmp", tmp / "tuned")
        naive = (
            (HERE / "naive_tube.lmp")
            .read_text()
            .replace("run             100000", f"run {args.steps}")
        )
        (tmp / "naive" / "naive.lmp").write_text(naive)
        sets = ["--set", f"run.steps={args.steps}"]
        variants = {
            "tuned": (
                [
                    lmp,
                    "-in",
                    "deck.lmp",
                    "-var",
                    "steps",
                    str(args.steps),
                    "-log",
                    "none",
                    "-screen",
                    "none",
                ],
                tmp / "tuned",
            ),
            "naive": ([lmp, "-in", "naive.lmp", "-log", "none", "-screen", "none"], tmp / "naive"),
            "gw": (
                [
                    gw,
                    "run",
                    str(spec),
                    "-o",
                    str(tmp / "gw" / "run"),
                    "--quiet",
                    "--no-plot",
                    *sets,
                ],
                tmp / "gw",
            ),
            "gwplot": (
                [gw, "run", str(spec), "-o", str(tmp / "gwplot" / "run"), "--quiet", *sets],
                tmp / "gwplot",
            ),
        }
        times = alternate(variants, args.repeats)
    title = f"paper's tube N=225, {args.steps} steps, median of {args.repeats} alternating runs"
    med = print_medians(times, title, width=7)
    print(f"speed-up tuned deck over naive deck : {med['naive'] / med['tuned']:.3f}x")
    print(f"granwaves run --no-plot / lmp -in   : {med['gw'] / med['tuned']:.3f}")
    print(f"plot cost (granwaves run - --no-plot): {med['gwplot'] - med['gw']:.3f} s")


if __name__ == "__main__":
    main()
