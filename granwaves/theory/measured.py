"""The tube theory with measured closures: eq. ``eq:motion`` with a friction f(rho, V)
and an axial stress sigma(rho, V) in place of the Bagnold forms of eq. ``eq:reforce``.

Per unit area of a tube of width W (2-d; y up, V < 0 downward, stresses positive in
compression), eq. ``eq:motion`` reads

    rho_t + (rho V)_y = 0,   rho (V_t + V V_y) = -rho g + f(rho, V) / W - sigma_y,

with f the upward wall force per unit length (both walls) and sigma the axial normal
stress (kinetic plus contact). The paper's eq. ``eq:reforce`` is the special case
f = rho_B f_xy(p) V^2, sigma = rho_B (D/W) f_xx(p) V^2 (tested against
:func:`granwaves.theory.dispersion.tube_omega`).

* the uniform flow (eq. ``eq:terminal``'s balance): f(rho0, V0) = rho0 g W;
* the kinetic-wave speed (eq. ``eq:rekvel``): J'(rho) = V + rho dV/drho with
  dV/drho = (g W - f_rho) / f_V along the uniform flow;
* the linear stability (eq. ``eq:omega`` generalised): with Omega = omega - k V0,
  Omega^2 + b Omega + c = 0, b = -i (f_V / W - i k sigma_V) / rho0,
  c = -i k (-g + f_rho / W - i k sigma_rho). Its kinetic root's phase speed tends to
  J'(rho0) as k -> 0.

Closures are callables of (rho, V) with optional ``d_rho`` / ``d_v`` methods (exact
partial derivatives); otherwise central differences are used. Pure functions, no I/O.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from granwaves.errors import InputError
from granwaves.theory.dispersion import _roots_kinetic_first

Closure = Callable[[float, float], float]

#: relative step of the central differences for closures without derivatives
_STEP = 1.0e-5


def partials(law: Closure, rho: float, v: float) -> tuple[float, float]:
    """(d law / d rho, d law / d V) at (rho, V): exact if the law has ``d_rho`` and
    ``d_v``, otherwise central differences."""
    if hasattr(law, "d_rho") and hasattr(law, "d_v"):
        return float(law.d_rho(rho, v)), float(law.d_v(rho, v))
    hr = _STEP * max(abs(rho), 1e-6)
    hv = _STEP * max(abs(v), 1e-3)
    d_rho = (law(rho + hr, v) - law(rho - hr, v)) / (2 * hr)
    d_v = (law(rho, v + hv) - law(rho, v - hv)) / (2 * hv)
    return float(d_rho), float(d_v)


def uniform_velocity(
    rho: float, friction: Closure, W: float, g: float, v_range: tuple[float, float]
) -> float:
    """V0 < 0 with f(rho, V0) = rho g W (the uniform flow, eq. ``eq:terminal``'s balance),
    searched in ``v_range`` (the velocities the closure was measured at); NaN when the
    balance has no root there."""
    lo, hi = sorted(v_range)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return float("nan")

    def excess(v: float) -> float:
        return friction(rho, v) - rho * g * W

    a, b = excess(lo), excess(hi)
    if not (np.isfinite(a) and np.isfinite(b)) or a * b > 0:
        return float("nan")
    return float(brentq(excess, lo, hi, xtol=1e-10, rtol=1e-12))


@dataclass(frozen=True)
class UniformFlow:
    """The uniform state at rho0 and the closures' partial derivatives there."""

    rho0: float
    v0: float
    f_rho: float
    f_v: float
    s_rho: float
    s_v: float
    W: float
    g: float

    @property
    def dv_drho(self) -> float:
        """dV0/drho along f(rho, V0(rho)) = rho g W."""
        return (self.g * self.W - self.f_rho) / self.f_v

    @property
    def kinetic_speed(self) -> float:
        """J'(rho0) = V0 + rho0 dV0/drho (eq. ``eq:rekvel`` with a measured f)."""
        return self.v0 + self.rho0 * self.dv_drho

    @property
    def sound_speed(self) -> float:
        """sqrt(d sigma / d rho) (NaN if negative): the dynamic waves' speed V0 +- c."""
        return float(np.sqrt(self.s_rho)) if self.s_rho >= 0 else float("nan")


def uniform_flow(
    rho0: float,
    friction: Closure,
    stress: Closure,
    W: float,
    g: float,
    v_range: tuple[float, float],
) -> UniformFlow:
    """The uniform flow at ``rho0`` with the closures' derivatives (NaN V0: no balance)."""
    if rho0 <= 0 or W <= 0 or g <= 0:
        raise InputError(f"rho0 = {rho0:g}, W = {W:g}, g = {g:g} must all be > 0")
    v0 = uniform_velocity(rho0, friction, W, g, v_range)
    if not np.isfinite(v0):
        nan = float("nan")
        return UniformFlow(rho0, nan, nan, nan, nan, nan, W, g)
    f_rho, f_v = partials(friction, rho0, v0)
    s_rho, s_v = partials(stress, rho0, v0)
    return UniformFlow(rho0, v0, f_rho, f_v, s_rho, s_v, W, g)


def measured_omega(k, flow: UniformFlow) -> np.ndarray:
    """omega(k), shape (..., 2) as [kinetic, dynamic], of the linearised equations
    about the uniform flow (the generalised eq. ``eq:omega``, module docstring)."""
    k = np.asarray(k, dtype=float)
    f = flow
    big_b = f.f_v / f.W - 1j * k * f.s_v
    big_a = -f.g + f.f_rho / f.W - 1j * k * f.s_rho
    b = -1j * big_b / f.rho0
    c = -1j * k * big_a
    kinetic, dynamic = _roots_kinetic_first(b + 0 * k, c)
    return np.stack([k * f.v0 + kinetic, k * f.v0 + dynamic], axis=-1)


@dataclass(frozen=True)
class Growth:
    """The largest growth rate Im omega over a band of wavenumbers, and where."""

    max_growth: float  # 1/s
    k_at_max: float  # 1/cm
    branch: str  # "kinetic" or "dynamic"
    long_wave_speed: float  # Re omega / k of the kinetic root at the smallest k


def growth(flow: UniformFlow, k: np.ndarray) -> Growth:
    """The most unstable mode of :func:`measured_omega` on the wavenumbers ``k``."""
    if not np.isfinite(flow.v0):
        nan = float("nan")
        return Growth(nan, nan, "", nan)
    omega = measured_omega(k, flow)
    i, j = np.unravel_index(int(np.argmax(omega.imag)), omega.shape)
    return Growth(
        float(omega.imag[i, j]),
        float(k[i]),
        ("kinetic", "dynamic")[j],
        float(omega[0, 0].real / k[0]),
    )
