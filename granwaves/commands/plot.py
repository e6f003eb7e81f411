"""``granwaves plot DIR``: density.png and velocity.png like the paper's Fig. mdtube."""

from __future__ import annotations

import argparse


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("directory", help="run directory holding fields.npz")
    p.add_argument("--d-lower", type=float, help="density drawn white (default 0)")
    p.add_argument("--d-upper", type=float, help="density drawn black, above --d-lower (30)")
    p.add_argument("--v-limit", type=float, help="v - v_cm drawn white/black at +-v, positive (60)")


def run(args: argparse.Namespace) -> int:
    from granwaves.plot import plot_run

    for path in plot_run(
        args.directory, d_lower=args.d_lower, d_upper=args.d_upper, v_limit=args.v_limit
    ):
        print(path)
    return 0
