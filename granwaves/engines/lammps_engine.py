"""Run a deck in-process through the ``lammps`` Python module.

The mpich wheel puts ``libmpi.so.12`` in ``<prefix>/lib``, which is not on the
loader's path; :func:`load_lammps` loads it with RTLD_GLOBAL before importing
``lammps`` so no user ever sets LD_LIBRARY_PATH (DESIGN.md, "Installing LAMMPS").

The deck's final ``run ${steps}`` is executed in chunks (``run N pre no post no``
after the first) so a progress bar can advance; this is the same integration as
one ``run`` (tested against ``lmp -in deck.lmp``).
"""

from __future__ import annotations

import ctypes
import os
import re
import site
import sys
import time
from pathlib import Path

from granwaves.deck import Deck
from granwaves.engines.base import Engine, EngineResult, Progress
from granwaves.errors import InputError, RunFailed
from granwaves.packing import Packing

_RUN_LINE = re.compile(r"^run\s+\$\{steps\}\s*$", re.MULTILINE)


def _mpi_candidates() -> list[Path]:
    prefixes = [sys.prefix, sys.base_prefix, site.getuserbase()]
    return [Path(p) / "lib" / "libmpi.so.12" for p in prefixes]


def load_lammps():
    """Import the ``lammps`` module after loading the MPI runtime it links against."""
    if "lammps" not in sys.modules:
        for candidate in _mpi_candidates():
            if candidate.is_file():
                ctypes.CDLL(str(candidate), mode=ctypes.RTLD_GLOBAL)
                break
    import lammps

    return lammps


def new_lammps(log_file: str = "none"):
    """A LAMMPS instance that writes its log to ``log_file`` and nothing to the screen."""
    lammps = load_lammps()
    return lammps.lammps(cmdargs=["-log", log_file, "-screen", "none", "-nocite"])


def split_run(deck_text: str) -> str:
    """The deck without its final ``run ${steps}`` (the engine runs the steps itself)."""
    matches = list(_RUN_LINE.finditer(deck_text))
    if not matches:
        raise RunFailed("deck.lmp has no final 'run ${steps}' line")
    return deck_text[: matches[-1].start()]


def error_line(log_path: Path, fallback: str) -> str:
    """LAMMPS's own ERROR line from the log, else ``fallback``."""
    try:
        lines = log_path.read_text(errors="replace").splitlines()
    except OSError:
        return fallback
    errors = [ln for ln in lines if ln.startswith("ERROR")]
    return errors[-1] if errors else fallback


def chunk_size(steps: int) -> int:
    """Steps per ``run`` call: about 100 progress updates, at least 1000 steps each."""
    return max(1000, steps // 100)


def mpi_command(np: int) -> list[str]:
    """``mpiexec -n NP lmp`` from the same environment as this Python (the mpich wheel)."""
    bindir = Path(sys.executable).parent
    mpiexec = bindir / "mpiexec"
    lmp = bindir / "lmp"
    if not mpiexec.is_file() or not lmp.is_file():
        raise RunFailed(
            f"mpiexec or lmp not found next to {sys.executable} (pip install lammps[mpi])"
        )
    return [str(mpiexec), "-n", str(np), str(lmp)]


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity, else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def check_ranks(np: int, oversubscribe: bool = False) -> None:
    """Refuse ``--np`` below 1, or above the cores unless ``oversubscribe``
    (ranks sharing a core busy-wait on each other: 80 steps/s instead of 30 000)."""
    if np < 1:
        raise InputError(f"--np must be at least 1, got {np}")
    cores = available_cores()
    if np > cores and not oversubscribe:
        raise InputError(
            f"--np {np} is more than the {cores} cores here; ranks sharing a core run "
            f"hundreds of times slower. Use --np {cores} or less, or --oversubscribe"
        )


def _term_when_parent_dies() -> None:
    """Child set-up for ``mpiexec``: SIGTERM when granwaves dies (even by SIGKILL:
    PR_SET_PDEATHSIG), so mpiexec takes its ranks down with it."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, 15)  # PR_SET_PDEATHSIG, SIGTERM


def run_mpiexec(cmd: list[str], cwd: Path) -> tuple[int, str]:
    """Run ``mpiexec`` in its own process group, tied to this process's life.

    Returns (exit code, stderr). If this process is interrupted or killed, the whole
    group (mpiexec, its proxies and ranks) is killed: no orphaned ranks.
    """
    import signal
    import subprocess

    proc = subprocess.Popen(
        cmd,
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=_term_when_parent_dies,
    )
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        _, err = proc.communicate()
    except BaseException:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(proc.pid, sig)
                proc.wait(timeout=5)
                break
            except (ProcessLookupError, subprocess.TimeoutExpired):
                continue
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)
    return proc.returncode, err or ""


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


class LammpsEngine(Engine):
    """The production engine: LAMMPS ``pair_style granular``, in-process on one rank,
    or ``mpiexec -n NP lmp -in deck.lmp`` (the same deck) for ``np > 1``."""

    name = "lammps"

    def __init__(self, np: int = 1) -> None:
        self.np = np

    def check(self, spec: dict) -> None:
        """The deck integrates with ``fix nve`` (velocity Verlet) only."""
        integrator = spec["run"].get("integrator", "verlet")
        if integrator != "verlet":
            raise InputError(
                f"run.integrator = {integrator!r} is not available with the lammps engine: "
                'the deck integrates with fix nve (velocity Verlet, run.integrator = "verlet"); '
                "the paper's Gear predictor-corrector runs with --engine numpy"
            )

    def run(
        self, directory: Path, spec: dict, deck: Deck, packing: Packing, progress: Progress
    ) -> EngineResult:
        if self.np > 1:
            return self._run_mpi(Path(directory).resolve(), spec, progress)
        directory = Path(directory).resolve()
        steps = int(spec["run"]["steps"])
        setup = split_run((directory / "deck.lmp").read_text())
        cwd = os.getcwd()
        os.chdir(directory)
        lmp = None
        try:
            lmp = new_lammps("log.lammps")
            version = str(lmp.version())
            t0 = time.perf_counter()
            try:
                lmp.commands_string(setup)
                done, first = 0, True
                while first or done < steps:
                    n = min(chunk_size(steps), steps - done)
                    lmp.command(f"run {n} pre {'yes' if first else 'no'} post no")
                    done += n
                    first = False
                    progress(done)
            except Exception as exc:
                lmp.close()
                lmp = None
                raise RunFailed(error_line(directory / "log.lammps", str(exc))) from None
            wall = time.perf_counter() - t0
        finally:
            if lmp is not None:
                lmp.close()
            os.chdir(cwd)
        return EngineResult(steps=steps, wall_s=wall, versions={"lammps": version})

    def _run_mpi(self, directory: Path, spec: dict, progress: Progress) -> EngineResult:
        cmd = [
            *mpi_command(self.np),
            "-in",
            "deck.lmp",
            "-log",
            "log.lammps",
            "-screen",
            "none",
            "-nocite",
        ]
        t0 = time.perf_counter()
        returncode, stderr = run_mpiexec(cmd, directory)
        wall = time.perf_counter() - t0
        if returncode != 0:
            tail = stderr.strip().splitlines()[-1:] or [f"mpiexec exited {returncode}"]
            raise RunFailed(error_line(directory / "log.lammps", tail[0]))
        progress(int(spec["run"]["steps"]))
        log = (directory / "log.lammps").read_text(errors="replace")
        version = re.search(r"^LAMMPS \((.+?)\)", log, re.M)
        return EngineResult(
            steps=int(spec["run"]["steps"]),
            wall_s=wall,
            versions={"lammps": version.group(1) if version else "?"},
            info={"mpi_ranks": self.np},
        )
