"""The one-rank LAMMPS run of a run directory, in a worker process that never loads numpy.

Why a process of its own: numpy's wheels bring OpenBLAS, which brings libgfortran and
libquadmath, and libquadmath's constructor registers printf handlers for ``%Q``
(``register_printf_specifier``). Once any handler is registered, glibc formats every
``printf`` through its slow path, and LAMMPS writes the dump with ``fprintf``: in a
process that has imported numpy the paper's tube (dump every 100 steps) integrates
3-4 % slower than without it; without a dump the two agree (``benchmarks/bench_printf.py``).
(numpy's OpenBLAS with its default thread pool slows LAMMPS by 7 % even without a dump;
``granwaves`` asks for one thread, and the worker loads no OpenBLAS at all.)
The worker (``python -m granwaves.engines.lammps_worker``) imports ``lammps`` and
nothing that imports numpy, and runs :class:`~granwaves.engines.lammps_session.LammpsSession`
exactly as the engine would in-process. It is started before the parent imports numpy
(:func:`prestart`, called by ``granwaves run``), so its own start-up — Python, the
LAMMPS libraries, ``import lammps`` — happens on the second core while the parent reads
the scenario and packs the discs.

Messages are JSON lines: the parent sends a job (directory, log file, set-up
commands, chunk sizes) on the worker's stdin; the worker answers ``{"version"}``,
``{"done": step}`` after every chunk, then ``{"finished": wall_s}`` or
``{"failed": LAMMPS's ERROR line}``, on a copy of its stdout (LAMMPS's own stdout goes
to /dev/null). A worker whose run finished waits for the next job, so the points of a
sweep run one after another in one worker per pool process (a fresh LAMMPS instance
each); one whose run failed is stopped. The worker ignores Ctrl-C (the parent stops
it) and dies with its parent (``PR_SET_PDEATHSIG``), so a killed ``granwaves run``
leaves no LAMMPS behind.
"""

from __future__ import annotations

import atexit
import ctypes
import json
import os
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from granwaves.engines.base import EngineResult
from granwaves.errors import RunFailed
from granwaves.rundir import LOG_FILE

#: the worker ``granwaves run`` started ahead of its run (see :func:`prestart`)
_spare: LammpsWorker | None = None


class LammpsWorker:
    """The parent's side: start the worker process, hand it runs, follow them."""

    def __init__(self) -> None:
        self.owner = os.getpid()
        self._idle = True  # waiting for a job (stdin EOF ends it)
        _stop_spare_at_exit()
        self._stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", __name__, str(os.getpid())],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            text=True,
        )

    def alive(self) -> bool:
        return self.proc.poll() is None and self.owner == os.getpid()

    def run(
        self,
        directory: Path,
        setup: str,
        chunks: list[int],
        progress: Callable[[int], None],
        log_file: str = LOG_FILE,
        exact_overlaps: dict | None = None,
        gas: dict | None = None,
        checkpoint: dict | None = None,
    ) -> EngineResult:
        """Run ``setup`` then ``chunks`` in ``directory``; ``progress(step)`` per chunk;
        ``exact_overlaps``: see :class:`~granwaves.engines.lammps_session.LammpsSession`;
        ``checkpoint``: ``{"every": steps, "wall_s": s before, "inertia": I / (m r^2),
        "resume": state or None}``
        (:mod:`granwaves.engines.lammps_checkpoint`)."""
        job = {"directory": str(Path(directory).resolve()), "log": log_file}
        job.update(setup=setup, chunks=chunks, exact_overlaps=exact_overlaps, gas=gas)
        job["checkpoint"] = checkpoint
        version, finished = "?", False
        self._idle = False
        try:
            self.proc.stdin.write(json.dumps(job) + "\n")
            self.proc.stdin.flush()
            for line in self.proc.stdout:
                try:
                    message = json.loads(line)
                except ValueError:  # a line cut by the worker's death
                    break
                if "version" in message:
                    version = message["version"]
                elif "done" in message:
                    progress(message["done"])
                elif "failed" in message:
                    raise RunFailed(message["failed"])
                elif "finished" in message:
                    finished = True
                    return EngineResult(
                        message["step"], message["finished"], {"lammps": version}, message["info"]
                    )
            raise RunFailed(self._died())
        except BrokenPipeError:
            raise RunFailed(self._died()) from None
        finally:
            self._idle = finished
            if finished:
                _keep(self)  # idle, for the next run
            else:
                self.stop()  # a worker whose run failed is not reused

    def _died(self) -> str:
        code = self.proc.wait()
        self._stderr.seek(0)
        tail = self._stderr.read().decode(errors="replace").strip().splitlines()[-1:]
        how = f"signal {-code}" if code < 0 else f"exit code {code}"
        return f"the LAMMPS worker process ended ({how}) before the run finished" + (
            f": {tail[0]}" if tail else ""
        )

    def stop(self) -> None:
        """End the worker and reap it: an idle one leaves when its stdin closes, a running
        one on SIGTERM after its current chunk; both finalise MPI first, so no
        ``/dev/shm/mpich_shm_*`` file is left (SIGKILL only if it does not end in
        :data:`STOP_WAIT_S`)."""
        running = not self._idle
        for stream in (self.proc.stdin, self.proc.stdout):
            try:
                stream.close()
            except OSError:
                pass
        if self.proc.poll() is None and running:
            self.proc.terminate()
        try:
            self.proc.wait(STOP_WAIT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._stderr.close()


#: how long :meth:`LammpsWorker.stop` waits for the worker to finalise MPI and leave (s)
STOP_WAIT_S = 10.0
_exit_hook_pid: int | None = None


def _stop_spare_at_exit() -> None:
    """Stop the idle worker when this process ends (a sweep's pool process or an API
    session too: forked children run multiprocessing's finalizers, not atexit), so the
    worker finalises MPI rather than die by PR_SET_PDEATHSIG."""
    global _exit_hook_pid
    if _exit_hook_pid == os.getpid():
        return
    _exit_hook_pid = os.getpid()
    # lazy: multiprocessing +6.3 ms at import (bench_imports.py)
    from multiprocessing import util

    atexit.register(discard_spare)
    util.Finalize(None, discard_spare, exitpriority=100)


def prestart() -> None:
    """Start a worker now, for the run this process is about to make (or keep the idle
    one a finished run left: a sweep's points share one per pool process)."""
    global _spare
    _spare = take()


def _keep(worker: LammpsWorker) -> None:
    """An idle worker after a finished run waits for the next one."""
    global _spare
    if _spare is None:
        _spare = worker
    else:
        worker.stop()


def take() -> LammpsWorker:
    """The worker :func:`prestart` started (or a finished run left), else a new one; a
    spare that died while idle is reaped."""
    global _spare
    worker, _spare = _spare, None
    if worker is not None and worker.alive():
        return worker
    if worker is not None and worker.owner == os.getpid():
        worker.stop()
    return LammpsWorker()


def discard_spare() -> None:
    """Stop the idle worker (``granwaves run`` at its end; refused input)."""
    global _spare
    worker, _spare = _spare, None
    if worker is not None and worker.owner == os.getpid():
        worker.stop()


def _forget_spare() -> None:
    """In a forked child (a sweep's pool): the parent's worker is the parent's."""
    global _spare
    _spare = None


os.register_at_fork(after_in_child=_forget_spare)


# ---- the worker process ------------------------------------------------------------------
def _die_with_parent(parent: int) -> None:
    """SIGKILL when the parent dies (even by SIGKILL), and no run if it already has."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:
        raise SystemExit(0)


def main(parent: int) -> int:
    reply = os.fdopen(os.dup(1), "w", buffering=1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # whatever LAMMPS prints does not mix with the replies
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides; it stops us
    signal.signal(signal.SIGHUP, signal.SIG_IGN)  # a closed terminal: the parent decides
    signal.signal(signal.SIGTERM, _stop)  # how the parent stops a running worker
    _die_with_parent(parent)

    # lazy: granwaves.engines.lammps_checkpoint +6.3 ms, granwaves.engines.lammps_libs +1.5 ms,
    #   granwaves.engines.lammps_session +2.7 ms at import (bench_imports.py)
    from granwaves.engines.lammps_checkpoint import resume_session, write_checkpoint
    from granwaves.engines.lammps_libs import load_libraries
    from granwaves.engines.lammps_session import LammpsSession, load_lammps

    def send(**message) -> None:
        reply.write(json.dumps(message) + "\n")

    session = None
    try:
        load_libraries()  # libraries and module now, while the parent prepares the run
        load_lammps()
        for line in sys.stdin:  # one job per line, until the parent closes the pipe
            job = json.loads(line)
            session = LammpsSession(
                Path(job["directory"]),
                job["setup"],
                log_file=job["log"],
                exact_overlaps=job["exact_overlaps"],
                gas=job.get("gas"),
            )
            checkpoint = job.get("checkpoint") or {}
            if checkpoint.get("resume"):
                resume_session(session, checkpoint["resume"], checkpoint["inertia"])
            end = session.step + sum(job["chunks"])
            send(version=session.version)
            for n in job["chunks"]:
                session.advance(n)
                every = checkpoint.get("every", 0)
                if every and session.step % every == 0 and session.step < end:
                    wall_s = checkpoint["wall_s"] + session.wall_s
                    write_checkpoint(session, wall_s, checkpoint["inertia"])
                send(done=session.step)
            result = session.close()
            wall_s = checkpoint.get("wall_s", 0.0) + result.wall_s
            send(finished=wall_s, step=result.steps, info=result.info)
    except RunFailed as exc:
        send(failed=str(exc))
    except _Stopped:
        pass  # the parent stops us (its run was interrupted): no reply is read any more
    except Exception as exc:  # reported to the parent, which records the run as failed
        send(failed=f"LAMMPS worker: {type(exc).__name__}: {exc}")
    finally:
        if session is not None:
            session.abort()
        # lazy: granwaves.engines.lammps_libs +1.0 ms at import (bench_imports.py)
        from granwaves.engines.lammps_libs import finalize_mpi

        finalize_mpi()  # MPICH's /dev/shm segment goes with MPI_Finalize
    return 0


class _Stopped(BaseException):
    """SIGTERM from the parent: leave the run between two chunks, finalise MPI."""


def _stop(signum, frame) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a second one ends at once
    raise _Stopped


if __name__ == "__main__":
    raise SystemExit(main(int(sys.argv[1])))
