"""Simulation engines behind one interface (as ASE puts many codes behind one Calculator).

``get_engine("lammps")`` runs the deck through the ``lammps`` Python module;
``get_engine("numpy")`` runs the same model in the pure-numpy reference DEM;
``get_engine("liggghts")`` runs a LIGGGHTS deck of it (:mod:`granwaves.liggghts`). Each
engine opens :class:`~granwaves.engines.base.Session` s of a rendered deck; what it can
do is its row of :data:`~granwaves.engines.base.ENGINE_CAPABILITIES`.

The names of :mod:`granwaves.engines.base` are imported on first use, so that
:mod:`granwaves.engines.lammps_libs` (loaded first by ``granwaves run``) does not wait
for numpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from granwaves.errors import InputError

if TYPE_CHECKING:
    from granwaves.engines.base import Engine

ENGINES = ("lammps", "numpy", "liggghts")

_FROM_BASE = (
    "ENGINE_CAPABILITIES",
    "Capabilities",
    "Engine",
    "EngineResult",
    "Session",
    "Snapshot",
)


def __getattr__(name: str):
    """``from granwaves.engines import Engine`` etc.: the name from engines.base."""
    if name in _FROM_BASE:
        from granwaves.engines import base

        return getattr(base, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def get_engine(name: str, ranks: int = 1) -> Engine:
    """The engine called ``name`` on ``ranks`` MPI ranks; an unknown name is an InputError."""
    if ranks < 1:
        raise InputError(f"--np must be at least 1, got {ranks}")
    if name == "lammps":
        from granwaves.engines.lammps_engine import LammpsEngine

        return LammpsEngine(ranks)
    if name == "numpy":
        try:
            from granwaves.engines.numpy_engine import NumpyEngine
        except ImportError:
            raise InputError("the numpy engine is not available in this version") from None
        engine = NumpyEngine()
        engine.ranks = ranks  # refused by engine.check (its capabilities: one process)
        return engine
    if name == "liggghts":
        from granwaves.liggghts.engine import LiggghtsEngine

        return LiggghtsEngine(ranks)
    raise InputError(f"unknown engine {name!r}; choose one of: {', '.join(ENGINES)}")


def prestart(name: str, ranks: int = 1) -> None:
    """Start ahead of a run what engine ``name`` will need (the runner knows no engine's
    internals): for ``lammps`` on one rank, its worker process, whose start-up then
    overlaps the packing (:func:`granwaves.engines.lammps_worker.prestart`)."""
    if name == "lammps" and ranks == 1:
        from granwaves.engines import lammps_worker

        lammps_worker.prestart()


__all__ = ["ENGINES", *_FROM_BASE, "get_engine", "prestart"]
