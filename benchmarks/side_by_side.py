"""Timing whole commands side by side (the benchmarks' shared harness).

:func:`alternate` runs every variant once per round, in turn, so a drift of the
machine's speed hits all of them alike; :func:`paired_median` divides each run of one
variant by the run of the other in the same round and gives the median with a
bootstrap 95% interval (the machine's noise, not a model of it).
"""

from __future__ import annotations

import random
import statistics
import subprocess
import time
from pathlib import Path


def timed(cmd: list[str], cwd: Path) -> float:
    """Wall seconds of one command (its output thrown away; a failure raises)."""
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def alternate(variants: dict[str, tuple[list[str], Path]], repeats: int) -> dict[str, list[float]]:
    """``repeats`` rounds, each running every variant (name -> (command, cwd)) once."""
    times: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(repeats):
        for name, (cmd, cwd) in variants.items():
            times[name].append(timed(cmd, cwd))
    return times


def print_medians(times: dict[str, list[float]], title: str, width: int = 24) -> dict[str, float]:
    """Print each variant's median and runs under ``title``; return the medians."""
    med = {k: statistics.median(v) for k, v in times.items()}
    print(title)
    for k, v in med.items():
        print(f"  {k:<{width}} {v:7.3f} s   (runs: {', '.join(f'{t:.2f}' for t in times[k])})")
    return med


def paired_median(a: list[float], b: list[float], draws: int = 2000) -> tuple[float, float, float]:
    """Median of the paired ratios a_i / b_i and a bootstrap 95% interval of it."""
    ratios = [x / y for x, y in zip(a, b, strict=True)]
    rng = random.Random(0)
    meds = sorted(statistics.median(rng.choices(ratios, k=len(ratios))) for _ in range(draws))
    return statistics.median(ratios), meds[int(0.025 * draws)], meds[int(0.975 * draws) - 1]
