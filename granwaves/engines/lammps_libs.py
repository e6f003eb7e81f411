"""Find and load LAMMPS's shared libraries (the mpich wheel's ``libmpi.so.12`` and the
lammps wheel's ``liblammps.so``) without importing numpy or the ``lammps`` module.

:func:`load_libraries` is what :func:`granwaves.engines.lammps_engine.load_lammps` does
first; :func:`preload_in_background` does it in a thread at the start of ``granwaves
run``, through libc's ``dlopen`` called as a foreign function (which lets go of the
interpreter, where ``ctypes.CDLL`` holds it), so the libraries are mapped while Python
reads the scenario and imports numpy, instead of after.

Loading ``libmpi`` runs the constructors of UCX, the mpich wheel's transport layer. Its
memory-event hooks (``UCX_MEM_EVENTS``: patching ``mmap``/``brk`` so that a registration
cache of RDMA buffers stays valid) cost about 40 ms at every start, also in plain
``lmp``. A single in-process rank sends no message, so the load is made with
``UCX_MEM_EVENTS=no`` unless the user set the variable; the variable is put back before
anything else runs, so ``mpiexec`` and its ranks see the user's environment unchanged.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
import site
import sys
import threading
from pathlib import Path

#: UCX settings for the load of libmpi in this process (a user's own value wins)
UCX_FOR_ONE_RANK = {"UCX_MEM_EVENTS": "no"}


def mpi_candidates() -> list[Path]:
    """Where the mpich wheel puts ``libmpi.so.12`` (not on the loader's path)."""
    prefixes = [sys.prefix, sys.base_prefix, site.getuserbase()]
    return [Path(p) / "lib" / "libmpi.so.12" for p in prefixes]


def lammps_library() -> Path | None:
    """The lammps wheel's ``liblammps.so``, found without importing the package."""
    spec = importlib.util.find_spec("lammps")
    for folder in (spec.submodule_search_locations or []) if spec else []:
        path = Path(folder) / "liblammps.so"
        if path.is_file():
            return path
    return None


def library_paths(with_lammps: bool = True) -> list[Path]:
    """libmpi (first: liblammps needs it) and, with ``with_lammps``, liblammps."""
    paths = [next((c for c in mpi_candidates() if c.is_file()), None)]
    if with_lammps:
        paths.append(lammps_library())
    return [p for p in paths if p is not None]


def load_libraries(with_lammps: bool = True, dlopen=None) -> None:
    """Load libmpi and (``with_lammps``) liblammps, RTLD_GLOBAL so that liblammps finds
    libmpi; a library that is not there is left to ``import lammps`` to report.

    ``dlopen(path)`` loads one library (default ``ctypes.CDLL``); UCX's memory hooks
    are off for the load (see the module's docstring).
    """
    load = dlopen or (lambda path: ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL))
    added = {k: v for k, v in UCX_FOR_ONE_RANK.items() if k not in os.environ}
    os.environ.update(added)
    try:
        for path in library_paths(with_lammps):
            load(path)
    finally:
        for key in added:
            os.environ.pop(key, None)


def _libc_dlopen():
    """libc's ``dlopen`` as a ctypes foreign function: calling it releases the GIL."""
    libc = ctypes.CDLL(None)
    dlopen = libc.dlopen
    dlopen.argtypes, dlopen.restype = [ctypes.c_char_p, ctypes.c_int], ctypes.c_void_p

    def load(path: Path) -> None:
        if not dlopen(os.fsencode(path), ctypes.RTLD_GLOBAL | os.RTLD_NOW):
            raise OSError(f"cannot load {path}")

    return load


def _quietly_load() -> None:
    try:
        load_libraries(dlopen=_libc_dlopen())
    except (OSError, AttributeError):  # the real load (load_lammps) reports it
        pass


def preload_in_background() -> threading.Thread:
    """Start :func:`load_libraries` in a daemon thread; the run joins nothing: the
    ``import lammps`` that follows finds the libraries loaded (or loads them itself)."""
    thread = threading.Thread(target=_quietly_load, name="granwaves-lammps-libs", daemon=True)
    thread.start()
    return thread
