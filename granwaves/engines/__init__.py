"""Simulation engines behind one interface (as ASE puts many codes behind one Calculator).

``get_engine("lammps")`` runs the scenario's deck through the ``lammps`` Python module;
``get_engine("numpy")`` runs the same model in the pure-numpy reference DEM;
``get_engine("liggghts")`` runs a LIGGGHTS deck of it (:mod:`granwaves.liggghts`). Each
engine renders its own input files from the typed model and opens
:class:`~granwaves.engines.base.Session` s of them; what it can do is its row of
:data:`~granwaves.engines.base.ENGINE_CAPABILITIES`.

The names of :mod:`granwaves.engines.base` are imported on first use, so that
:mod:`granwaves.engines.lammps_libs` (loaded first by ``granwaves run``) does not wait
for numpy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from granwaves.errors import InputError

if TYPE_CHECKING:
    from granwaves.engines.base import Engine

#: engine name -> "module:class", imported when the engine is asked for: an engine
#: added to granwaves adds its line here (and its capabilities row in engines.base).
#: Named, not imported, because the engines live above this package (the LIGGGHTS
#: engine in granwaves.liggghts builds on engines.base: an import here would point up
#: the layering and close a cycle), and because each costs its libraries (the lammps
#: engine loads numpy: 0.2 s) that ``granwaves run`` must not wait for before it has
#: started the LAMMPS worker (granwaves.commands.run).
ENGINE_CLASSES = {
    "lammps": "granwaves.engines.lammps_engine:LammpsEngine",
    "numpy": "granwaves.engines.numpy_engine:NumpyEngine",
    "liggghts": "granwaves.liggghts.engine:LiggghtsEngine",
}
ENGINES = tuple(ENGINE_CLASSES)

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
        from granwaves.engines import base  # lazy: see the module docstring

        return getattr(base, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def get_engine(name: str, ranks: int = 1) -> Engine:
    """The engine called ``name`` on ``ranks`` MPI ranks; an unknown name is an InputError
    (an engine refuses more ranks than it can run in its ``check``)."""
    if ranks < 1:
        raise InputError(f"--np must be at least 1, got {ranks}")
    if name not in ENGINE_CLASSES:
        raise InputError(f"unknown engine {name!r}; choose one of: {', '.join(ENGINES)}")
    module, _, cls = ENGINE_CLASSES[name].partition(":")
    try:
        engine_class = getattr(importlib.import_module(module), cls)
    except ImportError as exc:
        if name != "numpy":
            raise
        raise InputError("the numpy engine is not available in this version") from exc
    return engine_class(ranks)


__all__ = ["ENGINES", "ENGINE_CLASSES", *_FROM_BASE, "get_engine"]
