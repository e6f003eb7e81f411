"""``granwaves plot DIR``: density.png and velocity.png like the paper's Fig. mdtube."""

from __future__ import annotations

import argparse

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser, so `granwaves plot --help`
# takes 9 ms here, and would wait 143 ms more with them at the top
# (min of 7 timed imports, 2 cores).


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("directory", help="run directory holding fields.npz")
    p.add_argument("--d-lower", type=float, help="density drawn white (default 0)")
    p.add_argument("--d-upper", type=float, help="density drawn black, above --d-lower (30)")
    p.add_argument("--v-limit", type=float, help="v - v_cm drawn white/black at +-v, positive (60)")
    p.add_argument(
        "--accept-modified",
        action="store_true",
        help="draw a run whose files differ from the hashes its manifest recorded",
    )


def run(args: argparse.Namespace) -> int:
    # lazy: pathlib +4.5 ms at import (bench_imports.py)
    from pathlib import Path

    # lazy: granwaves.integrity +42 ms, granwaves.plot +93 ms, granwaves.rundir +25 ms at import
    #   (bench_imports.py)
    from granwaves.integrity import require_intact
    from granwaves.plot import plot_run
    from granwaves.rundir import read_manifest

    directory = Path(args.directory)
    if directory.is_dir():  # the files the pictures show are the run's own
        require_intact(directory, read_manifest(directory, strict=True), args.accept_modified)
    for path in plot_run(
        args.directory, d_lower=args.d_lower, d_upper=args.d_upper, v_limit=args.v_limit
    ):
        print(path)
    return 0
