"""Run a LIGGGHTS deck as a subprocess: ``liggghts -in deck.lmp`` (or ``mpirun -np N``).

The binary is ``$GRANWAVES_LIGGGHTS`` or ``liggghts`` on PATH. Debian's LIGGGHTS
links against the system Open MPI (``libmpi.so.40``), not the MPICH of the lammps
wheel, so ``--np N`` uses the system ``mpirun.openmpi`` next to it.

The screen output goes to ``liggghts.screen`` in the run directory, not ``-screen
none``: LIGGGHTS 3.8 segfaults reading an STL mesh without a screen (``fprintf`` to
a null stream in ``InputMeshTri::meshtrifile``), and some errors (``assertion
failed``) reach the screen only. Progress is read from the log's thermo lines as
they arrive.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

from granwaves.deck import build_deck
from granwaves.engines.base import ENGINE_CAPABILITIES, Engine, EngineResult, Progress, Session
from granwaves.engines.decks import deck_facts
from granwaves.errors import InputError, RunFailed
from granwaves.liggghts.bins import SPATIAL_FILE, spatial_to_chunk
from granwaves.liggghts.deck import check_supported, render_liggghts_deck
from granwaves.model import ScenarioModel
from granwaves.packing import Packing
from granwaves.rundir import BINS_FILE, LOG_FILE, OUTFLOW_FILE

INSTALL_LINE = "apt-get install liggghts  (or set GRANWAVES_LIGGGHTS to the binary)"
MPIRUN_CANDIDATES = ("mpirun.openmpi", "mpiexec.openmpi", "/usr/bin/mpirun.openmpi")
SCREEN_FILE = "liggghts.screen"
#: a thermo line of the decks: ``step atoms ke``
THERMO_LINE = re.compile(r"^\s*(\d+)\s+\d+\s+[-+.\deE]+\s*$", re.M)
#: seconds between looks at the log for progress
POLL_S = 0.5


def liggghts_binary() -> str:
    """Path of the LIGGGHTS executable; InputError with the install line if missing."""
    env = os.environ.get("GRANWAVES_LIGGGHTS")
    if env:
        if shutil.which(env):
            return str(shutil.which(env))
        raise InputError(f"GRANWAVES_LIGGGHTS={env} is not an executable; {INSTALL_LINE}")
    found = shutil.which("liggghts")
    if not found:
        raise InputError(f"the liggghts engine needs the LIGGGHTS binary: {INSTALL_LINE}")
    return found


def mpirun_binary() -> str:
    """The Open MPI launcher matching Debian's LIGGGHTS."""
    for name in MPIRUN_CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    raise InputError("--np > 1 with liggghts needs Open MPI's mpirun (apt-get install openmpi-bin)")


def error_line(log_paths: list[Path], fallback: str) -> str:
    """LIGGGHTS' own ERROR line from the log or the screen file, else ``fallback``."""
    for path in log_paths:
        try:
            lines = path.read_text(errors="replace").splitlines()
        except OSError:
            continue
        errors = [ln for ln in lines if ln.startswith("ERROR")]
        if errors:
            return errors[-1]
    return fallback


def last_thermo_step(log_path: Path) -> int | None:
    """The step of the last thermo line written to the log so far."""
    try:
        text = log_path.read_text(errors="replace")
    except OSError:
        return None
    steps = THERMO_LINE.findall(text)
    return int(steps[-1]) if steps else None


def command(binary: str, ranks: int) -> list[str]:
    """The command line run inside the run directory."""
    base = [
        binary,
        "-in",
        "deck.lmp",
        "-log",
        "log.lammps",
        "-echo",
        "none",
        "-screen",
        SCREEN_FILE,
    ]
    if ranks == 1:
        return base
    return [mpirun_binary(), "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), *base]


def liggghts_version(log_text: str) -> str:
    m = re.search(r"^LIGGGHTS \(Version (.+?)(?:,|\))", log_text, re.M)
    return m.group(1) if m else "?"


class LiggghtsSession(Session):
    """One LIGGGHTS run of ``scenario`` from ``packing`` in ``directory``: the LIGGGHTS
    deck (deck.lmp, particles.data, meshes; :func:`render_liggghts_deck`) is written
    there, and one ``advance`` runs it to the end as a subprocess (LIGGGHTS keeps no
    state between calls)."""

    def __init__(
        self, engine: LiggghtsEngine, scenario: ScenarioModel, packing: Packing, directory: Path
    ) -> None:
        self.engine, self.model = engine, scenario
        self.directory = Path(directory).resolve()
        self.lig = render_liggghts_deck(scenario, packing)
        self.lig.write(self.directory)
        for stale in (SPATIAL_FILE, LOG_FILE, SCREEN_FILE, OUTFLOW_FILE):
            (self.directory / stale).unlink(missing_ok=True)
        self.result: EngineResult | None = None

    def advance(self, n: int, progress: Progress | None = None) -> None:
        steps = self.model.run.steps
        if self.result is not None or n != steps:
            raise RunFailed(f"LIGGGHTS runs the whole deck ({steps} steps) in one advance")
        directory, log = self.directory, self.directory / LOG_FILE
        env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            command(self.engine.binary, self.engine.np),
            cwd=directory,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        try:
            while True:
                try:
                    out, err = proc.communicate(timeout=POLL_S)
                    break
                except subprocess.TimeoutExpired:
                    step = last_thermo_step(log)
                    if step is not None and progress is not None:
                        progress(step)
        except BaseException:  # interrupted: LIGGGHTS (and its ranks) go with us
            proc.terminate()
            proc.wait()
            raise
        wall = time.perf_counter() - t0
        text = log.read_text(errors="replace") if log.is_file() else ""
        if proc.returncode != 0 or "ERROR" in text or "Loop time of" not in text:
            tail = (err or out or "liggghts failed").strip().splitlines()[-1:]
            fallback = tail[0] if tail else "liggghts failed"
            raise RunFailed(error_line([log, directory / SCREEN_FILE], fallback))
        spatial_to_chunk(
            directory / SPATIAL_FILE,
            directory / BINS_FILE,
            self.model.geometry.length,
            self.lig.nbins,
        )
        self.step = n
        self.result = EngineResult(
            steps=n,
            wall_s=wall,
            versions={"liggghts": liggghts_version(text)},
            info={"mpi_ranks": self.engine.np, "liggghts_coefficients": self.lig.coefficients()},
        )

    def close(self) -> EngineResult:
        if self.result is None:
            raise RunFailed("the LIGGGHTS session was closed before it ran")
        return self.result


class LiggghtsEngine(Engine):
    """LIGGGHTS-PUBLIC ``pair_style gran model hertz/stiffness`` (granwaves.liggghts)."""

    name = "liggghts"
    capabilities = ENGINE_CAPABILITIES["liggghts"]

    def __init__(self, np: int = 1) -> None:
        self.np = self.ranks = np
        self.binary = liggghts_binary()  # missing binary: exit 2 before anything runs
        if np > 1:
            mpirun_binary()

    def check(self, scenario: ScenarioModel) -> None:
        super().check(scenario)  # the capabilities table
        check_supported(scenario)  # what only the LIGGGHTS decks refuse (coefficients)

    def describe(self, scenario: ScenarioModel, packing: Packing) -> dict:
        """The LAMMPS deck's record (the paper's law mapped onto LAMMPS, as the other
        engines' manifests give it; LIGGGHTS' own coefficients are in the result's info)."""
        return deck_facts(build_deck(scenario, packing), scenario)

    def open(
        self,
        scenario: ScenarioModel,
        packing: Packing,
        directory: Path,
        extra_commands: tuple[str, ...] = (),
    ) -> Session:
        if extra_commands:
            raise InputError("the liggghts engine takes no extra LAMMPS commands")
        return LiggghtsSession(self, scenario, packing, Path(directory))

    def run(
        self, scenario: ScenarioModel, packing: Packing, directory: Path, progress: Progress
    ) -> EngineResult:
        """The whole deck in one advance, with progress read from LIGGGHTS' log."""
        steps = scenario.run.steps
        with self.open(scenario, packing, Path(directory)) as session:
            session.advance(steps, progress)
            progress(steps)
            return session.close()
