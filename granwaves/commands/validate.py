"""``granwaves validate [--quick | --full] [--json] [--case NAME]... [--keep DIR]``

Cross-checks the lammps and numpy engines against each other and against
independent references (see :mod:`granwaves.validate.suite` for the cases). Exit 0
when every case passes, 1 when one fails. ``--json`` prints
``{"passed": bool, "cases": [{"name", "passed", ...figures}]}`` and nothing else on
stdout. Heavy imports happen inside :func:`run`.
"""

from __future__ import annotations

import argparse
import json
import sys

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser, so `granwaves validate --help`
# takes 16 ms here, and would wait 147 ms more with them at the top
# (min of 7 timed imports, 2 cores).


def add_arguments(p: argparse.ArgumentParser) -> None:
    size = p.add_mutually_exclusive_group()
    size.add_argument(
        "--quick", action="store_true", help="the short set the test suite runs (~40 s)"
    )
    size.add_argument(
        "--full", action="store_true", help="the full set (default; the N=225 tube for 1e5 steps)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--case", dest="cases", action="append", default=[], metavar="NAME", help="run only NAME"
    )
    p.add_argument("--keep", metavar="DIR", help="keep the validation runs in DIR")


def _f(x, spec: str) -> str:
    """``x`` formatted, or ``-`` for a missing / NaN figure (JSON null)."""
    if x is None or x != x:
        return "-"
    return format(x, spec)


def summary(case: dict) -> str:
    """One line of figures for a case."""
    name = case["name"]
    if "error" in case:
        return f"{name}: ERROR {case['error']}"
    parts = []
    if "figures" in case:  # a case that formats its own figures (liggghts cases)
        parts.append(case["figures"])
    elif "engines" in case and "reference" in case and "restitution" in case["reference"]:
        for label, e in case["engines"].items():
            parts.append(
                f"{label} e {e['restitution_rel_error']:.1e} t_c {e['contact_time_rel_error']:.1e}"
            )
    elif "engines" in case:
        for label, e in case["engines"].items():
            errs = [v for k, v in e.items() if k.endswith("error")]
            parts.append(f"{label} max rel error {max(errs):.1e}")
    elif "growth_rate_per_s" in case:
        parts.append(
            f"dx <= {_f(case['max_position_difference_to_horizon'], '.1e')} cm up to step "
            f"{case['horizon_steps']} (tol {case['position_tolerance']:g}), bit-identical to "
            f"step {case['bit_identical_until_step']}, "
            f"growth {_f(case['growth_rate_per_s'], '.3g')}/s "
            f"(seeded {_f(case.get('seeded_growth_rate_per_s'), '.3g')}/s)"
        )
    elif "comparison" in case:
        for key, c in case["comparison"].items():
            parts.append(f"{key} |z| {c['max_abs_z']:.2f}/{c['critical_z']:.2f}")
    elif "collision_dt_1e-6" in case:
        for label, e in case["collision_dt_1e-6"].items():
            parts.append(f"{label} e {e['restitution_rel_error']:.1e}")
    verdict = "ok  " if case["passed"] else "FAIL"
    return f"{verdict} {name}: " + "; ".join(parts) + f"  ({case.get('wall_s', 0.0):.1f} s)"


def run(args: argparse.Namespace) -> int:
    # lazy: granwaves.rundir +22 ms, granwaves.validate.suite +112 ms at import (bench_imports.py)
    from granwaves.rundir import jsonable
    from granwaves.validate.suite import run_suite

    def report(case: dict) -> None:
        if not args.json:
            sys.stderr.write(summary(case) + "\n")
            sys.stderr.flush()

    result = run_suite(quick=args.quick, workdir=args.keep, only=args.cases or None, report=report)
    if args.json:
        print(json.dumps(jsonable(result)))
    else:
        word = "passed" if result["passed"] else "FAILED"
        n_ok = sum(c["passed"] for c in result["cases"])
        sys.stderr.write(
            f"granwaves validate ({result['suite']}): {word}, {n_ok}/{len(result['cases'])} "
            f"cases in {result['wall_s']:.0f} s\n"
        )
    return 0 if result["passed"] else 1
