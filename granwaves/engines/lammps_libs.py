"""Find and load LAMMPS's shared libraries (the mpich wheel's ``libmpi.so.12`` and the
lammps wheel's ``liblammps.so``) without importing numpy or the ``lammps`` module.

:func:`load_libraries` is what :func:`granwaves.engines.lammps_engine.load_lammps` does
first; :func:`preload_in_background` does it in a thread at the start of ``granwaves
run``, so the 50 MB of libraries are mapped while Python imports numpy (``dlopen``
releases the interpreter), instead of after.
"""

from __future__ import annotations

import ctypes
import importlib.util
import site
import sys
import threading
from pathlib import Path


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


def load_libraries(with_lammps: bool = True) -> None:
    """Load libmpi (RTLD_GLOBAL, so liblammps finds it) and, with ``with_lammps``,
    liblammps itself; a library that is not there is left to ``import lammps``."""
    for candidate in mpi_candidates():
        if candidate.is_file():
            ctypes.CDLL(str(candidate), mode=ctypes.RTLD_GLOBAL)
            break
    lib = lammps_library() if with_lammps else None
    if lib is not None:
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)


def _quietly_load() -> None:
    try:
        load_libraries()
    except OSError:  # the real load (load_lammps) reports it, in the main thread
        pass


def preload_in_background() -> threading.Thread:
    """Start :func:`load_libraries` in a daemon thread; the run joins nothing: the
    ``import lammps`` that follows finds the libraries loaded (or loads them itself)."""
    thread = threading.Thread(target=_quietly_load, name="granwaves-lammps-libs", daemon=True)
    thread.start()
    return thread
