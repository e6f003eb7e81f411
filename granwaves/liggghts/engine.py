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

from granwaves.engines.base import BINS_FILE, Engine, EngineResult, Progress
from granwaves.errors import InputError, RunFailed
from granwaves.fields import OUTFLOW_FILE
from granwaves.liggghts.bins import SPATIAL_FILE, spatial_to_chunk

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


class LiggghtsEngine(Engine):
    """LIGGGHTS-PUBLIC ``pair_style gran model hertz/stiffness`` (granwaves.liggghts)."""

    name = "liggghts"

    def __init__(self, np: int = 1) -> None:
        self.np = np
        self.binary = liggghts_binary()  # missing binary: exit 2 before anything runs
        if np > 1:
            mpirun_binary()

    def check(self, spec: dict) -> None:
        from granwaves.liggghts.deck import check_supported

        check_supported(spec)

    def run(self, directory: Path, spec: dict, deck, packing, progress: Progress) -> EngineResult:
        """``deck`` is the LAMMPS deck the runner rendered; the directory gets the
        LIGGGHTS deck instead (same file names), then LIGGGHTS runs it."""
        from granwaves.geometry import Geometry
        from granwaves.liggghts.deck import render_liggghts_deck

        directory = Path(directory).resolve()
        lig = render_liggghts_deck(spec, packing)
        lig.write(directory)
        for stale in (SPATIAL_FILE, "log.lammps", SCREEN_FILE, OUTFLOW_FILE):
            (directory / stale).unlink(missing_ok=True)
        env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        log = directory / "log.lammps"
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            command(self.binary, self.np),
            cwd=directory,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        while True:
            try:
                out, err = proc.communicate(timeout=POLL_S)
                break
            except subprocess.TimeoutExpired:
                step = last_thermo_step(log)
                if step is not None:
                    progress(step)
        wall = time.perf_counter() - t0
        text = log.read_text(errors="replace") if log.is_file() else ""
        if proc.returncode != 0 or "ERROR" in text or "Loop time of" not in text:
            tail = (err or out or "liggghts failed").strip().splitlines()[-1:]
            fallback = tail[0] if tail else "liggghts failed"
            raise RunFailed(error_line([log, directory / SCREEN_FILE], fallback))
        geom = Geometry.from_spec(spec)
        spatial_to_chunk(directory / SPATIAL_FILE, directory / BINS_FILE, geom.length, lig.nbins)
        steps = int(spec["run"]["steps"])
        progress(steps)
        return EngineResult(
            steps=steps,
            wall_s=wall,
            versions={"liggghts": liggghts_version(text)},
            info={"mpi_ranks": self.np, "liggghts_coefficients": lig.coefficients()},
        )
