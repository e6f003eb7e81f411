"""``granwaves waves FIELDS.npz [--json]``: density-wave speeds of a fields file.

Two methods (space-time correlation, 2-D Fourier spectrum), block errors, every
significant wave with its direction, an aliasing guard. ``--json`` prints one object:
``{"speed", "stderr", "method", "direction", "status", "waves": [...], ...}``.
"""

from __future__ import annotations

import argparse
import json

from granwaves.analysis import DEFAULT_SKIP
from granwaves.errors import InputError

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser, so `granwaves waves --help`
# takes 23 ms here, and would wait 270 ms more with them at the top
# (min of 7 timed imports, 2 cores).


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("fields", help="fields.npz (docs/design.md keys)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--blocks", type=int, default=8, help="time blocks for the errors (8)")
    p.add_argument(
        "--skip",
        type=float,
        default=DEFAULT_SKIP,
        help=f"fraction of the record dropped first, as in analyze ({DEFAULT_SKIP})",
    )
    p.add_argument(
        "--max-bins-per-sample",
        type=float,
        default=1.0,
        help="aliasing guard: faster waves are flagged, not measured (1.0)",
    )


def _options(args: argparse.Namespace):
    # lazy: granwaves.analysis.wavecore +77 ms at import (bench_imports.py)
    from granwaves.analysis.wavecore import WaveOptions

    if args.blocks < 4:
        raise InputError(f"--blocks must be at least 4, got {args.blocks}")
    if not args.max_bins_per_sample > 0:
        raise InputError("--max-bins-per-sample must be positive")
    if not 0 <= args.skip < 1:
        raise InputError(f"--skip must be in [0, 1), got {args.skip}")
    return WaveOptions(n_blocks=args.blocks, max_bins_per_sample=args.max_bins_per_sample)


def _describe(result: dict) -> str:
    # lazy: granwaves.analysis.wave_methods +13 ms at import (bench_imports.py)
    from granwaves.analysis.wave_methods import per_run_methods

    lines = [f"status: {result['status']}"]
    for i, w in enumerate(result["waves"]):
        tag = "dominant" if i == 0 else f"wave {i + 1}"
        parts = []
        for m in (method.name for method in per_run_methods()):
            d = w[m]
            if d is None:
                parts.append(f"{m}: not found")
            elif d["aliased"]:
                parts.append(f"{m}: aliased ({d['bins_per_sample']:.2f} bins/sample)")
            else:
                err = d["stderr"]
                parts.append(
                    f"{m}: {d['speed']:+.4g} ± {err:.2g}"
                    if err is not None
                    else f"{m}: {d['speed']:+.4g}"
                )
        agree = {True: "agree", False: "DISAGREE", None: ""}[w["agree"]]
        lines.append(f"{tag} ({w['direction']}): " + "; ".join(parts) + f" cm/s {agree}")
    lines += [f"note: {n}" for n in result["notes"]]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    # lazy: granwaves.analysis.waves +96 ms, granwaves.fields +77 ms, granwaves.rundir +19 ms,
    #   granwaves.stats +82 ms at import (bench_imports.py)
    from granwaves.analysis.waves import measure_waves
    from granwaves.fields import load_fields
    from granwaves.rundir import jsonable
    from granwaves.stats import autocorrelation_time

    opts = _options(args)
    fields = load_fields(args.fields).skip_transient(args.skip)
    # the same blocks as analyze: at least 2 tau of the pattern and of the flow velocity
    tau_flow = autocorrelation_time(fields.cm_velocity())
    result = measure_waves(fields, opts, fields_tau=tau_flow).as_dict()
    result["file"] = str(args.fields)
    result["steady_state_filter"] = {
        "applied": False,
        "reason": "wave speeds use every bin"
        + ("" if fields.has_forces else "; the file has no wall_fy/mass/gravity"),
    }
    if args.json:
        print(json.dumps(jsonable(result)))
    else:
        print(_describe(result))
    return 0
