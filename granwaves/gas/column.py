"""The gas column: incompressible 1-D gas on cells along the axis (docs/gas.md).

Cells ``c`` of height ``dy_c``, volume ``V_c`` and width ``W_c`` hold grains of volumes
``V_i`` and axial velocities ``v_i``; ``phi_c = sum V_i / V_c`` and ``u_p`` the
volume-weighted mean velocity. Gas-volume conservation (incompressible) makes the volume
flux uniform, ``(1 - phi) u_g + phi u_p = q``, so ``u_g = (q - phi u_p) / (1 - phi)``.
The gas's momentum balance with its inertia neglected (the gas's density is 1e-3 of the
grains', its acceleration that of the grains) is, per unit volume of the mixture,

    0 = -(1 - phi) dp'/dy - D - (1 - phi) k_w mu u_g,      D = sum_i c_i (u_g - v_i) / V_c

with ``p' = p + rho_g g y`` the pressure less the gas's hydrostatic part, ``D`` the drag of
the gas on the grains and ``k_w mu u_g`` the wall shear of the gas's mean flow (plane
Poiseuille between the tube walls: ``k_w = 12 / W^2``; in a pipe of diameter D: 32 / D^2).
Boundary condition, fixing ``q``: the reduced pressure returns to itself,
``sum_c dy_c dp'/dy = 0`` (periodic loop: around the loop; open bottom: both ends at the
ambient pressure of the same height). ``q`` may instead be imposed (a fixed bed fed at
``q``; ``q = 0``: a tube closed to the gas below).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from granwaves.gas.cell_drag import cell_drag

#: the solid fraction used for cells above it (keeps 1 - phi away from 0)
PHI_MAX = 0.88


@dataclass(frozen=True)
class Cells:
    """The cells along the axis: heights, volumes, widths (for the wall shear)."""

    dy: np.ndarray
    volume: np.ndarray
    wall_shear: np.ndarray  # k_w (1/cm^2): 12 / W^2 (channel) or 32 / D^2 (pipe); 0: none


@dataclass(frozen=True)
class GasSolution:
    """The solved column: flux ``q`` (cm/s), per cell ``phi``, ``u_p``, ``u_g`` (cm/s),
    ``dpdy`` (reduced pressure gradient, dyn/cm^3) and per grain ``c`` (g/s)."""

    q: float
    phi: np.ndarray
    u_p: np.ndarray
    u_g: np.ndarray
    dpdy: np.ndarray
    c: np.ndarray

    def pressure(self, dy: np.ndarray) -> np.ndarray:
        """The reduced pressure at the cells' upper edges, 0 at the bottom (dyn/cm^2)."""
        return np.cumsum(self.dpdy * dy)


def solve_column(
    cells: Cells,
    cell: np.ndarray,
    volume: np.ndarray,
    diameter: np.ndarray,
    v_axial: np.ndarray,
    law,
    mu: float,
    rho: float,
    flux: float | None = None,
    guess: float | None = None,
) -> GasSolution:
    """Solve the column for grains in cells ``cell`` (indices; -1: outside the gas) with
    volumes, diameters and axial velocities; ``law`` a :data:`granwaves.gas.drag.DRAG_LAWS`
    law (summed per cell by :func:`granwaves.gas.cell_drag.cell_drag` once, then per trial
    flux); ``flux`` imposed, or
    None: the reduced pressure returns to itself (found by secant steps from ``guess``,
    the last evaluation's flux, else by bisection)."""
    nc = len(cells.dy)
    inside = cell >= 0
    k, vol, d, v = cell[inside], volume[inside], diameter[inside], v_axial[inside]
    solid = np.bincount(k, weights=vol, minlength=nc)
    phi = np.minimum(solid / cells.volume, PHI_MAX)
    eps = 1.0 - phi
    u_p = np.divide(
        np.bincount(k, weights=vol * v, minlength=nc),
        solid,
        out=np.zeros(nc),
        where=solid > 0,
    )

    drag = cell_drag(law, phi, k, d, vol, u_p[k] - v, mu, rho, nc)

    phi_u_p, inv_eps = phi * u_p, 1.0 / eps
    to_dpdy = -inv_eps / cells.volume  # dp'/dy per unit drag of a cell
    shear = cells.wall_shear * mu

    def state(q: float):
        u_g = (q - phi_u_p) * inv_eps
        s = u_g - u_p
        dpdy = drag.drag(s) * to_dpdy - shear * u_g
        return u_g, s, dpdy

    seen: dict[float, tuple] = {}  # the states of this solve's trial fluxes

    def residual(q: float) -> float:
        seen[q] = state(q)
        return float(cells.dy @ seen[q][2])

    q = _loop_flux(residual, v, guess) if flux is None else float(flux)
    u_g, s, dpdy = seen[q] if q in seen else state(q)
    c_all = np.zeros(len(cell))
    c_all[inside] = drag.grain_c(s)
    return GasSolution(q, phi, u_p, u_g, dpdy, c_all)


def _loop_flux(residual, v: np.ndarray, guess: float | None = None) -> float:
    """The flux at which the reduced pressure returns to itself. ``residual(q)`` (the
    pressure change around the loop) falls as ``q`` rises; between the slowest and the
    fastest grain (and 0, for the wall shear) it changes sign. From a ``guess`` nearby
    (the last evaluation's), secant steps (the residual is nearly linear in q: Darcy);
    bisection (Brent) where they do not settle to 1e-12 of the grains' speed range."""
    lo = min(float(v.min(initial=0.0)), 0.0)
    hi = max(float(v.max(initial=0.0)), 0.0)
    span = max(hi - lo, 1.0)
    if guess is not None and np.isfinite(guess):
        q0, q1 = float(guess), float(guess) + 1e-6 * span
        r0, r1 = residual(q0), residual(q1)
        for _ in range(8):
            if r1 == r0:
                break
            q0, q1, r0 = q1, q1 - r1 * (q1 - q0) / (r1 - r0), r1
            if abs(q1 - q0) < 1e-12 * span and lo <= q0 <= hi:
                return q0  # its error is about the step's, below 1e-12 of the span
            r1 = residual(q1)
    lo, hi = lo - 1e-3 * span, hi + 1e-3 * span
    r_lo, r_hi = residual(lo), residual(hi)
    if r_lo * r_hi > 0.0 or (r_lo == 0.0 and r_hi == 0.0):  # no grains, no shear: q = 0
        return 0.0
    if r_lo == 0.0:
        return lo
    if r_hi == 0.0:
        return hi
    return float(brentq(residual, lo, hi, xtol=1e-13 * span, rtol=1e-15, maxiter=200))
