"""The LAMMPS engine: one rank (sessions in-process, whole runs in the worker process
of :mod:`granwaves.engines.lammps_worker`) or ``mpiexec -n NP lmp -in deck.lmp``.

It renders the deck itself (:func:`granwaves.deck.build_deck`: ``deck.lmp`` from the
templates of ``lammps_templates/`` and ``particles.data``) from the scenario and the
packing, and writes it into the run directory before it starts.

:class:`~granwaves.engines.lammps_session.LammpsSession` (re-exported here) is the
in-process session; :class:`MpiSession` runs ``mpiexec -n NP lmp -in deck.lmp`` in
one go; :func:`check_ranks` refuses more ranks than cores.
"""

from __future__ import annotations

import ctypes
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

from granwaves.checkpoint import (
    RESUME_LOG,
    chunks_between,
    cut_outputs,
    join_log,
    join_outputs,
)
from granwaves.engines import lammps_worker
from granwaves.engines.base import (
    ENGINE_CAPABILITIES,
    Engine,
    EngineResult,
    Progress,
    Session,
    chunk_size,
    chunks,
)
from granwaves.engines.decks import DeckCache, deck_facts
from granwaves.engines.lammps_checkpoint import inertia_factor, resumed_setup
from granwaves.engines.lammps_session import LammpsSession, error_line
from granwaves.errors import InputError, RunFailed
from granwaves.model import ScenarioModel
from granwaves.overlaps import lammps_record
from granwaves.packing import Packing
from granwaves.rundir import DECK_FILE, LOG_FILE
from granwaves.templates import section

_RUN_LINE = re.compile(r"^run\s+\$\{steps\}\s*$", re.MULTILINE)


def split_run(deck_text: str) -> str:
    """The deck without its final ``run ${steps}`` (the engine runs the steps itself)."""
    matches = list(_RUN_LINE.finditer(deck_text))
    if not matches:
        raise RunFailed("deck.lmp has no final 'run ${steps}' line")
    return deck_text[: matches[-1].start()]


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


def check_ranks(np: int, oversubscribe: bool = False, flag: str = "--np") -> None:
    """Refuse ``np`` ranks below 1, or above the cores unless ``oversubscribe``
    (ranks sharing a core busy-wait on each other: 80 steps/s instead of 30 000);
    ``flag`` names the setting in the message (the API says ``ranks``)."""
    if np < 1:
        raise InputError(f"{flag} must be at least 1, got {np}")
    cores = available_cores()
    if np > cores and not oversubscribe:
        how = "--oversubscribe" if flag == "--np" else "oversubscribe=True"
        raise InputError(
            f"{flag} {np} is more than the {cores} cores here; ranks sharing a core run "
            f"hundreds of times slower. Use {flag} {cores} or less, or {how}"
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


class MpiSession(Session):
    """``mpiexec -n NP lmp -in deck.lmp``: one ``advance`` runs the whole deck."""

    def __init__(self, steps: int, directory: Path, ranks: int) -> None:
        self.directory, self.ranks = Path(directory).resolve(), ranks
        self.steps, self.result = steps, None

    def advance(self, n: int) -> None:
        if self.result is not None or n != self.steps:
            raise RunFailed(f"mpiexec runs the whole deck ({self.steps} steps) in one advance")
        cmd = [*mpi_command(self.ranks), "-in", DECK_FILE, "-log", LOG_FILE]
        cmd += ["-screen", "none", "-nocite"]
        t0 = time.perf_counter()
        returncode, stderr = run_mpiexec(cmd, self.directory)
        wall = time.perf_counter() - t0
        if returncode != 0:
            tail = stderr.strip().splitlines()[-1:] or [f"mpiexec exited {returncode}"]
            raise RunFailed(error_line(self.directory / LOG_FILE, tail[0]))
        log = (self.directory / LOG_FILE).read_text(errors="replace")
        version = re.search(r"^LAMMPS \((.+?)\)", log, re.M)
        self.step = n
        self.result = EngineResult(
            steps=n,
            wall_s=wall,
            versions={"lammps": version.group(1) if version else "?"},
            info={"mpi_ranks": self.ranks},
        )

    def close(self) -> EngineResult:
        if self.result is None:
            raise RunFailed("the mpiexec session was closed before it ran")
        return self.result


class LammpsEngine(Engine):
    """The production engine: LAMMPS ``pair_style granular`` on one rank, or
    ``mpiexec -n NP lmp -in deck.lmp`` (the same deck) for ``np > 1``.

    A whole run (:meth:`run`) on one rank goes to a
    :class:`~granwaves.engines.lammps_worker.LammpsWorker`, a process without numpy
    (whose libraries would slow LAMMPS's dump by 3.5 %); :meth:`open` gives an
    in-process :class:`LammpsSession`, whose arrays a validation reads.
    """

    name = "lammps"
    capabilities = ENGINE_CAPABILITIES["lammps"]

    def __init__(self, np: int = 1) -> None:
        self.np = self.ranks = np
        self.deck = DeckCache()
        if np > 1:
            self.capabilities = replace(
                self.capabilities, incremental=False, snapshot=False, checkpoints=False
            )

    def prepare(self) -> None:
        """On one rank: the worker process, started now (its start-up overlaps the packing;
        :func:`granwaves.engines.lammps_worker.prestart`)."""
        if self.np == 1:
            lammps_worker.prestart()

    def describe(self, scenario: ScenarioModel, packing: Packing) -> dict:
        return deck_facts(self.deck(scenario, packing), scenario)

    def overlap_record(
        self, directory: Path, scenario: ScenarioModel, packing: Packing
    ) -> dict | None:
        """The bound from the deck's ``overlaps.dat`` (:func:`granwaves.overlaps.lammps_record`)."""
        return lammps_record(Path(directory), self.deck(scenario, packing).model)

    def open(
        self,
        scenario: ScenarioModel,
        packing: Packing,
        directory: Path,
        extra_commands: tuple[str, ...] = (),
    ) -> Session:
        deck = self.deck(scenario, packing)
        directory = Path(directory)
        deck.write(directory)
        if self.np > 1:
            return MpiSession(scenario.run.steps, directory, self.np)
        setup = split_run(deck.input_text)
        setup += "".join(f"{c}\n" for c in extra_commands)
        walls = tuple(fix for fix, _ in deck.model.walls.fixes)
        return LammpsSession(
            directory,
            setup,
            walls,
            exact_overlaps=_exact_overlaps(scenario),
            gas=_gas(scenario),
        )

    def run(
        self, scenario: ScenarioModel, packing: Packing, directory: Path, progress: Progress
    ) -> EngineResult:
        directory = Path(directory)
        if self.np > 1:
            result = super().run(scenario, packing, directory, progress)
        else:
            deck = self.deck(scenario, packing)
            deck.write(directory)
            worker = lammps_worker.take()
            every = scenario.run.checkpoint_every
            steps = chunks(scenario.run.steps, every)
            exact = _exact_overlaps(scenario)
            setup = split_run(deck.input_text)
            checkpoint = None
            if every:
                checkpoint = {"every": every, "wall_s": 0.0, "inertia": inertia_factor(setup)}
            result = worker.run(
                directory,
                setup,
                steps,
                progress,
                exact_overlaps=exact,
                gas=_gas(scenario),
                checkpoint=checkpoint,
            )
        return self._with_overlap_record(result, directory, scenario, packing)

    def resume(
        self,
        scenario: ScenarioModel,
        packing: Packing,
        directory: Path,
        state: dict,
        progress: Progress,
    ) -> EngineResult:
        """Continue the run of ``directory`` from its checkpoint ``state``
        (:mod:`granwaves.engines.lammps_checkpoint`): its deck.lmp with ``read_restart``,
        the outputs cut back to the checkpoint and joined after the run."""
        directory = Path(directory)
        if self.np > 1:
            raise InputError(f"--np {self.np}: a resume runs on one rank (the forces are put back)")
        every, step = scenario.run.checkpoint_every, int(state["step"])
        restart = state["files"][0]
        setup = resumed_setup(
            split_run((directory / DECK_FILE).read_text()),
            section("checkpoint.lmp", "resume", {"step": step, "restart": restart}),
        )
        cut_outputs(directory, state["outputs"], aside=True)
        steps = chunks_between(step, scenario.run.steps, chunk_size(scenario.run.steps), every)
        checkpoint = {"every": every, "wall_s": float(state.get("wall_s", 0.0)), "resume": state}
        checkpoint["inertia"] = inertia_factor(setup)
        result = lammps_worker.take().run(
            directory,
            setup,
            steps,
            progress,
            log_file=RESUME_LOG,
            checkpoint=checkpoint,
        )
        join_outputs(directory, step)
        join_log(directory, step)
        return self._with_overlap_record(result, directory, scenario, packing)

    def _with_overlap_record(
        self, result: EngineResult, directory: Path, scenario: ScenarioModel, packing: Packing
    ) -> EngineResult:
        """``max_overlap_over_diameter``: the deck's bound, or the exact record beside it."""
        bound = self.overlap_record(directory, scenario, packing)
        exact = result.info.get("max_overlap_over_diameter")
        if exact is None:
            if bound is not None:
                result.info["max_overlap_over_diameter"] = bound
        elif bound is not None:  # run.overlap_record = "exact": it decides, the bound beside
            exact["bound"] = {k: bound[k] for k in ("pair", "wall", "method")}
        return result


def _exact_overlaps(scenario: ScenarioModel) -> dict | None:
    """What the session needs for the exact overlap record (``run.overlap_record =
    "exact"``, granwaves.engines.exact_overlaps), else None."""
    if scenario.run.overlap_record != "exact":
        return None
    return {
        "geometry": scenario.geometry.to_section(),
        "r_mean": scenario.particles.radius_mean,
    }


def _gas(scenario: ScenarioModel) -> dict | None:
    """The resolved spec for the gas's ``fix external`` (``gas.enabled``), else None."""
    return scenario.to_spec() if scenario.gas.enabled else None
