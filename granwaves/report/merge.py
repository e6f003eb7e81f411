"""``granwaves report --only STUDY`` into an existing report: replace only that study's
sections of ``report.md`` / ``report.json`` and keep every other one.

``report.json`` records the study that made each section (``"study"``); a report
written before it did is merged by section key (a section of the named study replaces
the one with its key, new keys are added after the others).
"""

from __future__ import annotations

import json
from dataclasses import asdict, fields
from pathlib import Path

from granwaves.report.common import Section

_SECTION_FIELDS = {f.name for f in fields(Section)}


def _earlier(out: Path) -> tuple[list[tuple[str | None, Section]], dict] | None:
    """(study, Section) of the report already in ``out``, and its header; None if none."""
    try:
        data = json.loads((out / "report.json").read_text())
        entries = [
            (d.get("study"), Section(**{k: v for k, v in d.items() if k in _SECTION_FIELDS}))
            for d in data["sections"]
        ]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return entries, data.get("header", {})


def merged_sections(
    out: Path, made: dict[str, list[Section]], order: list[str]
) -> tuple[list[tuple[str | None, Section]], dict | None]:
    """The sections of the report in ``out`` with the studies in ``made`` replaced, in
    the studies' ``order``; and the earlier report's header (None: there was none)."""
    earlier = _earlier(out)
    if earlier is None:
        return [(name, s) for name in order if name in made for s in made[name]], None
    old, header = earlier
    if all(study is not None for study, _ in old):
        by_study: dict[str | None, list[Section]] = {}
        for study, s in old:
            by_study.setdefault(study, []).append(s)
        by_study.update(made)
        names = order + [n for n in by_study if n not in order]
        return [(n, s) for n in names for s in by_study.get(n, [])], header
    new = {s.key: (name, s) for name, ss in made.items() for s in ss}
    result = [new.pop(s.key) if s.key in new else (study, s) for study, s in old]
    return result + list(new.values()), header


def section_json(study: str | None, section: Section) -> dict:
    return {**asdict(section), "study": study}
