"""A sweep directory belongs to one sweep: ``sweep -o DIR`` refuses a directory that
holds another sweep, a run, or files of its own, unless ``--overwrite`` (as ``run`` does).

Accepted without ``--overwrite``: a missing or empty directory (hidden files aside), or
one holding this sweep (its ``sweep_plan.json`` plans exactly these run ids: a resume),
and nothing but a sweep's own files (:data:`SWEEP_FILES`, the sweep file itself).
"""

from __future__ import annotations

import json
from pathlib import Path

from granwaves.errors import InputError
from granwaves.rundir import MANIFEST_FILE, SPEC_FILE
from granwaves.sweep.plan import PLAN_FILE, Point

#: what a sweep directory holds
SWEEP_FILES = frozenset({PLAN_FILE, "results.csv", "runs", "slurm", "sweep.toml"})


def _planned_ids(directory: Path) -> set[str] | None:
    try:
        data = json.loads((directory / PLAN_FILE).read_text())
        return {p["run_id"] for p in data["points"]}
    except (OSError, ValueError, KeyError, TypeError):
        return None


def claim_sweep_directory(
    directory: Path, points: list[Point], overwrite: bool, source: str | Path | None = None
) -> None:
    """InputError (exit 2) unless ``directory`` is free for this sweep (module docstring)."""
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise InputError(f"sweep output {directory} exists and is not a directory")
    if overwrite or not directory.is_dir():
        return
    own_source = (
        Path(source).name
        if source and Path(source).parent.resolve() == (directory.resolve())
        else None
    )
    visible = sorted(p.name for p in directory.iterdir() if not p.name.startswith("."))
    if not visible or visible == [own_source]:
        return
    advice = "choose another -o, or pass --overwrite to replace its plan and table"
    if MANIFEST_FILE in visible or SPEC_FILE in visible:
        raise InputError(
            f"sweep output {directory} is a run directory (it holds "
            f"{MANIFEST_FILE if MANIFEST_FILE in visible else SPEC_FILE}); " + advice
        )
    foreign = [n for n in visible if n not in SWEEP_FILES and n != own_source]
    if foreign:
        shown = ", ".join(foreign[:5]) + (" ..." if len(foreign) > 5 else "")
        raise InputError(
            f"sweep output {directory} holds files that are not a sweep's ({shown}); " + advice
        )
    planned = _planned_ids(directory)
    if planned is None:
        what = (
            f"a {PLAN_FILE} that cannot be read"
            if (directory / PLAN_FILE).exists()
            else "sweep files but no sweep_plan.json (e.g. a results.csv of its own)"
        )
        raise InputError(f"sweep output {directory} holds {what}; " + advice)
    if planned != {p.run_id for p in points}:
        raise InputError(
            f"sweep output {directory} holds another sweep ({len(planned)} planned runs, "
            f"{len(planned & {p.run_id for p in points})} of them in this one); {advice} "
            "(finished runs of points in both are kept and reused)"
        )
