"""What the gas coupling costs (issue 27, granwaves.gas; target: at most 15 % of the DEM
time of the same run).

The paper's tube (workflows/tube.toml, 225 discs, 20 000 steps, no dump) with air at
gas.coupling_interval = 10, 50 and 100 (--intervals), and without the gas, each
in-process on one rank (LammpsEngine.open: the deck set up, then one ``advance``),
rounds interleaved so that
drifts of a shared machine fall on all alike; the median ratio of wall times (gas on /
gas off, same round) is printed. The same for the numpy engine (2 000 steps). The
``fix external pf/callback N 1`` holds the forces in C++ and calls Python every N steps:
the cost is the Python evaluation divided by N. For LAMMPS the time spent inside the
callback is also summed and printed against the rest of the same run's time (the DEM's):
a ratio measured within one run, which a shared machine's drifts disturb less than the
on / off ratio of two runs.

    gwslot .venv/bin/python benchmarks/bench_gas.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from granwaves import scenario
from granwaves.engines import gas as engine_gas
from granwaves.engines import get_engine
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing

ROOT = Path(__file__).resolve().parent.parent

#: seconds spent inside the LAMMPS gas callback (summed by :func:`_timed_callback`)
CALLBACK_SECONDS = [0.0]


def _timed_callback(call):
    def timed(self, *args):
        t0 = time.perf_counter()
        call(self, *args)
        CALLBACK_SECONDS[0] += time.perf_counter() - t0

    return timed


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
        CALLBACK_SECONDS[0] = 0.0
        t0 = time.perf_counter()
        session.advance(steps)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--intervals", type=int, nargs="+", default=[10, 50, 100])
    ap.add_argument("--engines", nargs="+", default=["lammps", "numpy"])
    args = ap.parse_args()
    engine_gas.LammpsGas.__call__ = _timed_callback(engine_gas.LammpsGas.__call__)
    cases = {"off": []}
    for n in args.intervals:
        cases[f"N = {n}"] = ["gas.enabled=true", f"gas.coupling_interval={n}"]
    for engine, steps in (("lammps", 20000), ("numpy", 2000)):
        if engine not in args.engines:
            continue
        times: dict[str, list[float]] = {k: [] for k in cases}
        inside: dict[str, list[float]] = {k: [] for k in cases}
        with tempfile.TemporaryDirectory() as tmp:
            for r in range(args.repeats):
                for name, sets in cases.items():
                    d = Path(tmp) / f"{name.replace(' ', '')}-{r}"
                    times[name].append(wall_time(engine, sets, steps, d))
                    inside[name].append(CALLBACK_SECONDS[0] / times[name][-1])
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
            if engine == "lammps":  # the callback's time / the rest of the same run's
                share = [c / (1.0 - c) for c in inside[name]]
                print(
                    f"    callback / DEM time of the same run = {statistics.median(share):.3f} "
                    f"(rounds {min(share):.3f}-{max(share):.3f})"
                )


if __name__ == "__main__":
    main()
