"""One sweep, start to table: check every point, claim the directory, write the plan, run
it (local pool or a SLURM job array), keep ``results.csv`` up to date as points finish
(:class:`~granwaves.sweep.bookkeeping.ResultsTable`). ``granwaves sweep`` and
:func:`granwaves.run_sweep` (the API) are both this function."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from granwaves.engines import get_engine
from granwaves.sweep import slurm
from granwaves.sweep.bookkeeping import ResultsTable
from granwaves.sweep.execute import run_local
from granwaves.sweep.ownership import claim_sweep_directory
from granwaves.sweep.plan import Point, swept_keys, write_plan


def run_points(
    points: list[Point],
    out: Path,
    source: str,
    *,
    jobs: int = 1,
    executor: str = "local",
    engine: str = "lammps",
    plots: bool = False,
    wait: bool = True,
    sbatch_args: Sequence[str] = (),
    on_row: Callable[[dict], None] | None = None,
    on_submit: Callable[[str], None] | None = None,
    overwrite: bool = False,
    array_limit: int | None = None,
    wait_timeout_s: float | None = None,
) -> list[dict[str, Any]]:
    """Run ``points`` into ``out`` (``out/runs/<run_id>/``); return the table's rows.

    Every point is checked against the engine, and ``out`` claimed
    (:func:`~granwaves.sweep.ownership.claim_sweep_directory`: another sweep's, a run's
    or foreign files are refused unless ``overwrite``), before anything runs. Finished
    runs are kept, so a second call resumes. ``on_row(row)`` follows each finished run
    (local executor, and SLURM tasks as their manifests appear); ``on_submit(job_id)``
    the SLURM submission (``array_limit``: at most that many tasks at once, ``%N``;
    ``wait_timeout_s``: give up waiting after that long). On an interrupt the table is
    written as the run directories are, then re-raised.
    """

    checker = get_engine(engine)
    for p in points:
        checker.check(p.scenario)
    claim_sweep_directory(out, points, overwrite, source)
    out.mkdir(parents=True, exist_ok=True)
    keys = swept_keys(points)
    write_plan(out, points, source)
    table = ResultsTable(out, keys, points)
    table.write()

    def done(row: dict) -> None:
        if not row.get("skipped"):  # a finished run's row is not built again
            table.update(row["run_id"])
            table.write(force=False)
        if on_row is not None:
            on_row(row)

    if executor == "slurm":
        slurm.check_reachable()
        progress = slurm.ManifestProgress(out, points, done) if wait else None  # before tasks
        job = slurm.submit(out.resolve(), len(points), engine, list(sbatch_args), array_limit)
        if on_submit is not None:
            on_submit(job)
        if progress is None:
            return table.write()
        try:
            slurm.wait(job, timeout_s=wait_timeout_s, on_poll=lambda n: progress.poll())
        finally:
            progress.poll()
            for run_id in progress.finished:  # seen "ok" before its analysis.json, perhaps
                table.update(run_id)
            table.refresh_unfinished()
            table.write()
    else:
        try:
            run_local(out, points, min(jobs, len(points)), engine, plots, done)
        except KeyboardInterrupt:
            table.refresh_unfinished()  # the table as the run directories now are
            table.write()
            raise
    table.refresh_unfinished()
    return table.write()
