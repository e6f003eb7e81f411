"""``granwaves run SPEC.toml [-o DIR] [--engine lammps|numpy|liggghts] [--set KEY=VALUE]...``"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="scenario file (TOML); see workflows/tube.toml")
    p.add_argument("-o", "--output", help="run directory (default: runs/<spec name>)")
    p.add_argument("--engine", default="lammps", help="lammps (default), numpy or liggghts")
    p.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set particles.count=337 (repeatable)",
    )
    p.add_argument("--np", type=int, default=1, help="MPI ranks (mpiexec -n NP lmp -in deck.lmp)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-plot", action="store_true", help="skip density.png / velocity.png")
    p.add_argument("--json", action="store_true", help="print the manifest as JSON")


def run(args: argparse.Namespace) -> int:
    from granwaves.runner import run_scenario
    from granwaves.scenario import load

    spec = load(args.spec, args.sets)
    out = Path(args.output) if args.output else Path("runs") / Path(args.spec).stem
    manifest = run_scenario(
        spec, out, args.engine, quiet=args.quiet, plot=not args.no_plot, ranks=args.np
    )
    if args.json:
        print(json.dumps({"directory": str(out), **manifest}))
    else:
        rate = manifest.get("steps_per_s") or 0.0
        sys.stderr.write(
            f"granwaves run: {manifest['steps']} steps in {manifest['wall_s']:.2f} s "
            f"({rate:,.0f} steps/s) with {manifest['engine']} -> {out}\n"
        )
    return 0
