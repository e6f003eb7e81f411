"""Find and load LAMMPS's shared libraries (the mpich wheel's ``libmpi.so.12`` and the
lammps wheel's ``liblammps.so``) without importing numpy or the ``lammps`` module.

:func:`load_libraries` is what :func:`granwaves.engines.lammps_session.load_lammps` does
first (in-process, and in the worker process of :mod:`granwaves.engines.lammps_worker`).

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


def load_libraries(with_lammps: bool = True) -> None:
    """Load libmpi and (``with_lammps``) liblammps, RTLD_GLOBAL so that liblammps finds
    libmpi; a library that is not there is left to ``import lammps`` to report. UCX's
    memory hooks are off for the load (see the module's docstring)."""
    added = {k: v for k, v in UCX_FOR_ONE_RANK.items() if k not in os.environ}
    os.environ.update(added)
    try:
        for path in library_paths(with_lammps):
            ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
    finally:
        for key in added:
            os.environ.pop(key, None)


def finalize_mpi() -> bool:
    """``MPI_Finalize`` in this process, if LAMMPS initialised MPI and it is not finalised.

    A one-rank LAMMPS instance initialises MPI itself (``MPI_Init`` in ``lammps_open``),
    and MPICH then maps a 1 MiB shared-memory segment ``/dev/shm/mpich_shm_<pid>_0``
    that only ``MPI_Finalize`` removes: a process that ends without it (the worker, a
    sweep's pool process) leaves the file behind. ``lmp`` and ``mpiexec`` finalise. Called
    at the end of the LAMMPS worker and at exit of a process that ran LAMMPS itself.
    """
    path = next((c for c in mpi_candidates() if c.is_file()), None)
    if path is None or "lammps" not in sys.modules:
        return False
    lib = ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)  # the handle already loaded
    flag = ctypes.c_int(0)
    if lib.MPI_Initialized(ctypes.byref(flag)) != 0 or not flag.value:
        return False
    if lib.MPI_Finalized(ctypes.byref(flag)) != 0 or flag.value:
        return False
    return lib.MPI_Finalize() == 0
