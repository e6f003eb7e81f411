"""``granwaves deck SPEC.toml|SWEEP.toml -o DIR``: a bundle that runs with plain LAMMPS."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from granwaves.errors import InputError

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser, so `granwaves deck --help`
# takes 13 ms here, and would wait 195 ms more with them at the top
# (min of 7 timed imports, 2 cores).


def add_arguments(p: argparse.ArgumentParser) -> None:
    # lazy: granwaves.scenario +153 ms at import (bench_imports.py)
    from granwaves.scenario import add_set_option

    p.add_argument("spec", help="scenario file, or a sweep file (one bundle, a job array)")
    p.add_argument("-o", "--output", required=True, help="bundle directory")
    p.add_argument(
        "--engine",
        default="lammps",
        choices=("lammps", "liggghts"),
        help="decks for plain LAMMPS (default) or plain LIGGGHTS",
    )
    add_set_option(p, "(repeatable; scenario files only)")


def is_sweep_file(path: str) -> bool:
    # lazy: granwaves.scenario +153 ms at import (bench_imports.py)
    from granwaves.scenario import read_toml

    raw = read_toml(path)
    return any(k in raw for k in ("grid", "points", "base", "replicas"))


def run(args: argparse.Namespace) -> int:
    # lazy: granwaves.sweep.bundles +229 ms at import (bench_imports.py)
    from granwaves.sweep.bundles import write_single_bundle, write_sweep_bundle

    out = Path(args.output)
    if is_sweep_file(args.spec):
        if args.sets:
            raise InputError("--set applies to scenario files; put overrides in the sweep's [set]")
        # lazy: granwaves.sweep.plan +134 ms at import (bench_imports.py)
        from granwaves.sweep.plan import load_plan

        points = load_plan(args.spec)
        write_sweep_bundle(points, out, args.spec, args.engine)
        sys.stderr.write(f"granwaves deck: {len(points)} runs -> {out} (sbatch array.sbatch)\n")
    else:
        # lazy: granwaves.scenario +153 ms at import (bench_imports.py)
        from granwaves.scenario import load

        write_single_bundle(load(args.spec, args.sets), out, args.spec, args.engine)
        code = "liggghts" if args.engine == "liggghts" else "lmp"
        sys.stderr.write(f"granwaves deck: -> {out} ({code} -in deck.lmp, or sbatch job.sbatch)\n")
    return 0
