"""What particles.init = "settled" adds to a run (issue 21: at most 25 % of a default run).

Side by side, in turn (benchmarks/side_by_side.py): the paper's frictional tube
(mu_wp_regimes.toml's settings, mu_wp = 1.2) of the default length (100 000 steps, dump
on) from the spaced start; the same from the settled start with an empty settle cache
(the settling is done); and again with the cache filled (the settled discs reused, as a
sweep's points sharing the settling inputs do). Wall times of whole ``granwaves run``
commands; the ratios are paired round by round: settling / reused is what the settling
adds to a default-length run.

    gwslot .venv/bin/python benchmarks/bench_settle.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SETS = ["contact.mu=0.5", "contact.gamma_t=0.0", "wall.gamma_t=0.0", "wall.mu=1.2"]


def run(out: Path, init: str, cache: Path) -> float:
    cmd = [str(Path(sys.executable).parent / "granwaves"), "run", str(ROOT / "workflows/tube.toml")]
    cmd += ["-o", str(out), "--overwrite", "--quiet", "--no-plot"]
    cmd += [a for s in [*SETS, f'particles.init="{init}"'] for a in ("--set", s)]
    env = {**os.environ, "GRANWAVES_SETTLE_CACHE": str(cache)}
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    times: dict[str, list[float]] = {"spaced": [], "settled (settling)": [], "settled (reused)": []}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for k in range(args.repeats):
            cache = tmp / f"cache{k}"
            times["spaced"].append(run(tmp / "a", "spaced", cache))
            times["settled (settling)"].append(run(tmp / "b", "settled", cache))
            times["settled (reused)"].append(run(tmp / "c", "settled", cache))
            shutil.rmtree(cache, ignore_errors=True)
    for name, ts in times.items():
        runs = ", ".join(f"{t:.2f}" for t in ts)
        print(f"{name:<20} median {statistics.median(ts):6.2f} s  ({runs})")
    fresh, reused = times["settled (settling)"], times["settled (reused)"]
    ratios = [a / b for a, b in zip(fresh, reused, strict=True)]
    print(
        f"settling adds {100 * (statistics.median(ratios) - 1):.0f} % to the same run with "
        f"the settled discs reused (paired median of {', '.join(f'{r:.3f}' for r in ratios)})"
    )
    base = times["spaced"]
    for name in ("settled (settling)", "settled (reused)"):
        ratios = [a / b for a, b in zip(times[name], base, strict=True)]
        print(
            f"{name} / spaced: {statistics.median(ratios):.3f} (paired median; the spaced "
            "column falls instead of resting, a different run)"
        )


if __name__ == "__main__":
    main()
