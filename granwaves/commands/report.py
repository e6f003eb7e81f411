"""``granwaves report [-o DIR] [--quick] [-j N]``: the paper's figures and tables beside ours."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from granwaves.errors import InputError

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser, so `granwaves report --help`
# takes 13 ms here, and would wait 1553 ms more with them at the top
# (min of 7 timed imports, 2 cores).


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", default="report", help="report folder (default: report/)")
    p.add_argument(
        "--quick",
        action="store_true",
        help="short runs, one seed per point: the same code path in minutes",
    )
    p.add_argument(
        "-j",
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="runs in parallel (default: all cores)",
    )
    p.add_argument(
        "--only",
        action="append",
        metavar="STUDY",
        help="make only this study (repeatable), e.g. --only fig_dvsk",
    )


def run(args: argparse.Namespace) -> int:
    # lazy: granwaves.report.build +1146 ms, granwaves.report.studies +943 ms at import
    #   (bench_imports.py)
    from granwaves.report.build import make_report
    from granwaves.report.studies import STUDIES

    names = [s.__name__ for s in STUDIES]
    for name in args.only or []:
        if name not in names:
            raise InputError(f"--only {name}: no such study; choose from {', '.join(names)}")
    if args.jobs < 1:
        raise InputError(f"-j must be at least 1, got {args.jobs}")

    def progress(name: str) -> None:
        sys.stderr.write(f"granwaves report: {name}\n")

    sections, path = make_report(Path(args.output), args.quick, args.jobs, progress, args.only)
    failed = [s for s in sections if s.verdict == "failed"]
    counts: dict[str, int] = {}
    for s in sections:
        counts[s.verdict] = counts.get(s.verdict, 0) + 1
    summary = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
    sys.stderr.write(f"granwaves report: {len(sections)} items ({summary}) -> {path}\n")
    for s in failed:
        sys.stderr.write(f"  failed {s.key}: {s.why}\n")
    return 1 if failed else 0
