"""The gas coupling in the engines (``[gas]``, issue 27; docs/gas.md).

numpy: :func:`gas_force` gives the reference DEM's ``external_force``, a
:class:`granwaves.gas.coupling.HeldForce` (with any validation force added). LAMMPS:
:func:`attach` adds ``fix gas all external pf/callback N 1`` to a set-up instance and
registers the same :class:`HeldForce` evaluation as its callback: LAMMPS calls it at the
steps ``step % N == 0`` (and at the set-up) after the forces, with the integrated
positions, and holds its forces in the fix's per-atom array, added every step (``Napply =
1``; the array follows the atoms when LAMMPS sorts or migrates them). Both engines thus
apply the same forces at the same steps, from the same positions and (half-step)
velocities.
"""

from __future__ import annotations

import numpy as np

from granwaves.gas.coupling import HeldForce, coupling_for
from granwaves.model import ScenarioModel

#: the fix the coupling adds to the deck (after the deck's own fixes)
FIX_ID = "gas"


class GasForce:
    """The DEM's external force: the held gas force plus an optional extra force."""

    def __init__(self, held: HeldForce, extra=None) -> None:
        self.held, self.extra = held, extra

    def __call__(self, dem) -> np.ndarray:
        f = self.held(dem)
        if self.extra is None:
            return f
        extra = self.extra
        return f + (extra(dem) if callable(extra) else np.asarray(extra))


def held_force(scenario: ScenarioModel) -> HeldForce:
    """The scenario's held gas force (evaluated every ``gas.coupling_interval`` steps)."""
    return HeldForce(coupling_for(scenario), scenario.gas.coupling_interval, scenario.run.dt)


def gas_force(scenario: ScenarioModel, extra=None):
    """``external_force`` for the numpy engine: ``extra`` alone with the gas off."""
    if not scenario.gas.enabled:
        return extra
    return GasForce(held_force(scenario), extra)


class LammpsGas:
    """``fix external`` callback: evaluate the gas on LAMMPS's atoms, write the forces."""

    def __init__(self, lmp, held: HeldForce, dimension: int) -> None:
        self.lmp, self.held, self.dim = lmp, held, dimension

    def __call__(self, caller, step: int, nlocal: int, tag, x, fexternal) -> None:
        get = self.lmp.numpy.extract_atom  # views of LAMMPS's arrays, read only
        dim = self.dim
        f = self.held.evaluate(
            tag[:nlocal],
            x[:nlocal, :dim],
            get("v")[:nlocal, :dim],
            get("rmass")[:nlocal],
            get("radius")[:nlocal],
        )
        if dim == 2:
            fexternal[:nlocal, 2] = 0.0
        fexternal[:nlocal, :dim] = f


def attach(lmp, spec: dict) -> HeldForce:
    """Add the gas's ``fix external`` to a set-up LAMMPS instance ``lmp`` (the deck up to
    its ``run``) for the resolved scenario ``spec``; the coupling is returned."""
    scenario = ScenarioModel.from_spec(spec)
    held = held_force(scenario)
    callback = LammpsGas(lmp, held, scenario.geometry.dimension)
    lmp.command(f"fix {FIX_ID} all external pf/callback {scenario.gas.coupling_interval} 1")
    lmp.set_fix_external_callback(FIX_ID, callback, None)
    return held
