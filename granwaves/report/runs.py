"""Running (or collecting) the workflows a report needs.

Each workflow is a sweep file of ``workflows/`` run with the local executor into
``OUT/runs/<workflow>/`` — the same code path as ``granwaves sweep``, so finished
runs are skipped when the report is made again. ``--quick`` keeps the code path
and thins the work: the lowest seed of each point only, and at most
:data:`QUICK_SECONDS` of simulated flow per run.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from granwaves import scenario
from granwaves.sweep.execute import run_local
from granwaves.sweep.plan import Point, load_plan, point_id, swept_keys, write_plan
from granwaves.sweep.table import write_table
from granwaves.templates import shipped_dir

#: --quick: at most this much simulated flow per run (200 samples at the paper's 5 ms) ...
QUICK_SECONDS = 1.0
#: ... and at most this many steps (gamma_n = 3e4 needs dt ~ 1e-6), with at least
#: QUICK_SAMPLES samples (the sampling interval shrinks if needed)
QUICK_MAX_STEPS = 150_000
QUICK_SAMPLES = 160


@dataclass
class WorkflowRuns:
    """A workflow's points, its sweep directory and its results table."""

    name: str
    directory: Path
    points: list[Point]
    table: Any  # pandas.DataFrame

    def run_dir(self, point: Point) -> Path:
        return self.directory / "runs" / point.run_id

    def analysis(self, point: Point) -> dict | None:
        path = self.run_dir(point) / "analysis.json"
        return json.loads(path.read_text()) if path.exists() else None

    def command(self) -> str:
        return f"granwaves sweep {self.directory / 'sweep.toml'} -o {self.directory}"


def workflow_file(name: str) -> Path:

    return shipped_dir("workflows") / f"{name}.toml"


def shorten(point: Point, seconds: float) -> Point:
    """The point with at most ``seconds`` of flow and QUICK_MAX_STEPS steps, sampled at
    least QUICK_SAMPLES times (steps a multiple of sample_every)."""
    run = point.scenario.run
    steps = min(run.steps, math.ceil(seconds / run.dt), QUICK_MAX_STEPS)
    every = max(1, min(run.sample_every, steps // QUICK_SAMPLES))
    spec = json.loads(json.dumps(point.spec))
    shorter = {"sample_every": every, "steps": int(max(every, steps // every * every))}
    scenario.merge(spec, {"run": shorter}, "the quick report")
    return Point(point_id(point.values, spec), point.values, spec)


def thin(points: list[Point]) -> list[Point]:
    """Only the lowest seed of each otherwise equal point."""

    def others(p: Point) -> str:
        return json.dumps(
            {k: v for k, v in p.values.items() if k != "particles.seed"}, sort_keys=True
        )

    lowest: dict[str, int] = {}
    for p in points:
        seed = p.scenario.particles.seed
        lowest[others(p)] = min(seed, lowest.get(others(p), seed))
    return [p for p in points if p.scenario.particles.seed == lowest[others(p)]]


def run_points(
    name: str, source: Path, points: list[Point], out_root: Path, jobs: int, quick: bool
) -> WorkflowRuns:

    if quick:
        points = [shorten(p, QUICK_SECONDS) for p in thin(points)]
    directory = out_root / "runs" / name
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "sweep.toml").write_text(source.read_text()) if source.exists() else None
    write_plan(directory, points, str(source))
    keys = swept_keys(points)
    run_local(directory, points, min(jobs, len(points)), "lammps", True, lambda row: None)
    table = write_table(directory, keys, points)
    return WorkflowRuns(name, directory, points, table)


def run_workflow(name: str, out_root: Path, jobs: int, quick: bool) -> WorkflowRuns:
    """Run the sweep file ``workflows/<name>.toml`` for the report."""
    source = workflow_file(name)
    return run_points(name, source, load_plan(source), out_root, jobs, quick)
