"""What the gas coupling costs (issue 27, granwaves.gas; target: at most 15 % of the DEM
time of the same run).

The paper's tube (workflows/tube.toml, 225 discs, 20 000 steps, no dump) with air at
gas.coupling_interval = 10, 50 and 100 (--intervals), and without the gas, each
in-process on one rank (LammpsEngine.open: the deck set up, then one ``advance``),
rounds interleaved so that
drifts of a shared machine fall on all alike; the median ratio of wall times (gas on /
gas off, same round) is printed. The same for the numpy engine (2 000 steps). The
``fix external pf/callback N 1`` holds the forces in C++ and calls Python every N steps:
the cost is the Python evaluation divided by N.

    gwslot .venv/bin/python benchmarks/bench_gas.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from granwaves import scenario
from granwaves.engines import get_engine
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing

ROOT = Path(__file__).resolve().parent.parent


def wall_time(engine_name: str, sets: list[str], steps: int, directory: Path) -> float:
    spec = scenario.load(
        ROOT / "workflows/tube.toml", [*sets, f"run.steps={steps}", "run.dump=false"]
    )
    model = ScenarioModel.from_spec(spec)
    packing = make_packing(model)
    engine = get_engine(engine_name)
    directory.mkdir(parents=True, exist_ok=True)
    with engine.open(model, packing, directory) as session:
        session.advance(10)  # set-up outside the timing
        t0 = time.perf_counter()
        session.advance(steps)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--intervals", type=int, nargs="+", default=[10, 50, 100])
    ap.add_argument("--engines", nargs="+", default=["lammps", "numpy"])
    args = ap.parse_args()
    cases = {"off": []}
    for n in args.intervals:
        cases[f"N = {n}"] = ["gas.enabled=true", f"gas.coupling_interval={n}"]
    for engine, steps in (("lammps", 20000), ("numpy", 2000)):
        if engine not in args.engines:
            continue
        times: dict[str, list[float]] = {k: [] for k in cases}
        with tempfile.TemporaryDirectory() as tmp:
            for r in range(args.repeats):
                for name, sets in cases.items():
                    d = Path(tmp) / f"{name.replace(' ', '')}-{r}"
                    times[name].append(wall_time(engine, sets, steps, d))
        print(f"{engine}: {steps} steps of the paper's tube, median of {args.repeats} rounds")
        print(f"  gas off: {statistics.median(times['off']):.3f} s")
        for name in cases:
            if name == "off":
                continue
            ratios = [on / off for on, off in zip(times[name], times["off"], strict=True)]
            print(
                f"  gas on, {name:8s}: {statistics.median(times[name]):.3f} s, "
                f"on / off = {statistics.median(ratios):.3f} "
                f"(rounds {min(ratios):.3f}-{max(ratios):.3f})"
            )


if __name__ == "__main__":
    main()
