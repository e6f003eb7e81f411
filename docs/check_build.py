"""Check a finished docs build: the notebook pages ran during it, the references are complete.

    python docs/check_build.py docs/_build/html --since 2026-12-16T15:00:00+00:00

Exit 1 (with the reason) unless the tutorial and three-d pages hold the outputs of runs executed
at or after ``--since`` (their last cells print the time), their figures exist, and the
generated scenario and CLI references list every key and every command.
"""

from __future__ import annotations

import argparse
import re
import sys
from datetime import datetime
from pathlib import Path


def problems(html: Path, since: datetime) -> list[str]:
    from granwaves.cli import COMMANDS
    from granwaves.model.schema import SCHEMA

    found: list[str] = []
    tutorial = (html / "tutorial.html").read_text(encoding="utf-8")
    stamp = re.search(r"tutorial executed: (\S+)", tutorial)
    if stamp is None:
        found.append("tutorial.html has no 'tutorial executed' output: the notebook did not run")
    elif datetime.fromisoformat(stamp.group(1)) < since:
        found.append(f"the tutorial's outputs are from {stamp.group(1)}, before this build")
    for needle in ("verdict of the leading branch:", "discs per sample:"):
        if needle not in tutorial:
            found.append(f"tutorial.html lacks the output {needle!r}")
    images = re.findall(r'<img [^>]*src="(_images/[^"]+\.png)"', tutorial)
    if len(images) < 2:
        found.append(f"tutorial.html shows {len(images)} figures, expected the 2 it draws")
    found += [f"missing figure {p}" for p in images if not (html / p).is_file()]
    found += executed_page(html, "three-d", since, ("spheres per sample:", "point data"), 2)
    scenario = (html / "scenario.html").read_text(encoding="utf-8")
    for section, table in SCHEMA.items():
        found += [
            f"scenario.html lacks {section}.{name}"
            for name in table
            if f"{section}.{name}" not in scenario
        ]
    cli = (html / "cli.html").read_text(encoding="utf-8")
    found += [f"cli.html lacks granwaves {n}" for n in COMMANDS if f"granwaves {n}" not in cli]
    return found


def executed_page(html: Path, name: str, since: datetime, needles, figures: int) -> list[str]:
    """What is wrong with notebook page ``name``: no '<name> executed: TIME' output at or
    after ``since``, a missing output line, fewer than ``figures`` pictures."""
    page = (html / f"{name}.html").read_text(encoding="utf-8")
    stamp = re.search(rf"{re.escape(name)} executed: (\S+)", page)
    if stamp is None:
        return [f"{name}.html has no '{name} executed' output: the notebook did not run"]
    if datetime.fromisoformat(stamp.group(1)) < since:
        return [f"the {name} page's outputs are from {stamp.group(1)}, before this build"]
    found = [f"{name}.html lacks the output {n!r}" for n in needles if n not in page]
    images = re.findall(r'<img [^>]*src="(_images/[^"]+\.png)"', page)
    if len(images) < figures:
        found.append(f"{name}.html shows {len(images)} figures, expected the {figures} it draws")
    return found + [f"missing figure {p}" for p in images if not (html / p).is_file()]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("html", type=Path, help="the HTML output folder of sphinx-build")
    p.add_argument("--since", required=True, help="ISO time the build started (UTC offset)")
    args = p.parse_args()
    found = problems(args.html, datetime.fromisoformat(args.since))
    for line in found:
        sys.stderr.write(f"docs check: {line}\n")
    if not found:
        print(
            "docs check: tutorial and three-d executed during this build; references "
            f"complete ({args.html})"
        )
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
