"""``granwaves sweep SWEEP.toml [-o DIR] [-j N] [--executor local|slurm]``, ``--collect DIR``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from granwaves.errors import InputError

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser, so `granwaves sweep --help`
# takes 18 ms here, and would wait 288 ms more with them at the top
# (min of 7 timed imports, 2 cores).


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("sweep", nargs="?", help="sweep file (TOML): base, [set], [grid], [[points]]")
    p.add_argument("-o", "--output", help="sweep directory (default: sweeps/<sweep name>)")
    p.add_argument(
        "-j",
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="worker processes for the local executor (default: all cores)",
    )
    p.add_argument(
        "--executor",
        choices=("local", "slurm"),
        default="local",
        help="local: a pool of -j worker processes on this machine (default); "
        "slurm: one SLURM job array, a task per run (sbatch must be reachable)",
    )
    p.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key in every point, e.g. --set run.steps=20000 "
        "(repeatable; a key the sweep varies is refused)",
    )
    p.add_argument("--engine", default="lammps", help="lammps (default), numpy or liggghts")
    p.add_argument("--plots", action="store_true", help="draw density/velocity.png per run")
    p.add_argument("--no-wait", action="store_true", help="slurm: submit and return")
    p.add_argument(
        "--sbatch-arg",
        action="append",
        default=[],
        metavar="ARG",
        help="slurm: extra sbatch argument, e.g. --sbatch-arg=--partition=short",
    )
    p.add_argument(
        "--collect",
        metavar="DIR",
        help="rebuild DIR/results.csv from what the runs (or a cluster) left",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="sweep into a directory holding another sweep, a run or other files",
    )
    p.add_argument(
        "--array-limit",
        type=int,
        metavar="N",
        help="slurm: at most N array tasks at once (sbatch --array=0-M%%N)",
    )
    p.add_argument(
        "--wait-timeout",
        type=float,
        metavar="S",
        help="slurm: stop waiting after S seconds (the array goes on; --collect later)",
    )
    p.add_argument("--task", metavar="DIR", help=argparse.SUPPRESS)
    p.add_argument("--index", type=int, help=argparse.SUPPRESS)
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:

    if args.task:
        return _task(args)
    if args.collect:
        return _collect(Path(args.collect), args)
    if not args.sweep:
        raise InputError("give a sweep file, or --collect DIR")
    if args.jobs < 1:
        raise InputError(f"-j must be at least 1, got {args.jobs}")
    if args.array_limit is not None and args.array_limit < 1:
        raise InputError(f"--array-limit must be at least 1, got {args.array_limit}")
    if args.wait_timeout is not None and not args.wait_timeout > 0:
        raise InputError(f"--wait-timeout must be positive, got {args.wait_timeout}")
    # lazy: granwaves.sweep.batch +260 ms, granwaves.sweep.plan +160 ms, granwaves.sweep.table +143
    #   ms at import (bench_imports.py)
    from granwaves.sweep.batch import run_points
    from granwaves.sweep.plan import load_plan
    from granwaves.sweep.table import status_counts

    points = load_plan(args.sweep, args.sets)
    out = Path(args.output) if args.output else Path("sweeps") / Path(args.sweep).stem

    def submitted(job: str) -> None:
        sys.stderr.write(
            f"granwaves sweep: submitted SLURM job array {job} ({len(points)} tasks) for {out}\n"
        )
        if args.no_wait:
            sys.stderr.write(f"collect later with: granwaves sweep --collect {out}\n")

    rows = run_points(
        points,
        out,
        str(args.sweep),
        jobs=args.jobs,
        executor=args.executor,
        engine=args.engine,
        plots=args.plots,
        wait=not args.no_wait,
        sbatch_args=args.sbatch_arg,
        on_row=_bar(len(points), args.quiet),
        on_submit=submitted,
        overwrite=args.overwrite,
        array_limit=args.array_limit,
        wait_timeout_s=args.wait_timeout,
    )
    if args.executor == "slurm" and args.no_wait:
        return 0
    return _summary(out, rows, status_counts(rows))


def _lines(total: int):
    """Without a terminal (a SLURM log, nohup): one line per finished run."""
    state = {"done": 0}

    def update(row: dict) -> None:
        state["done"] += 1
        sys.stderr.write(
            f"granwaves sweep: {state['done']}/{total} runs done "
            f"({100 * state['done'] // total}%), {row['run_id']} {row.get('status')}\n"
        )
        sys.stderr.flush()

    return update


def _bar(total: int, quiet: bool):
    if quiet:
        return lambda row: None
    if not sys.stderr.isatty():
        return _lines(total)
    # lazy: tqdm +40 ms at import (bench_imports.py)
    from tqdm import tqdm

    bar = tqdm(total=total, unit="run", file=sys.stderr)

    def update(row: dict) -> None:
        bar.update(1)
        bar.set_postfix_str(f"{row['run_id'][:30]} {row.get('status')}")
        if bar.n >= total:
            bar.close()

    return update


def _summary(out: Path, table, counts: dict[str, int]) -> int:
    parts = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
    sys.stderr.write(f"granwaves sweep: {len(table)} runs ({parts}) -> {out / 'results.csv'}\n")
    for row in table:
        if row.get("status") == "failed":
            sys.stderr.write(f"  failed {row['run_id']}: {row.get('error') or ''}\n")
    return 1 if counts.get("failed") or counts.get("pending") or counts.get("running") else 0


def _task(args: argparse.Namespace) -> int:
    """One SLURM array task: run point ``--index`` of the plan in ``--task DIR``."""
    # lazy: granwaves.sweep.execute +337 ms, granwaves.sweep.plan +160 ms at import
    #   (bench_imports.py)
    from granwaves.sweep.execute import run_point
    from granwaves.sweep.plan import read_plan

    _, points = read_plan(Path(args.task))
    if args.index is None or not 0 <= args.index < len(points):
        raise InputError(f"--index must be in [0, {len(points)}), got {args.index}")
    row = run_point(Path(args.task), points[args.index], args.engine, args.plots)
    print(f"{row['run_id']}: {row.get('status')}")
    return 0 if row.get("status") == "ok" else 1


def _collect(directory: Path, args: argparse.Namespace) -> int:
    """Results from what runs left: granwaves runs, or plain-lmp runs of a bundle."""
    # lazy: granwaves.rundir +21 ms, granwaves.scenario +131 ms, granwaves.sweep.bundles +196 ms,
    #   granwaves.sweep.collect +295 ms, granwaves.sweep.plan +160 ms, granwaves.sweep.table +143 ms
    #   at import (bench_imports.py)
    from granwaves.rundir import MANIFEST_FILE, SPEC_FILE, read_json_object, read_manifest
    from granwaves.scenario import load
    from granwaves.sweep.bundles import finalize_bundle_run
    from granwaves.sweep.collect import collect_points, write_run_analysis
    from granwaves.sweep.plan import read_plan
    from granwaves.sweep.table import status_counts, write_results

    if not directory.is_dir():
        raise InputError(f"--collect {directory}: no such directory")
    if not (directory / "sweep_plan.json").is_file() and (directory / SPEC_FILE).is_file():
        spec = load(directory / SPEC_FILE)
        found, problem = read_json_object(directory / MANIFEST_FILE)
        if problem != "missing" and "collected" not in (found or {}):
            raise InputError(
                f"{directory}/manifest.json: "
                + (f"is {problem}; " if found is None else "was written by a granwaves run; ")
                + "--collect rewrites only the manifests it wrote itself (plain-lmp bundle "
                "runs); rerun the run, or analyse it with granwaves analyze"
            )
        if not finalize_bundle_run(directory, spec):
            raise InputError(f"{directory}: the run has not finished (log.lammps incomplete)")
        manifest = read_manifest(directory) or {}
        if manifest.get("status") != "ok":
            sys.stderr.write(f"granwaves sweep: {directory} failed: {manifest.get('error')}\n")
            return 1
        write_run_analysis(directory)
        sys.stderr.write(f"granwaves sweep: collected {directory}\n")
        return 0
    keys, points = read_plan(directory)
    done = collect_points(directory, points)
    for what, names in done.items():
        if what in ("kept aside", "analysed"):
            sys.stderr.write(f"granwaves sweep: {what}: {', '.join(names)}\n")
    table = write_results(directory, keys, points)
    return _summary(directory, table, status_counts(table))
