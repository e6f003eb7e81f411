"""The gas's forces on the grains (docs/gas.md, "Forces on the grains").

:class:`GasCoupling` bins the grains into the gas's cells, solves the column
(:func:`granwaves.gas.column.solve_column`) and gives each grain i

* the drag ``c_i (u_g - v_i)`` along the axis and ``-c_i v_i`` across it (the 1-D gas has
  no transverse velocity), ``c_i`` from the cell's solid fraction and slip;
* the pressure-gradient force on its volume, ``-V_i dp'/dy + V_i rho_g g`` (buoyancy: the
  gradient of the reduced pressure and the gas's hydrostatic part).

Summed over the grains the drag is what the gas loses: with the loop's or the open
tube's condition the gas's forces on all grains add up to the wall shear on the gas plus
the grains' buoyancy. :class:`HeldForce` is the coupling as LAMMPS's ``fix external
pf/callback N 1`` applies it: evaluated every ``N`` steps, held and applied every step.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granwaves.gas.column import Cells, GasSolution, solve_column
from granwaves.gas.drag import DRAG_LAWS

#: the flow axis (y): gravity along -y
AXIS = 1


@dataclass
class GasCoupling:
    """The gas in a geometry: cell ``edges`` (cm) along the axis, their ``volume`` (cm^3;
    in 2-d the area times a unit depth) and wall-shear constants ``wall_shear`` (1/cm^2);
    ``periodic`` (y wraps at ``length``); the gas's ``mu``, ``rho``, the ``law`` name;
    the grains' material ``grain_density`` (their volume is m / density) and ``gravity``.
    ``flux``: an imposed volume flux (cm/s), None: the reduced pressure returns to itself.
    """

    edges: np.ndarray
    volume: np.ndarray
    wall_shear: np.ndarray
    periodic: bool
    mu: float
    rho: float
    law: str
    grain_density: float
    gravity: float
    flux: float | None = None
    last: GasSolution | None = field(default=None, repr=False)
    cells: Cells = field(init=False, repr=False)

    @property
    def length(self) -> float:
        return float(self.edges[-1] - self.edges[0])

    def __post_init__(self) -> None:
        self.cells = Cells(np.diff(self.edges), self.volume, self.wall_shear)

    def cell_of(self, y: np.ndarray) -> np.ndarray:
        """Each grain's cell (-1: outside the gas, below an open bottom or parked above)."""
        y0 = self.edges[0]
        if self.periodic:
            y = y0 + np.mod(y - y0, self.length)
        k = np.searchsorted(self.edges, y, side="right") - 1
        k[(y < y0) | (y >= self.edges[-1])] = -1
        return np.minimum(k, len(self.volume) - 1)

    def forces(
        self, x: np.ndarray, v: np.ndarray, mass: np.ndarray, radius: np.ndarray
    ) -> np.ndarray:
        """(N, dimension) gas forces on grains at ``x`` with velocities ``v`` (dyn)."""
        n, dim = x.shape
        out = np.zeros((n, dim))
        if self.mu == 0.0 and self.rho == 0.0:
            return out
        cell = self.cell_of(np.asarray(x[:, AXIS], dtype=float))
        volume = mass / self.grain_density
        law = DRAG_LAWS[self.law][0]
        if self.mu == 0.0:  # no viscosity, no drag: buoyancy in the hydrostatic gas only
            out[cell >= 0, AXIS] = volume[cell >= 0] * self.rho * self.gravity
            return out
        sol = solve_column(
            self.cells,
            cell,
            volume,
            2.0 * radius,
            v[:, AXIS],
            law,
            self.mu,
            self.rho,
            self.flux,
            guess=None if self.last is None else self.last.q,
        )
        self.last = sol
        inside = cell >= 0
        k = cell[inside]
        c = sol.c[inside]
        f = -c[:, None] * v[inside]
        f[:, AXIS] += c * sol.u_g[k]
        f[:, AXIS] += volume[inside] * (self.rho * self.gravity - sol.dpdy[k])
        out[inside] = f
        return out

    def stiffness(self, mass: np.ndarray, dt_held: float) -> float:
        """The largest ``c_i dt_held / m_i`` of the last evaluation: the held drag is
        stable (and first-order accurate) while it stays well below 1."""
        if self.last is None or not len(mass):
            return 0.0
        return float(np.max(self.last.c * dt_held / mass))


def coupling_for(scenario, flux: float | None = None) -> GasCoupling:
    """The :class:`GasCoupling` of a scenario (:class:`granwaves.model.ScenarioModel`);
    ``gas.bottom = "sealed"`` imposes the flux 0, else ``flux`` (None: the loop's
    condition)."""
    g, gas = scenario.geometry, scenario.gas
    edges = np.asarray(g.bin_edges(gas.cell_height or scenario.run.bin_height), dtype=float)
    area = np.asarray(g.bin_areas(edges), dtype=float)  # 2-d: per unit depth (cm^3)
    width = np.asarray(g.width_at(0.5 * (edges[:-1] + edges[1:])), dtype=float)
    shear = (12.0 if g.dimension == 2 else 32.0) / width**2
    return GasCoupling(
        edges=edges,
        volume=area,
        wall_shear=shear,
        periodic=g.periodic,
        mu=gas.viscosity,
        rho=gas.density,
        law=gas.drag_law(g.dimension),
        grain_density=scenario.particles.density,
        gravity=scenario.run.gravity,
        flux=0.0 if flux is None and gas.bottom == "sealed" else flux,
    )


class HeldForce:
    """The gas force as ``fix external pf/callback N 1`` applies it: evaluated at the steps
    ``step % N == 0`` (and at the set-up), held per atom id and applied at every step.
    Called as the reference DEM's ``external_force(dem)``."""

    def __init__(self, coupling: GasCoupling, interval: int, dt: float) -> None:
        self.coupling, self.interval, self.dt = coupling, int(interval), float(dt)
        self.held = np.zeros((0, 2))
        self.calls = 0
        self.stiffness = 0.0
        self.fluxes: list[float] = []
        self.axial: list[float] = []  # the gas's total axial force on the grains (dyn)
        self.weight = 0.0  # the grains' weight at the last evaluation (dyn)
        self._step = -1

    def evaluate(self, ids, x, v, mass, radius) -> np.ndarray:
        """Evaluate the gas now and hold the forces of atoms ``ids``."""
        f = self.coupling.forces(x, v, mass, radius)
        top = int(ids.max(initial=0)) + 1
        if self.held.shape[0] < top or self.held.shape[1] != f.shape[1]:
            self.held = np.zeros((top, f.shape[1]))
        self.held[:] = 0.0
        self.held[ids] = f
        self.calls += 1
        self.stiffness = max(self.stiffness, self.coupling.stiffness(mass, self.interval * self.dt))
        if self.coupling.last is not None:
            self.fluxes.append(self.coupling.last.q)
        self.axial.append(float(f[:, AXIS].sum()))
        self.weight = float(np.sum(mass)) * self.coupling.gravity
        return f

    def __call__(self, dem) -> np.ndarray:
        """The held force of the DEM's atoms, evaluated anew at ``step % N == 0`` (once per
        step: the numpy session's second set-up at step 0 finds the same state)."""
        if self.calls == 0 or (dem.step % self.interval == 0 and dem.step != self._step):
            self._step = dem.step
            return self.evaluate(dem.ids, dem.positions, dem.velocities, dem.mass, dem.radius)
        return self.held[dem.ids]

    def summary(self) -> dict:
        """What the manifest records of the coupling: the mean over the evaluations of the
        flux and of the gas's total axial force on the grains (dyn; 2-d: per cm of depth),
        and the grains' weight (dyn) to compare it with."""
        q, axial = np.asarray(self.fluxes), np.asarray(self.axial)
        return {
            "evaluations": self.calls,
            "law": self.coupling.law,
            "max_held_stiffness": self.stiffness,
            "mean_flux": float(q.mean()) if len(q) else 0.0,
            "mean_axial_force": float(axial.mean()) if len(axial) else 0.0,
            "weight": self.weight,
        }
