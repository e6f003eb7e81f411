"""``granwaves export DIR --vtk``: a run's particles (every dump frame), its walls and a
``.pvd`` time series as VTK XML files for ParaView or OVITO (:mod:`granwaves.export.vtk`)."""

from __future__ import annotations

import argparse

from granwaves.errors import InputError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("directory", help="run directory holding spec.toml and dump.lammpstrj")
    p.add_argument(
        "--vtk",
        action="store_true",
        help="write VTK XML: particles_*.vtu per frame, walls.vtu, particles.pvd",
    )
    p.add_argument("-o", "--output", help="directory of the files (default DIR/vtk)")
    p.add_argument("--every", type=int, default=1, help="export every k-th frame (default 1)")


def run(args: argparse.Namespace) -> int:
    if not args.vtk:
        raise InputError("choose the export's format: --vtk (the one format today)")
    # lazy: granwaves.export.vtk (meshio, MDAnalysis) +751 ms at import (bench_imports.py)
    from granwaves.export.vtk import export_vtk

    done = export_vtk(args.directory, args.output, args.every)
    print(f"{len(done.frames)} frames, walls and the time series in {done.directory}")
    print(done.pvd)
    return 0
