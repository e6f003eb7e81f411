"""Sweep bookkeeping on a 10 000-point sweep of very short runs (issue 24, item 8).

    gwslot python benchmarks/bench_bookkeeping.py [--points 10000] [--out DIR]

Each point is a 10-disc numpy-engine tube of 200 steps (about 0.05 s of simulation and
a short analysis), run by ``granwaves.sweep.batch.run_points`` with one job, exactly as
``granwaves sweep`` runs it. Bookkeeping is everything a point costs besides its
simulation (``runner.run_scenario``) and its analysis (``execute.write_run_analysis``): the
lock, the finished check, the row, results.csv, the progress callback. It is printed
per point at several point indices, with its share of the total; beside it, at the same
indices, the cost of one rebuild of the table the way the sweep did it before (every
finished run's manifest, analysis.json and fields.npz read again after each point),
which grew with the point count. Target: bookkeeping <= 5 % of the total, flat in the
point count. Not run in CI (about 15 minutes and 600 MB of run directories).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
TINY = ["particles.count=10", "run.steps=200", "run.sample_every=20", "run.dump=false"]


def _plan(n: int):
    from granwaves.scenario import load
    from granwaves.sweep.plan import Point, point_id

    base = load(HERE.parent / "workflows" / "tube.toml", [*TINY, "geometry.length=5.0"])
    points = []
    for seed in range(1, n + 1):
        spec = {k: dict(v) for k, v in base.items()}
        spec["particles"]["seed"] = seed
        values = {"particles.seed": seed}
        points.append(Point(point_id(values, spec), values, spec))
    return points


def _old_rebuild_s(sweep_dir: Path, keys, points) -> float:
    """One table rebuild as the sweep did it after every point before issue 24."""
    from granwaves.fields import Fields
    from granwaves.sweep.table import csv_text, table_rows

    t0 = time.perf_counter()
    rows = table_rows(sweep_dir, keys, points)
    for p in points:  # the old row read every finished run's fields.npz for mean_vy
        try:
            Fields.load(sweep_dir / "runs" / p.run_id / "fields.npz")
        except Exception:  # noqa: BLE001 - a pending point has none
            pass
    csv_text(rows)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10_000)
    ap.add_argument("--out", help="sweep directory (default: a temporary one, removed)")
    args = ap.parse_args()

    import importlib

    from granwaves.sweep.batch import run_points

    runner = importlib.import_module("granwaves.runner")
    execute = importlib.import_module("granwaves.sweep.execute")  # granwaves.sweep: the API
    from granwaves.sweep.plan import swept_keys

    points = _plan(args.points)
    tmp = None if args.out else tempfile.mkdtemp(prefix="bench_bookkeeping_")
    out = Path(args.out or tmp) / "sweep"
    physics: list[float] = [0.0]  # seconds in simulation + analysis for the current point
    run_scenario, analyze_run = runner.run_scenario, execute.write_run_analysis

    def timed(fn):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                physics[0] += time.perf_counter() - t0

        return wrapper

    runner.run_scenario, execute.write_run_analysis = timed(run_scenario), timed(analyze_run)
    marks = sorted({min(args.points, m) for m in (100, 1000, 2500, 5000, 7500, args.points)})
    per_point: list[tuple[float, float]] = []  # (total, bookkeeping) of each point
    old: dict[int, float] = {}
    keys = swept_keys(points)
    last = [time.perf_counter()]

    def on_row(row: dict) -> None:
        now = time.perf_counter()
        total = now - last[0]
        per_point.append((total, total - physics[0]))
        physics[0] = 0.0
        i = len(per_point)
        if i in marks:
            old[i] = _old_rebuild_s(out, keys, points)
            print(f"  point {i}: old rebuild {old[i]:.3f} s", file=sys.stderr, flush=True)
        last[0] = time.perf_counter()  # the old rebuild is not this sweep's time

    t0 = time.perf_counter()
    run_points(points, out, "bench", jobs=1, engine="numpy", on_row=on_row)
    wall = time.perf_counter() - t0 - sum(old.values())
    total = sum(t for t, _ in per_point)
    books = sum(b for _, b in per_point)
    print(f"{args.points} points, {wall:.0f} s in all (setup and final table included)")
    print(f"bookkeeping {books:.1f} s of {total:.1f} s in the points = {100 * books / total:.2f} %")
    print("point index | bookkeeping per point (ms, mean of the 100 up to it) | old rebuild (ms)")
    for m in marks:
        window = [b for _, b in per_point[max(0, m - 100) : m]]
        print(f"{m:>11} | {1e3 * statistics.mean(window):>10.2f} | {1e3 * old[m]:>10.1f}")
    if len(marks) > 2:  # the first 100 points carry the start-up (imports, first writes)
        ref = statistics.mean(b for _, b in per_point[marks[1] - 100 : marks[1]])
        final = statistics.mean(b for _, b in per_point[-100:])
        print(f"bookkeeping per point at {marks[-1]} / at {marks[1]}: {final / ref:.2f}x")
    if tmp:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
