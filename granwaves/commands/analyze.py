"""``granwaves analyze DIR [DIR ...] [-o OUT] [--json]``: a run's evidence for the paper.

Writes ``analysis.json`` (:meth:`granwaves.analysis.result.Analysis.to_json`: wave
``branches`` across the runs with between-run errors and kinetic / dynamic / advected
verdicts, validity, regimes, per-run waves, flux-density curves), ``branches.csv`` /
``branches.md``, ``flux_density.csv``, ``wave_speeds.csv`` / ``wave_speeds.md`` (one row
per run) and the figures ``flux_density.png``, ``waves.png`` (one per run when
several). Several DIRs (seeds of one point, or the paper's N = 150 ... 337) are
analysed together; their outputs go to ``-o OUT``. Exit 2 for bad input or a run too
short for a wave speed.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys

from granwaves.analysis import DEFAULT_SKIP, NOT_ENOUGH_DATA
from granwaves.errors import InputError

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser, so `granwaves analyze --help`
# takes 19 ms here, and would wait 287 ms more with them at the top
# (min of 7 timed imports, 2 cores).


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("directories", nargs="+", metavar="DIR", help="run directory (or several)")
    p.add_argument("-o", "--output", help="output folder (required with several DIRs)")
    p.add_argument("--json", action="store_true", help="print analysis.json on stdout")
    p.add_argument("-r", type=float, default=1.0, help="steady state: |F_wall + F_g| < r F_g (1)")
    p.add_argument(
        "--force-window",
        type=int,
        default=None,
        help="samples over which wall force and weight are averaged before the r test "
        "(default: the particles' residence time in a bin; 1 = instantaneous)",
    )
    p.add_argument(
        "--skip",
        type=float,
        default=DEFAULT_SKIP,
        help=f"transient fraction dropped ({DEFAULT_SKIP})",
    )
    p.add_argument("--blocks", type=int, default=8, help="time blocks for wave-speed errors (8)")
    p.add_argument("--bootstrap", type=int, default=400, help="bootstrap replicates (400)")
    p.add_argument("--degree", type=int, default=None, help="fit degree (default: AICc, 1-4)")
    p.add_argument("--max-bins-per-sample", type=float, default=1.0, help="aliasing guard (1.0)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument(
        "--cg",
        action="store_true",
        help="also coarse-grain each run's dump: fields.nc (binned and kernel fields, "
        "netCDF) and fields_cg.png (granwaves.coarse)",
    )
    p.add_argument("--cg-kernel", default="gaussian", help="gaussian (cut at 3 w) or lucy")
    p.add_argument("--cg-width", type=float, default=None, help="kernel sd w, cm (2 diameters)")
    p.add_argument(
        "--accept-modified",
        action="store_true",
        help="analyse runs whose files differ from the hashes their manifest recorded "
        "(refused otherwise); the outputs then say so",
    )


def _options(args: argparse.Namespace):
    # lazy: granwaves.analysis.character +82 ms, granwaves.analysis.flux +101 ms,
    #   granwaves.analysis.options +175 ms, granwaves.analysis.wavecore +113 ms at import
    #   (bench_imports.py)
    from granwaves.analysis.character import CharacterOptions
    from granwaves.analysis.flux import FluxOptions
    from granwaves.analysis.options import AnalysisOptions
    from granwaves.analysis.wavecore import WaveOptions

    if not args.r > 0:
        raise InputError(f"-r must be positive (inf keeps every bin), got {args.r}")
    if args.blocks < 4:
        raise InputError(f"--blocks must be at least 4, got {args.blocks}")
    if args.bootstrap < 20:
        raise InputError(f"--bootstrap must be at least 20, got {args.bootstrap}")
    if args.degree is not None and not 1 <= args.degree <= 6:
        raise InputError(f"--degree must be between 1 and 6, got {args.degree}")
    if args.force_window is not None and args.force_window < 1:
        raise InputError(f"--force-window must be at least 1, got {args.force_window}")
    if not args.max_bins_per_sample > 0:  # also refuses nan
        raise InputError(f"--max-bins-per-sample must be positive, got {args.max_bins_per_sample}")
    if not 0 <= args.skip < 1:
        raise InputError(f"--skip must be in [0, 1), got {args.skip}")
    return AnalysisOptions(
        skip=args.skip,
        waves=WaveOptions(n_blocks=args.blocks, max_bins_per_sample=args.max_bins_per_sample),
        flux=FluxOptions(
            r=args.r, n_boot=args.bootstrap, degree=args.degree, force_window=args.force_window
        ),
        character=CharacterOptions(n_blocks=args.blocks),
    )


def run(args: argparse.Namespace) -> int:
    # lazy: pathlib +4.8 ms at import (bench_imports.py)
    from pathlib import Path

    # lazy: granwaves.analysis.fieldsio +191 ms, granwaves.analysis.pipeline +247 ms,
    #   granwaves.analysis.result +155 ms, granwaves.analysis.tables +87 ms at import
    #   (bench_imports.py)
    from granwaves.analysis.fieldsio import load_run
    from granwaves.analysis.pipeline import analyze_runs
    from granwaves.analysis.result import write_outputs
    from granwaves.analysis.tables import run_rows

    if len(args.directories) > 1 and not args.output:
        raise InputError("several run directories are analysed together: give -o OUT")
    opts = _options(args)
    if args.cg:  # a bad kernel or width is refused before the analysis runs
        # lazy: granwaves.coarse +618 ms, granwaves.coarse.kernels +615 ms at import
        #   (bench_imports.py)
        from granwaves.coarse import CGOptions
        from granwaves.coarse.kernels import make_kernel

        cg = CGOptions(args.cg_kernel, args.cg_width)
        make_kernel(cg.kernel, 1.0 if cg.width is None else cg.width)
    runs = [load_run(d, args.accept_modified) for d in args.directories]
    out = Path(args.output) if args.output else Path(args.directories[0])
    analysis = analyze_runs(runs, opts)
    data = write_outputs(analysis, out, figures=not args.no_figures)
    if args.cg:  # issue 26: fields.nc (and fields_cg.png) in each run directory
        # lazy: granwaves.coarse +618 ms at import (bench_imports.py)
        from granwaves.coarse import coarse_grain_run

        for r in runs:
            coarse_grain_run(r, cg, write=True, figure=not args.no_figures)
    for notice in analysis.notices:
        sys.stderr.write(f"granwaves analyze: notice: {notice}\n")
    short = [r for r in analysis.runs if r.wave_status == NOT_ENOUGH_DATA]
    if args.json:
        print(json.dumps(data))
    else:
        for row in run_rows(analysis):
            sys.stdout.write(_summary_line(row) + "\n")
        for b in analysis.branches:
            sys.stdout.write(_branch_line(b) + "\n")
        for w in analysis.waves:
            sys.stdout.write(_wave_line(w) + "\n")
        sys.stdout.write(f"wrote {out / 'analysis.json'}\n")
    if short:
        sys.stderr.write(
            "granwaves analyze: "
            + "; ".join(f"{r.path}: {_reason(_with_source(r))}" for r in short)
            + "\n"
        )
        return 2
    return 0


def _pm(v, e) -> str:
    if v is None or not math.isfinite(v):
        return "n/a"
    return f"{v:+.4g}" + (f" ± {e:.2g}" if e is not None and math.isfinite(e) else "")


def _summary_line(r: dict) -> str:
    wave = _pm(r["wave_speed"], r["wave_speed_err"])
    valid = "" if r["valid"] else "  INVALID"
    return (
        f"{r['run']}: N={r['N']:g} <n>={r['mean_density']:.4g}  wave {wave} "
        f"cm/s ({r['method']})  dj/dn {_pm(r['flux_slope'], r['flux_slope_err'])} cm/s  "
        f"agree={r['speed_slope_agree']}  verdict={r['verdict']}  regime={r['regime']}  "
        f"[{_reason(r['status'])}]{valid}"
    )


def _branch_line(b) -> str:
    weak = " (weak)" if b.weak_only else ""
    return (
        f"branch {b.direction}{weak}: {_pm(b.speed.mean, b.speed.err)} cm/s in "
        f"{b.n_runs}/{b.n_runs_total} runs  verdict={b.verdict}"
    )


def _wave_line(w) -> str:
    """One physical wave: its speed, then every method's (granwaves.analysis.physical_waves)."""
    methods = ", ".join(f"{m} {_pm(v.mean, v.err)}" for m, v in w.methods.items())
    flag = "" if not w.disagreements else "  METHODS DISAGREE"
    return (
        f"wave {w.direction}: {_pm(w.speed.mean, w.speed.err)} cm/s ({methods}) in "
        f"{w.n_runs}/{w.n_runs_total} runs  verdict={w.verdict}{flag}"
    )


def _with_source(r) -> str:
    """The run's wave-status reason with the file its fields came from put back."""
    prefix = f"{NOT_ENOUGH_DATA}: "
    return r.wave_status_reason.replace(prefix, f"{prefix}{r.fields.source}: ", 1)


def _reason(status: str) -> str:
    """A status without its source file and a repeated "not enough data: " prefix."""
    status = re.sub(r"\S+\.npz: ", "", str(status))
    while status.startswith("not enough data: not enough data"):
        status = status[len("not enough data: ") :]
    return status
