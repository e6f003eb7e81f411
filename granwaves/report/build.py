"""Make the whole report: every study, then ``report.md`` and ``report.json``."""

from __future__ import annotations

import json
import os
import platform
import sys
import time
import traceback
from datetime import UTC, datetime
from pathlib import Path

from granwaves import __version__
from granwaves.engines.lammps_session import new_lammps
from granwaves.report.common import Context, Section
from granwaves.report.markdown import render
from granwaves.report.merge import merged_sections, section_json
from granwaves.report.studies import STUDIES
from granwaves.rundir import atomic_write_json, atomic_write_text


def _lammps_version() -> str:

    lmp = new_lammps()
    try:
        return str(lmp.version())
    finally:
        lmp.close()


def make_report(
    out: Path, quick: bool, jobs: int, progress=None, only: list[str] | None = None
) -> tuple[list[Section], Path]:
    """Run (or collect) every study into ``out``; return the sections and report.md's path."""
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(out=out, jobs=jobs, quick=quick)
    t0 = time.perf_counter()
    made: dict[str, list[Section]] = {}
    study_minutes: dict[str, float] = {}
    for study in STUDIES:
        if only and study.__name__ not in only:
            continue
        if progress:
            progress(study.__name__)
        made[study.__name__] = []
        t_study = time.perf_counter()
        try:
            made[study.__name__] += study(ctx)
        except Exception as exc:  # a study that cannot be made is reported, never hidden
            made[study.__name__].append(
                Section(
                    study.__name__, study.__name__, "", "", "failed", f"{type(exc).__name__}: {exc}"
                )
            )
            (out / "errors.log").open("a").write(traceback.format_exc() + "\n")
        study_minutes[study.__name__] = round((time.perf_counter() - t_study) / 60.0, 3)

    order = [s.__name__ for s in STUDIES]
    if only:  # into an existing report: only the named studies' sections are replaced
        entries, earlier = merged_sections(out, made, order)
    else:
        entries, earlier = [(n, s) for n in order if n in made for s in made[n]], None
    sections = [s for _, s in entries]
    run_seconds = 0.0
    for m in out.glob("runs/*/runs/*/manifest.json"):
        try:
            run_seconds += float(json.loads(m.read_text()).get("wall_s") or 0.0)
        except (ValueError, OSError):
            pass
    header = {
        "command": "granwaves report" + (" --quick" if quick else "") + f" -o {out}",
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "granwaves": __version__,
        "lammps": _lammps_version(),
        "python": platform.python_version(),
        "minutes": (time.perf_counter() - t0) / 60.0,
        "run_minutes": run_seconds / 60.0,
        "study_minutes": study_minutes,  # where a report's time goes (CI's budget)
        "cores": os.cpu_count(),
        "mode": "quick (short runs, fewer points, same code path)" if quick else "full",
        "argv": " ".join(sys.argv),
    }
    if earlier is not None:
        header["merged"] = (
            f"only {', '.join(only or [])} made now; the other sections are from the report "
            f"of {earlier.get('date', '?')} ({earlier.get('command', '?')})"
        )
    path = atomic_write_text(out / "report.md", render(sections, header))
    atomic_write_json(
        out / "report.json", {"header": header, "sections": [section_json(*e) for e in entries]}
    )
    return sections, path
