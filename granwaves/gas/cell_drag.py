"""The drag of a cell's grains summed per cell, for the column's root solve (docs/gas.md,
"Coupling": its cost).

The column (:mod:`granwaves.gas.column`) needs, at each trial flux, the drag of the gas on
the grains of each cell, ``D_c V_c = sum_i c_i (u_g - v_i)``. Every grain of a cell sees
the cell's slip ``s_c = u_g - u_p``, so with ``w_i = u_p - v_i`` (fixed while the flux is
sought) the sum is ``sum_i c_i(s_c) (s_c + w_i)``. For a bed law's dense cells ``c_i = a_i
+ b_i max(|s_c|, floor)`` (:class:`granwaves.gas.drag.BedLaw`), so

    D_c V_c = (A_c + B_c m_c) s_c + AW_c + BW_c m_c,    m_c = max(|s_c|, floor),

with the per-cell sums ``A_c = sum a_i``, ``B_c = sum b_i``, ``AW_c = sum a_i w_i``,
``BW_c = sum b_i w_i`` taken once per evaluation: a trial flux costs operations on the
cells, not on the grains. The viscous term ``mu U_s / K``, ``K`` proportional to ``d^2``,
is evaluated per cell at ``d = 1`` and scaled by each grain's ``V_i / d_i^2``. Grains of
dilute cells (the isolated grain's law, nonlinear in its own diameter) are summed grain by
grain; a law with nothing to prepare (Di Felice's) is summed grain by grain everywhere
(:class:`GrainDrag`). Both give the grain-by-grain sum to rounding
(``tests/test_gas_laws.py``).
"""

from __future__ import annotations

import numpy as np

from granwaves.gas.drag import DENSE_PHI, ERGUN_INERTIAL, SLIP_FLOOR, WEN_YU, BedLaw, _clip


class GrainDrag:
    """The grain-by-grain sum: ``c(slip)`` of :meth:`BedLaw.prepare` or a free law."""

    def __init__(self, law, phi, k, d, volume, w, mu, rho, nc: int) -> None:
        self.c_of = law.prepare(phi[k], d, volume, mu, rho)
        self.k, self.w, self.nc = k, w, nc

    def grain_c(self, s: np.ndarray) -> np.ndarray:
        """Each grain's ``c_i`` (g/s) at the cells' slips ``s``."""
        return self.c_of(s[self.k])

    def drag(self, s: np.ndarray) -> np.ndarray:
        """Per cell ``sum_i c_i (s_c + w_i)`` (dyn) at the cells' slips ``s``."""
        sk = s[self.k]
        return np.bincount(self.k, weights=self.c_of(sk) * (sk + self.w), minlength=self.nc)


class CellDrag:
    """A bed law's drag summed per cell (module docstring): dense cells by their sums,
    dilute cells' grains one by one."""

    def __init__(self, law: BedLaw, phi, k, d, volume, w, mu, rho, nc: int) -> None:
        phi_cell = _clip(phi)
        eps = 1.0 - phi_cell
        pk = phi_cell[k]
        # the bed's viscous term is mu U_s / K with K ~ d^2 (Happel, Gebart, Ergun): per cell
        a_cell = law.viscous(phi_cell, 1.0, 1.0, mu) * eps**2 / phi_cell
        a = a_cell[k] * volume / d**2
        b = ERGUN_INERTIAL * rho * volume / d
        self.k, self.a, self.b, self.nc = k, a, b, nc
        dense = pk >= DENSE_PHI
        kd = k[dense]
        self.sums = [
            np.bincount(kd, weights=x, minlength=nc)
            for x in (a[dense], b[dense], a[dense] * w[dense], b[dense] * w[dense])
        ]
        dilute = ~dense
        self.dilute = dilute
        self.k_dilute, self.w_dilute = k[dilute], w[dilute]
        self.d_dilute, self.a_dilute = d[dilute], a[dilute]
        self.voidage = eps[self.k_dilute] ** -WEN_YU
        self.isolated, self.mu, self.rho = law.isolated, mu, rho

    def _dilute_c(self, m: np.ndarray) -> np.ndarray:
        iso = self.isolated(m[self.k_dilute], self.d_dilute, self.mu, self.rho)
        return np.maximum(iso * self.voidage, self.a_dilute)

    def grain_c(self, s: np.ndarray) -> np.ndarray:
        """Each grain's ``c_i`` (g/s) at the cells' slips ``s``."""
        m = np.maximum(np.abs(s), SLIP_FLOOR)
        c = self.a + self.b * m[self.k]
        if len(self.k_dilute):
            c[self.dilute] = self._dilute_c(m)
        return c

    def drag(self, s: np.ndarray) -> np.ndarray:
        """Per cell ``sum_i c_i (s_c + w_i)`` (dyn) at the cells' slips ``s``."""
        m = np.maximum(np.abs(s), SLIP_FLOOR)
        a, b, aw, bw = self.sums
        out = (a + b * m) * s + aw + bw * m
        if len(self.k_dilute):
            c = self._dilute_c(m)
            sk = s[self.k_dilute]
            out += np.bincount(self.k_dilute, weights=c * (sk + self.w_dilute), minlength=self.nc)
        return out


def cell_drag(law, phi, k, d, volume, w, mu, rho, nc: int) -> CellDrag | GrainDrag:
    """The per-cell drag of ``law`` for grains in cells ``k`` (cells' ``phi``; grains'
    diameters, volumes and ``w_i = u_p - v_i``)."""
    kind = CellDrag if isinstance(law, BedLaw) else GrainDrag
    return kind(law, phi, k, d, volume, w, mu, rho, nc)
