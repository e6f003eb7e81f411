"""``granwaves calibrate TARGETS SWEEP [SWEEP...] [-o DIR] [-j N] [--executor ...] [--quick]``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from granwaves.errors import InputError

if TYPE_CHECKING:
    from granwaves.calibrate.calibration import Calibration

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser, so `granwaves calibrate --help`
# takes 18 ms here, and would wait 1325 ms more with them at the top
# (min of 7 timed imports, 2 cores).


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("targets", help="targets file (TOML, [[target]] tables)")
    p.add_argument("sweeps", nargs="+", help="sweep file(s) over the parameters to infer")
    p.add_argument("-o", "--output", help="calibration directory (default: calibrations/<name>)")
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1, help="worker processes")
    p.add_argument("--executor", choices=("local", "slurm"), default="local")
    p.add_argument("--engine", default="lammps", help="lammps (default) or numpy")
    p.add_argument(
        "--sbatch-arg", action="append", default=[], metavar="ARG", help="slurm: sbatch argument"
    )
    p.add_argument(
        "--parameter",
        action="append",
        metavar="KEY",
        help="a calibrated scenario key (repeatable; default: the keys the sweeps vary, "
        "minus particles.seed and the targets' point keys)",
    )
    p.add_argument(
        "--level", type=float, default=0.68, help="confidence level of the best region (0.68)"
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="one seed, runs 1/10 as long, <= 3 values per parameter (a few minutes; CI)",
    )
    p.add_argument("--collect", action="store_true", help="do not run: evaluate what the runs left")
    p.add_argument(
        "--skip-missing",
        action="store_true",
        help="drop (and list) targets whose point is in none of the sweeps instead of failing",
    )


def run(args: argparse.Namespace) -> int:
    # lazy: granwaves.calibrate.calibration +1175 ms at import (bench_imports.py)
    from granwaves.calibrate.calibration import calibrate

    if args.jobs < 1:
        raise InputError(f"-j must be at least 1, got {args.jobs}")
    if not 0 < args.level < 1:
        raise InputError(f"--level must be in (0, 1), got {args.level}")
    default = Path("calibrations") / (Path(args.sweeps[0]).stem + ("_quick" if args.quick else ""))
    result = calibrate(
        args.targets,
        args.sweeps,
        Path(args.output) if args.output else default,
        args.jobs,
        quick=args.quick,
        engine=args.engine,
        executor=args.executor,
        sbatch_args=args.sbatch_arg,
        parameters=args.parameter,
        level=args.level,
        collect=args.collect,
        skip_missing=args.skip_missing,
        announce=lambda line: sys.stderr.write(f"granwaves calibrate: {line}\n"),
    )
    return _report(result)


def _report(result: Calibration) -> int:
    """One paragraph on stderr: the best point, its intervals, the runs that failed."""
    out, summary, failed = result.out, result.summary, result.failed_runs
    if summary.get("best") is None:
        sys.stderr.write(
            f"granwaves calibrate: no parameter point has every target evaluated "
            f"({failed} failed or pending runs); see {out / fit_csv()}\n"
        )
        return 1
    g = summary["goodness"]
    best = ", ".join(f"{k} = {v}" for k, v in summary["best"].items())
    sys.stderr.write(
        f"granwaves calibrate: best {best}: chi2 = {g['chi2_min']:.4g} for "
        f"{g['n_targets']} targets; {len(summary['region']['points'])} point(s) within "
        f"delta-chi2 {summary['region']['delta']:.3g} -> {out / fit_csv()}, {out / 'best.json'}\n"
    )
    for k, iv in summary["intervals"].items():
        if iv.get("categorical"):
            sys.stderr.write(f"  {k}: best {iv['best']}, in region: {', '.join(iv['in_region'])}\n")
        elif iv.get("low") is not None:
            lo = ("<= " if iv["low_open"] else "") + f"{iv['low']:.4g}"
            hi = ("> " if iv["high_open"] else "") + f"{iv['high']:.4g}"
            sys.stderr.write(f"  {k}: {iv['best']:.4g}  [{lo}, {hi}] ({summary['level']:.0%})\n")
    if summary.get("intervals_scaled"):
        s2 = g["scale_factor_squared"]
        sys.stderr.write(
            f"  chi2/dof = {s2:.3g}: the best point does not fit; intervals with delta-chi2 "
            f"x {s2:.3g}:\n"
        )
        for k, iv in summary["intervals_scaled"].items():
            lo = ("<= " if iv["low_open"] else "") + f"{iv['low']:.4g}"
            hi = ("> " if iv["high_open"] else "") + f"{iv['high']:.4g}"
            sys.stderr.write(f"  {k}: {iv['best']:.4g}  [{lo}, {hi}]\n")
    if failed:
        sys.stderr.write(f"  {failed} runs failed or were invalid (excluded; see the sweeps)\n")
    return 0


def fit_csv() -> str:
    # lazy: granwaves.calibrate.fit +1280 ms at import (bench_imports.py)
    from granwaves.calibrate.fit import CSV_FILE

    return CSV_FILE
