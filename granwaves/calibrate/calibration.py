"""One calibration, start to end: targets + sweeps -> runs -> chi2 table, region, pictures.

``granwaves calibrate`` and the report's section "What the paper left unstated" both
call :func:`calibrate`; it writes ``calibration.csv``, ``best.json``, ``summary.md`` and
the pictures into the calibration directory and returns what it wrote.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from granwaves.calibrate import figures, fit, workflow
from granwaves.calibrate.targets import load_targets


@dataclass
class Calibration:
    """What a calibration found: the table's rows and the summary (``best.json``)."""

    out: Path
    rows: list[dict[str, Any]]
    summary: dict[str, Any]

    @property
    def failed_runs(self) -> int:
        return sum(r["n_failed_runs"] for r in self.rows)


def calibrate(
    targets_file: str | Path,
    sweep_files: list[str | Path],
    out: str | Path,
    jobs: int = 1,
    *,
    quick: bool = False,
    engine: str = "lammps",
    executor: str = "local",
    sbatch_args: list[str] | None = None,
    parameters: list[str] | None = None,
    level: float = fit.DEFAULT_LEVEL,
    collect: bool = False,
    skip_missing: bool = False,
    announce: Callable[[str], None] | None = None,
) -> Calibration:
    """Run (or, with ``collect``, only read) the sweeps and fit the targets.

    Bad input (a target whose point is in no sweep, an unknown observable, a sweep that
    does not vary a parameter, a scenario the engine cannot run) is an InputError before
    any run starts. ``announce``: called with one line per fact worth telling a user.
    """
    # lazy: granwaves.engines +0.4 ms at import (bench_imports.py)
    from granwaves.engines import get_engine

    say = announce or (lambda line: None)
    out = Path(out)
    targets = load_targets(targets_file)
    sweeps = workflow.load_sweeps(list(sweep_files), out)
    params = workflow.infer_parameters(sweeps, targets, parameters)
    if quick:
        for s in sweeps:
            s.points = workflow.quick_points(s.points, params)
    found, skipped = workflow.match_targets(targets, sweeps, params, skip_missing)
    used = [t for t in targets if t.name in found]
    checker = get_engine(engine)
    for s in sweeps:
        for p in s.points:
            checker.check(p.scenario)
    n_runs = sum(len(s.points) for s in sweeps)
    say(
        f"{len(used)} targets, parameters {', '.join(params)}, "
        f"{n_runs} runs in {len(sweeps)} sweep(s) -> {out}"
    )
    for name in skipped:
        say(f"  skipped target {name}: its point is in none of the sweeps")
    out.mkdir(parents=True, exist_ok=True)
    if not collect:
        workflow.run_sweeps(sweeps, jobs, engine, executor, sbatch_args or [])
    points = workflow.parameter_points(sweeps, params)
    rows, summary = fit.run_fit(used, found, params, points, level)
    summary["skipped_targets"] = skipped
    summary["quick"] = bool(quick)
    summary["sweeps"] = [str(s.path) for s in sweeps]
    drawn = figures.chi2_maps(rows, summary, out) if summary["region"]["best"] is not None else []
    picture = figures.measured_vs_target(summary, out)
    summary["figures"] = [str(x) for x in drawn + ([picture] if picture else [])]
    fit.write_outputs(out, rows, summary)
    return Calibration(out, rows, summary)
