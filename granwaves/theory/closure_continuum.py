"""The 1-D equations eq. ``eq:motion`` with measured closures, integrated from a given
density and velocity profile (issue 26, item 5: "the continuum solver run from the
simulation's initial density profile").

In flux form for U = (rho, m = rho V) on a periodic tube of width W,

    rho_t + m_y = 0,   m_t + (m^2 / rho + sigma(rho, V))_y = -rho g + f(rho, V) / W,

with the friction f and the axial stress sigma of :mod:`granwaves.theory.measured`.
The paper's own integration (:mod:`granwaves.theory.continuum`) is a staggered leapfrog
for its smooth model force; the measured closures meet near-empty and near-jammed
regions, so this one is a shock-capturing finite-volume scheme: MUSCL reconstruction
of (rho, V) with the minmod limiter, the local Lax-Friedrichs (Rusanov) flux with the
largest characteristic speed |V| + sqrt(max(d sigma/d rho, 0)) + |d sigma/d V| / rho
(rho, V and the derivatives taken where the closures are evaluated),
and Heun's (SSP-RK2) step at Courant number ``courant``; mass is conserved to rounding.
A closure is evaluated only inside the domain it was measured on: (rho, V) are clipped
to ``rho_range`` and ``v_range`` before it is called (outside, a fitted polynomial says
nothing); the fraction of cell-steps clipped is returned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwaves.errors import InputError
from granwaves.theory.measured import Closure

#: densities below this are vacuum (V is set to 0 there)
RHO_FLOOR = 1.0e-6


class ContinuumBlowUp(InputError):
    """The integration produced non-finite values or a vanishing time step."""


@dataclass(frozen=True)
class ClosureFlow:
    """The closures, the tube and where the closures may be evaluated."""

    friction: Closure
    stress: Closure
    W: float
    g: float
    rho_range: tuple[float, float]
    v_range: tuple[float, float]


@dataclass
class Evolution:
    """Snapshots of rho and V (times x grid) and the fraction of clipped evaluations."""

    time: np.ndarray
    rho: np.ndarray
    v: np.ndarray
    clipped_fraction: float
    mass_drift: float  # relative change of the total mass (rounding)


def _minmod(a, b):
    return np.where(a * b > 0, np.sign(a) * np.minimum(np.abs(a), np.abs(b)), 0.0)


class _Rhs:
    def __init__(self, flow: ClosureFlow, dx: float):
        self.flow, self.dx = flow, dx
        self.clipped = 0
        self.evaluated = 0

    def _closures(self, rho, v):
        lo, hi = self.flow.rho_range
        vlo, vhi = self.flow.v_range
        rc, vc = np.clip(rho, lo, hi), np.clip(v, vlo, vhi)
        self.clipped += int(np.count_nonzero((rc != rho) | (vc != v)))
        self.evaluated += rho.size
        return rc, vc

    def speed(self, rho, v):
        rc, vc = self._closures(rho, v)
        st = self.flow.stress
        if hasattr(st, "d_rho") and hasattr(st, "d_v"):
            ds_drho, ds_dv = st.d_rho(rc, vc), st.d_v(rc, vc)
        else:
            h = 1e-6
            ds_drho = (st(rc + h, vc) - st(rc - h, vc)) / (2 * h)
            ds_dv = (st(rc, vc + 1e-3) - st(rc, vc - 1e-3)) / 2e-3
        return np.abs(v) + np.sqrt(np.maximum(ds_drho, 0.0)) + np.abs(ds_dv) / rc

    def __call__(self, u: np.ndarray) -> tuple[np.ndarray, float]:
        rho = np.maximum(u[0], RHO_FLOOR)
        v = np.where(u[0] > RHO_FLOOR, u[1] / rho, 0.0)
        # MUSCL on (rho, V): left/right states at the face i+1/2
        faces = []
        for q in (rho, v):
            slope = _minmod(q - np.roll(q, 1), np.roll(q, -1) - q)
            faces.append((q + 0.5 * slope, np.roll(q - 0.5 * slope, -1)))
        (rl, rr), (vl, vr) = faces
        rl, rr = np.maximum(rl, RHO_FLOOR), np.maximum(rr, RHO_FLOOR)
        st = self.flow.stress

        def flux(r, vv):
            rc, vc = self._closures(r, vv)
            return np.stack([r * vv, r * vv * vv + st(rc, vc)])

        a = np.maximum(self.speed(rl, vl), self.speed(rr, vr))
        ul, ur = np.stack([rl, rl * vl]), np.stack([rr, rr * vr])
        face = 0.5 * (flux(rl, vl) + flux(rr, vr)) - 0.5 * a * (ur - ul)
        div = (face - np.roll(face, 1, axis=1)) / self.dx
        rc, vc = self._closures(rho, v)
        source = np.stack(
            [np.zeros_like(rho), -rho * self.flow.g + self.flow.friction(rc, vc) / self.flow.W]
        )
        return -div + source, float(a.max())


def evolve(
    rho0: np.ndarray,
    v0: np.ndarray,
    length: float,
    flow: ClosureFlow,
    t_end: float,
    sample_interval: float = 0.01,
    courant: float = 0.4,
) -> Evolution:
    """Integrate from the profiles ``rho0``, ``v0`` on a periodic grid of ``length``."""
    rho0, v0 = np.asarray(rho0, float), np.asarray(v0, float)
    if rho0.shape != v0.shape or rho0.ndim != 1 or rho0.size < 8:
        raise InputError("rho0 and v0 must be 1-d profiles of the same length (>= 8 points)")
    if t_end <= 0 or sample_interval <= 0 or not 0 < courant <= 0.5:
        raise InputError("t_end, sample_interval > 0 and 0 < courant <= 0.5 are required")
    dx = length / rho0.size
    rhs = _Rhs(flow, dx)
    u = np.stack([rho0, rho0 * v0])
    mass0 = float(u[0].sum())
    t, times, rhos, vs = 0.0, [0.0], [rho0.copy()], [v0.copy()]
    next_sample = sample_interval
    while t < t_end - 1e-12:
        k1, a = rhs(u)
        dt = min(courant * dx / max(a, 1e-12), next_sample - t, t_end - t)
        u1 = u + dt * k1
        k2, _ = rhs(u1)
        u = 0.5 * (u + u1 + dt * k2)
        t += dt
        if not np.all(np.isfinite(u)) or dt < 1e-9 * t_end:
            raise ContinuumBlowUp(f"the integration blew up at t = {t:.4g} (dt = {dt:.3g})")
        if t >= next_sample - 1e-12:
            rho = np.maximum(u[0], RHO_FLOOR)
            times.append(t)
            rhos.append(u[0].copy())
            vs.append(np.where(u[0] > RHO_FLOOR, u[1] / rho, 0.0))
            next_sample += sample_interval
    frac = rhs.clipped / max(rhs.evaluated, 1)
    drift = float(u[0].sum()) / mass0 - 1.0
    return Evolution(np.asarray(times), np.asarray(rhos), np.asarray(vs), frac, drift)


def pattern_speed(rho: np.ndarray, dy: float, dt: float, lag: int = 1) -> np.ndarray:
    """Per pair of snapshots ``lag`` apart, the shift (cm/s) that maximises the periodic
    cross-correlation of the density fluctuation (parabolic sub-grid peak): the speed of
    the dominant pattern, for the continuum and the DEM's CG density alike."""
    d = rho - rho.mean(axis=1, keepdims=True)
    spectrum = np.fft.rfft(d, axis=1)
    corr = np.fft.irfft(spectrum[lag:] * np.conj(spectrum[:-lag]), n=d.shape[1], axis=1)
    n = d.shape[1]
    i = np.argmax(corr, axis=1)
    c0 = corr[np.arange(corr.shape[0]), i]
    cm = corr[np.arange(corr.shape[0]), (i - 1) % n]
    cp = corr[np.arange(corr.shape[0]), (i + 1) % n]
    den = cm - 2 * c0 + cp
    frac = np.where(den != 0, 0.5 * (cm - cp) / np.where(den != 0, den, 1.0), 0.0)
    shift = (i + frac + n / 2) % n - n / 2
    return shift * dy / (lag * dt)


def contrast(rho: np.ndarray) -> np.ndarray:
    """std_y(rho) / mean_y(rho) per snapshot."""
    return rho.std(axis=1) / rho.mean(axis=1)
