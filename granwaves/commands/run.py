"""``granwaves run SPEC.toml [-o DIR] [--engine lammps|numpy] [--set KEY=VALUE]...``"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    from granwaves.scenario import add_set_option

    p.add_argument("spec", help="scenario file (TOML); see workflows/tube.toml")
    p.add_argument("-o", "--output", help="run directory (default: runs/<spec name>)")
    p.add_argument("--engine", default="lammps", help="lammps (default) or numpy")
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


def run(args: argparse.Namespace) -> int:
    from granwaves.engines.lammps_engine import check_ranks
    from granwaves.errors import InputError
    from granwaves.runner import run_scenario
    from granwaves.scenario import load
    from granwaves.sweep.results import run_lock

    check_ranks(args.np, args.oversubscribe)
    spec = load(args.spec, args.sets)
    out = Path(args.output) if args.output else Path("runs") / Path(args.spec).stem
    if out.exists() and not out.is_dir():
        raise InputError(f"-o {out} exists and is not a directory")
    created, had_lock = not out.exists(), (out / ".lock").exists()
    try:
        with run_lock(out) as mine:  # the lock a sweep's point takes on its run directory
            if not mine:
                raise InputError(f"-o {out} is being written by another granwaves process")
            manifest = run_scenario(
                spec,
                out,
                args.engine,
                quiet=args.quiet,
                plot=not args.no_plot,
                ranks=args.np,
                overwrite=args.overwrite,
            )
    except InputError:
        if not had_lock:  # refused before any work: leave nothing behind
            _remove_lock(out, created)
        raise
    if args.json:
        print(json.dumps({"directory": str(out), **manifest}))
    else:
        rate = manifest.get("steps_per_s") or 0.0
        sys.stderr.write(
            f"granwaves run: {manifest['steps']} steps in {manifest['wall_s']:.2f} s "
            f"({rate:,.0f} steps/s) with {manifest['engine']} -> {out}\n"
        )
    return 0


def _remove_lock(out: Path, created: bool) -> None:
    """Remove the lock file this command made, and ``out`` itself if it made it empty."""
    (out / ".lock").unlink(missing_ok=True)
    if created:
        try:
            out.rmdir()
        except OSError:
            pass
