"""Running the points of a plan: one point (shared by every executor) and the local pool.

Interrupting (SIGINT to the sweep, or Ctrl-C to its process group) stops promptly:
queued points are cancelled, running ones end as ``failed`` ("interrupted"), and
the caller rewrites ``results.csv`` from what the run directories then hold.
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from granwaves.errors import InputError, RunFailed
from granwaves.rundir import (
    LOCK_FILE,
    MANIFEST_FILE,
    atomic_write_json,
    clear_stale_outputs,
    read_manifest,
    run_lock,
)
from granwaves.runner import resumable, resume_run, run_scenario
from granwaves.scenario import spec_hash
from granwaves.sweep.collect import ensure_analysis, write_run_analysis
from granwaves.sweep.plan import Point
from granwaves.sweep.results import is_finished, summarize_run

#: set in a worker once it was interrupted: it then starts no further point
_STOPPING = False
#: true while a worker runs a point (only then does SIGINT interrupt it)
_RUNNING = False


def run_point(sweep_dir: Path, point: Point, engine: str = "lammps", plot: bool = False) -> dict:
    """Run one point into ``DIR/runs/<run_id>`` unless it is finished or being run.

    Returns the point's summary row plus ``"skipped": True`` when nothing was done.
    A failing run is recorded (manifest ``failed``) and not raised; so is a point
    refused before it started (e.g. discs that cannot be packed), with its reason, and
    one that failed before its run directory was written (the settling of
    ``init = "settled"``, which runs before: its error would otherwise leave the
    directory empty and the point uncounted, "pending", on every resume).

    Holding the lock, nothing else writes the directory (the lock is an ``flock``: a
    dead process holds none), so the leftovers of an interrupted run of this point
    (its files without a manifest, or with an unreadable one) are cleared and the point
    runs again. A lock held by a live process (another sweep running this point) is
    respected: the point is skipped, said on stderr, and stays "pending" in the table.
    """
    run_dir = Path(sweep_dir) / "runs" / point.run_id
    if _STOPPING:
        return {"run_id": point.run_id, "status": "pending", "skipped": True}
    with run_lock(run_dir) as mine:
        if not mine:
            sys.stderr.write(
                f"granwaves sweep: {point.run_id}: skipped, another live process holds "
                f"{run_dir / LOCK_FILE} (it is running this point); resume when it ends\n"
            )
            return {"run_id": point.run_id, "status": "busy", "skipped": True}
        if is_finished(run_dir, point):
            reanalysed = ensure_analysis(run_dir)  # one set of analysis options per table
            return {"run_id": point.run_id, **summarize_run(run_dir), "skipped": not reanalysed}
        if read_manifest(run_dir) is None:  # an interrupted run's leftovers, if any
            clear_stale_outputs(run_dir)

        global _RUNNING
        _RUNNING = True
        try:
            if not _resumed(run_dir, point, plot):  # a killed run's checkpoint: continued
                run_scenario(point.spec, run_dir, engine, quiet=True, plot=plot)
            write_run_analysis(run_dir)
        except RunFailed as exc:
            if read_manifest(run_dir) is None:  # failed before the run wrote anything
                record_refused(run_dir, point, engine, str(exc), "failed before the run")
            # else the manifest says failed, with the reason
        except InputError as exc:
            record_refused(run_dir, point, engine, str(exc))
        finally:
            _RUNNING = False
        return {"run_id": point.run_id, **summarize_run(run_dir), "skipped": False}


def _resumed(run_dir: Path, point: Point, plot: bool) -> bool:
    """Continue the point's killed or timed-out run from its checkpoint (the sweep holds
    the lock); False when there is none to continue or it cannot be resumed (then the
    point runs again from its start)."""
    if not resumable(run_dir, point.spec):
        return False
    try:
        resume_run(run_dir, point.spec, quiet=True, plot=plot, lock=False)
    except InputError as exc:
        sys.stderr.write(f"granwaves sweep: {point.run_id}: not resumed ({exc}); run again\n")
        return False
    return True


def record_refused(
    run_dir: Path, point: Point, engine: str, reason: str, how: str = "refused before the run"
) -> None:
    """A ``failed`` manifest for a point refused (or failed) before its run started."""

    manifest = {
        "status": "failed",
        "engine": engine,
        "spec_hash": spec_hash(point.spec),
        "seed": point.scenario.particles.seed,
        "error": f"{how}: {reason}",
    }
    atomic_write_json(run_dir / MANIFEST_FILE, manifest)


def _stop_worker(signum, frame) -> None:
    """SIGINT in a worker: start no further point, interrupt the running one (once:
    a second SIGINT must not cut short the ``failed`` manifest being written)."""
    global _STOPPING
    first = not _STOPPING
    _STOPPING = True
    if first and _RUNNING:
        raise KeyboardInterrupt


def _worker_init() -> None:
    """Worker initializer: SIGKILL when the sweep process dies (Linux prctl), and
    SIGINT or SIGTERM stops the worker's points (:func:`_stop_worker`)."""
    signal.signal(signal.SIGINT, _stop_worker)
    signal.signal(signal.SIGTERM, _stop_worker)  # scancel, kill: the same
    signal.signal(signal.SIGHUP, _stop_worker)  # a closed terminal: the same
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        if os.getppid() == 1:  # parent already gone before prctl took effect
            os._exit(1)


def _interrupt_pool(pool: ProcessPoolExecutor, futures) -> None:
    """Cancel queued points, interrupt the running ones, wait briefly for them."""

    for fut in futures:
        fut.cancel()
    workers = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)  # idle workers get their sentinel
    for proc in workers:
        if proc.is_alive():
            os.kill(proc.pid, signal.SIGINT)
    deadline = time.monotonic() + 10.0
    for proc in workers:
        proc.join(max(0.0, deadline - time.monotonic()))
        if proc.is_alive():
            proc.kill()


def _row(fut, sweep_dir: Path, point: Point) -> dict:
    """A finished future's row; a point whose worker raised is recorded, not fatal."""
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - one point must not end the sweep
        sys.stderr.write(f"granwaves sweep: {point.run_id}: {type(exc).__name__}: {exc}\n")
        return {"run_id": point.run_id, **summarize_run(Path(sweep_dir) / "runs" / point.run_id)}


def run_local(
    sweep_dir: Path, points: list[Point], jobs: int, engine: str, plot: bool, on_done
) -> list[dict]:
    """Run points on ``jobs`` worker processes (one LAMMPS each); ``on_done(row)`` after each."""
    rows: list[dict] = []
    if jobs <= 1:
        for p in points:
            rows.append(run_point(sweep_dir, p, engine, plot))
            on_done(rows[-1])
        return rows

    # fork starts workers without re-importing anything; it is safe while this process
    # has not loaded LAMMPS/MPI itself (the sweep command never does), else spawn
    ctx = mp.get_context("spawn" if "lammps" in sys.modules else "fork")
    pool = ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_worker_init)
    futures = {pool.submit(run_point, sweep_dir, p, engine, plot): p for p in points}
    try:
        for fut in as_completed(futures):
            rows.append(_row(fut, sweep_dir, futures[fut]))
            on_done(rows[-1])
    except KeyboardInterrupt:
        _interrupt_pool(pool, futures)
        raise
    pool.shutdown(wait=True)
    return rows
