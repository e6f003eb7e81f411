"""``granwaves run SPEC.toml [-o DIR] [--engine lammps|numpy|liggghts] [--set KEY=VALUE]...``"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from granwaves.errors import InputError

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser and to start the LAMMPS worker
# before numpy loads (``warm_up``): 15 ms here, 230 ms more with them at the top
# (min of 7 timed imports, 2 cores).


def add_arguments(p: argparse.ArgumentParser) -> None:
    # lazy: granwaves.scenario +110 ms at import (bench_imports.py)
    from granwaves.scenario import add_set_option

    p.add_argument(
        "spec",
        nargs="?",
        help="scenario file (TOML); see workflows/tube.toml (with --resume: optional, "
        "checked against the run's)",
    )
    p.add_argument(
        "--resume",
        metavar="DIR",
        help="continue the killed or timed-out run in DIR from its last checkpoint "
        "(run.checkpoint_every > 0)",
    )
    p.add_argument("-o", "--output", help="run directory (default: runs/<spec name>)")
    p.add_argument("--engine", default="lammps", help="lammps (default), numpy or liggghts")
    add_set_option(p)
    p.add_argument("--np", type=int, default=1, help="MPI ranks (mpiexec -n NP lmp -in deck.lmp)")
    p.add_argument(
        "--oversubscribe",
        action="store_true",
        help="allow --np above the number of cores (each rank then shares a core)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace what -o holds (by default a directory holding another run is refused)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or progress lines")
    p.add_argument("--no-plot", action="store_true", help="skip density.png / velocity.png")
    p.add_argument("--json", action="store_true", help="print the manifest as JSON")


def warm_up() -> None:
    """Start the LAMMPS worker process now: its Python, libraries and ``import lammps``
    load on the second core while this process reads the scenario and packs the discs
    (it is stopped unused if the run goes elsewhere or the input is refused)."""
    # lazy: granwaves.engines +41 ms at import (bench_imports.py)
    from granwaves.engines import lammps_worker

    lammps_worker.prestart()


def run(args: argparse.Namespace) -> int:
    """``granwaves run`` is :func:`granwaves.api.run` on :func:`granwaves.api.load_scenario`."""
    # lazy: granwaves.engines +41 ms at import (bench_imports.py)
    from granwaves.engines import lammps_worker

    try:
        return _run(args)
    finally:
        lammps_worker.discard_spare()  # not taken: refused input, another engine, --np > 1


def _run(args: argparse.Namespace) -> int:
    # lazy: granwaves.api +216 ms, granwaves.engines.lammps_engine +174 ms, granwaves.scenario +110
    #   ms at import (bench_imports.py)
    from granwaves.api import load_scenario
    from granwaves.api import run as run_api
    from granwaves.engines.lammps_engine import check_ranks
    from granwaves.scenario import parse_set

    check_ranks(args.np, args.oversubscribe)  # before the scenario is even read
    if args.resume is not None:
        return _resume(args)
    if args.spec is None:
        raise InputError("granwaves run needs a scenario file SPEC (or --resume DIR)")
    overrides = dict(parse_set(a) for a in args.sets)
    scenario = load_scenario(args.spec, overrides, origin="--set")
    out = Path(args.output) if args.output else Path("runs") / Path(args.spec).stem
    result = run_api(
        scenario,
        out,
        args.engine,
        args.np,
        progress=not args.quiet,
        plot=not args.no_plot,
        overwrite=args.overwrite,
        oversubscribe=args.oversubscribe,
    )
    manifest = result.manifest
    if args.json:
        print(json.dumps({"directory": str(out), **manifest}))
    else:
        rate = manifest.get("steps_per_s") or 0.0
        sys.stderr.write(
            f"granwaves run: {manifest['steps']} steps in {manifest['wall_s']:.2f} s "
            f"({rate:,.0f} steps/s) with {manifest['engine']} -> {out}\n"
        )
    return 0


def _resume(args: argparse.Namespace) -> int:
    """``granwaves run [SPEC] --resume DIR``: :func:`granwaves.runner.resume_run`."""
    # lazy: granwaves.api +211 ms, granwaves.runner +264 ms, granwaves.scenario +137 ms at
    #   import (bench_imports.py)
    from granwaves.api import load_scenario
    from granwaves.runner import Finished, resume_run
    from granwaves.scenario import parse_set

    if args.output is not None or args.overwrite or args.np != 1:
        raise InputError("--resume DIR continues DIR on one rank: drop -o, --overwrite, --np")
    spec = None
    if args.spec is not None or args.sets:
        if args.spec is None:
            raise InputError("--set with --resume needs the scenario file SPEC it changes")
        overrides = dict(parse_set(a) for a in args.sets)
        spec = load_scenario(args.spec, overrides, origin="--set").spec
    try:
        manifest = resume_run(args.resume, spec, quiet=args.quiet, plot=not args.no_plot)
    except Finished as done:
        sys.stderr.write(f"granwaves run: {done}\n")
        return 0
    if args.json:
        print(json.dumps({"directory": str(args.resume), **manifest}))
    else:
        step = manifest["resumed"][-1]["from_step"]
        sys.stderr.write(
            f"granwaves run: resumed at step {step}, {manifest['steps']} steps in "
            f"{manifest['wall_s']:.2f} s with {manifest['engine']} -> {args.resume}\n"
        )
    return 0
