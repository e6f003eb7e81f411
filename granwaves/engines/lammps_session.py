"""LAMMPS in-process through the ``lammps`` Python module, without numpy until an
array is asked for (so that :mod:`granwaves.engines.lammps_worker` runs it in a
process that never loads numpy).

The mpich wheel puts ``libmpi.so.12`` in ``<prefix>/lib``, which is not on the
loader's path; :func:`load_lammps` loads it with RTLD_GLOBAL before importing
``lammps`` so no user ever sets LD_LIBRARY_PATH (docs/design.md, "Installing LAMMPS").

:class:`LammpsSession` runs the deck without its final ``run ${steps}`` and then
advances in chunks (``run N pre no post no`` after the first) so a progress bar can
follow; this is the same integration as one ``run`` (tested against ``lmp -in
deck.lmp``).
"""

from __future__ import annotations

import atexit
import os
import sys
import time
import weakref
from pathlib import Path
from typing import TYPE_CHECKING

from granwaves.engines.base import EngineResult, Session, Snapshot
from granwaves.engines.lammps_libs import finalize_mpi, load_libraries
from granwaves.errors import RunFailed
from granwaves.rundir import LOG_FILE

if TYPE_CHECKING:
    import numpy as np


def load_lammps():
    """Import the ``lammps`` module after loading the MPI runtime it links against."""
    if "lammps" not in sys.modules:
        load_libraries(with_lammps=False)  # dlopen is thread-safe: a preload may be at it
    # lazy: lammps +26 ms at import (bench_imports.py)
    import lammps

    return lammps


def new_lammps(log_file: str = "none"):
    """A LAMMPS instance that writes its log to ``log_file`` and nothing to the screen.

    The first one in a process registers :func:`_close_and_finalize` at exit: LAMMPS
    initialised MPI here, and only ``MPI_Finalize`` removes MPICH's
    ``/dev/shm/mpich_shm_<pid>_0`` (validate, report, the API's in-process sessions)."""
    lammps = load_lammps()
    lmp = lammps.lammps(cmdargs=["-log", log_file, "-screen", "none", "-nocite"])
    global _AT_EXIT
    if not _AT_EXIT:
        atexit.register(_close_and_finalize)
        _AT_EXIT = True
    _OPEN.add(lmp)
    return lmp


_AT_EXIT = False


#: the instances made here (closed, then MPI finalised, when the process exits)
_OPEN: weakref.WeakSet = weakref.WeakSet()


def _close_and_finalize() -> None:
    for lmp in list(_OPEN):
        try:
            lmp.close()
        except Exception:  # noqa: BLE001 - at exit: the next one, then MPI
            pass
    finalize_mpi()


def error_line(log_path: Path, fallback: str) -> str:
    """LAMMPS's own ERROR line from the log, else ``fallback``."""
    try:
        lines = log_path.read_text(errors="replace").splitlines()
    except OSError:
        return fallback
    errors = [ln for ln in lines if ln.startswith("ERROR")]
    return errors[-1] if errors else fallback


class LammpsSession(Session):
    """LAMMPS in-process through the ``lammps`` module, cwd = ``directory`` while open.

    ``setup``: the commands that build the system (a deck without its final ``run``, or
    any LAMMPS input); ``wall_fixes``: the fixes whose per-atom arrays hold the wall force.
    ``exact_overlaps``: ``{"geometry": the [geometry] table, "r_mean": cm}``, to keep the
    exact overlap record every step (:mod:`granwaves.engines.exact_overlaps`; numpy is
    loaded then); :meth:`close` gives it as ``info["max_overlap_over_diameter"]``.
    ``gas``: the resolved spec of a scenario with ``gas.enabled`` (its ``fix external``,
    :mod:`granwaves.engines.gas`); :meth:`close` gives its summary as ``info["gas"]``.
    ``advance(n)`` is ``run n pre yes post no`` the first time and ``run n pre no post no``
    after: the same integration as one ``run`` (tested against ``lmp -in deck.lmp``).
    :meth:`command`, :meth:`atoms`, :meth:`set_atoms` and :meth:`fix_array` reach the
    instance itself (validation set-ups).
    """

    def __init__(
        self,
        directory: Path,
        setup: str = "",
        wall_fixes: tuple[str, ...] = (),
        log_file: str = LOG_FILE,
        exact_overlaps: dict | None = None,
        gas: dict | None = None,
    ) -> None:
        self.directory = Path(directory).resolve()
        self.walls, self.log_file = tuple(wall_fixes), log_file
        self._cwd: str | None = os.getcwd()
        os.chdir(self.directory)
        self.lmp = None
        self.step, self._first, self.wall_s = 0, True, 0.0
        try:
            self.lmp = new_lammps(log_file)
            self.version = str(self.lmp.version())
            if setup:
                self.command(setup)
            self.exact, self.r_mean = None, None
            if exact_overlaps is not None:
                self.exact = _attach_exact(self, exact_overlaps["geometry"])
                self.r_mean = float(exact_overlaps["r_mean"])
            self.gas = None if gas is None else _attach_gas(self, gas)
        except BaseException:
            self.abort()
            raise

    def command(self, text: str) -> None:
        """LAMMPS command(s) ``text``; a failure is RunFailed with LAMMPS's ERROR line."""
        t0 = time.perf_counter()
        try:
            self.lmp.commands_string(text)
        except Exception as exc:
            message = str(exc)
            self.abort()
            raise RunFailed(error_line(self.directory / self.log_file, message)) from None
        self.wall_s += time.perf_counter() - t0

    def advance(self, n: int) -> None:
        self.command(f"run {n} pre {'yes' if self._first else 'no'} post no")
        self.step += n
        self._first = False

    def _order(self) -> np.ndarray:
        # lazy: numpy +43 ms at import (bench_imports.py)
        import numpy as np

        n = self.lmp.get_natoms()
        return np.argsort(np.asarray(self.lmp.numpy.extract_atom("id")[:n]))

    @property
    def dimension(self) -> int:
        """The deck's ``dimension`` (2: discs; x and v are (N, dimension))."""
        return int(self.lmp.extract_setting("dimension"))

    def atoms(self, name: str) -> np.ndarray:
        """Per-atom array ``name`` (x, v: the first ``dimension`` columns) in atom-id
        order, a copy."""
        # lazy: numpy +43 ms at import (bench_imports.py)
        import numpy as np

        order = self._order()
        arr = np.asarray(self.lmp.numpy.extract_atom(name))[: len(order)]
        arr = arr[:, : self.dimension] if arr.ndim == 2 else arr
        return np.array(arr[order], dtype=float)

    def set_atoms(self, name: str, values: np.ndarray) -> None:
        """Write ``values`` (id order) into LAMMPS's own array ``name`` (no text rounding)."""
        arr = self.lmp.numpy.extract_atom(name)
        arr[self._order(), : self.dimension] = values

    def fix_array(self, fix: str) -> np.ndarray:
        """The per-atom array of fix ``fix`` (e.g. ``wall/gran ... contacts``), id order."""
        # lazy: numpy +43 ms at import (bench_imports.py)
        import numpy as np

        order = self._order()
        return np.array(np.asarray(self.lmp.numpy.extract_fix(fix, 1, 2))[: len(order)][order])

    def snapshot(self) -> Snapshot:
        # lazy: numpy +43 ms at import (bench_imports.py)
        import numpy as np

        order = self._order()
        ids = np.asarray(self.lmp.numpy.extract_atom("id")[: len(order)])[order]
        dim = self.dimension  # wall/gran contacts: flag, then the force's components
        fw = sum(self.fix_array(f)[:, 1 : 1 + dim] for f in self.walls)
        fw = np.zeros((len(ids), dim)) if isinstance(fw, int) else fw
        step = int(self.lmp.get_thermo("step"))
        return Snapshot(step, ids, self.atoms("x"), self.atoms("v"), np.array(fw, dtype=float))

    def close(self) -> EngineResult:
        self.abort()
        exact = self.exact
        info = {} if exact is None else {"max_overlap_over_diameter": exact.record(self.r_mean)}
        if self.gas is not None:
            info["gas"] = self.gas.summary()
        return EngineResult(self.step, self.wall_s, {"lammps": self.version}, info)

    def abort(self) -> None:
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None
        if self._cwd is not None:
            os.chdir(self._cwd)
            self._cwd = None


def _attach_exact(session: LammpsSession, geometry_section: dict):
    """The exact overlap record on ``session``'s instance (loads numpy and scipy)."""
    # lazy: granwaves.engines.exact_overlaps +367 ms, granwaves.geometry +70 ms at import
    #   (bench_imports.py)
    from granwaves.engines.exact_overlaps import attach
    from granwaves.model.shapes3d import shape_from_section

    return attach(session.lmp, shape_from_section(geometry_section))


def _attach_gas(session: LammpsSession, spec: dict):
    """The gas coupling on ``session``'s instance (loads numpy and scipy)."""
    # lazy: granwaves.engines.gas +544 ms at import (bench_imports.py)
    from granwaves.engines.gas import attach

    return attach(session.lmp, spec)
