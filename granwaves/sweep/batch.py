"""One sweep, start to table: check every point, write the plan, run it (local pool or
a SLURM job array), keep ``results.csv`` true after every run. ``granwaves sweep`` and
:func:`granwaves.sweep` (the API) are both this function."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from granwaves.sweep.plan import Point, swept_keys, write_plan
from granwaves.sweep.table import write_results


def run_sweep(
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
) -> list[dict[str, Any]]:
    """Run ``points`` into ``out`` (``out/runs/<run_id>/``); return the table's rows.

    Every point is checked against the engine before anything runs (InputError naming
    the key). Finished runs are kept, so a second call resumes. ``on_row(row)`` follows
    each finished run (local executor); ``on_submit(job_id)`` the SLURM submission.
    On an interrupt the table is rewritten as the run directories are, then re-raised.
    """
    from granwaves.engines import get_engine

    checker = get_engine(engine)
    for p in points:
        checker.check(p.spec)
    out.mkdir(parents=True, exist_ok=True)
    keys = swept_keys(points)
    write_plan(out, points, source)
    write_results(out, keys, points)
    if executor == "slurm":
        from granwaves.sweep import slurm

        slurm.check_reachable()
        job = slurm.submit(out.resolve(), len(points), engine, list(sbatch_args))
        if on_submit is not None:
            on_submit(job)
        if not wait:
            return write_results(out, keys, points)
        slurm.wait(job)
    else:
        from granwaves.sweep.execute import run_local

        def done(row: dict) -> None:
            write_results(out, keys, points)
            if on_row is not None:
                on_row(row)

        try:
            run_local(out, points, min(jobs, len(points)), engine, plots, done)
        except KeyboardInterrupt:
            write_results(out, keys, points)  # the table as the run directories now are
            raise
    return write_results(out, keys, points)
