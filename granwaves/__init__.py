"""granwaves: density waves in granular flows through tubes and hoppers.

After J. Lee, "Density waves in the flows of granular media". The pipeline is
scenario -> deck -> engine (lammps | numpy) -> run directory -> fields ->
waves / flux-density -> sweep -> report; the paper's theory sits beside it in
:mod:`granwaves.theory`.

The Python API (:mod:`granwaves.api`, :mod:`granwaves.api_analysis`)::

    import granwaves as gw

    s = gw.load_scenario("workflows/tube.toml", {"run.steps": 20000})
    r = gw.run(s, "runs/api", progress=False)
    a = gw.analyze(r)

Names are imported on first use, so ``import granwaves`` stays cheap (no numpy,
LAMMPS or matplotlib until a call needs them). ``granwaves.sweep`` is the subpackage
(plans, executors, results); the API call that runs a sweep is ``gw.run_sweep``.
"""

from __future__ import annotations

import importlib

from granwaves._version import __version__
from granwaves.errors import InputError, RunFailed

#: public name -> "module:attribute", resolved on first access
_LAZY: dict[str, str] = {
    "Scenario": "granwaves.api:Scenario",
    "Run": "granwaves.api:Run",
    "load_scenario": "granwaves.api:load_scenario",
    "run": "granwaves.api:run",
    "open_run": "granwaves.api:open_run",
    "run_sweep": "granwaves.api:run_sweep",
    "collect_sweep": "granwaves.api:collect_sweep",
    "Analysis": "granwaves.analysis.result:Analysis",
    "analyze": "granwaves.api_analysis:analyze",
    # the theory (granwaves.theory), as it is
    "PowerLaw": "granwaves.theory.laws:PowerLaw",
    "model_omega": "granwaves.theory.dispersion:model_omega",
    "model_kinetic_speed": "granwaves.theory.dispersion:model_kinetic_speed",
    "tube_flow": "granwaves.theory.dispersion:tube_flow",
    "tube_omega": "granwaves.theory.dispersion:tube_omega",
    "stability": "granwaves.theory.dispersion:stability",
    "ContinuumSetup": "granwaves.theory.continuum:ContinuumSetup",
    "run_and_measure": "granwaves.theory.continuum:run_and_measure",
    "HopperModel": "granwaves.theory.hopper:HopperModel",
    "hopper_steady_state": "granwaves.theory.hopper:steady_state",
    "hopper_wave_speeds": "granwaves.theory.hopper:wave_speeds",
    "tube_steady_velocity": "granwaves.theory.tube:steady_velocity",
    "tube_kinetic_speed": "granwaves.theory.tube:kinetic_speed",
    "tube_stagnant_zones": "granwaves.theory.tube:stagnant_zones",
}

#: submodules reachable as attributes (``gw.theory.tube.kinetic_speed``)
_SUBMODULES = ("theory",)

__all__ = ["InputError", "RunFailed", "__version__", *_LAZY, *_SUBMODULES]


def __getattr__(name: str) -> object:
    if name in _LAZY:
        module, attr = _LAZY[name].split(":")
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f"granwaves.{name}")
    raise AttributeError(f"module 'granwaves' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
