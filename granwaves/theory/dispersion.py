"""Linear stability of uniform flows: eq. ``eq:wk`` and the tube relation eq. ``eq:omega``.

Both relations are quadratics in Omega = omega - k v0. Their two roots are
returned in a fixed order, ``[kinetic, dynamic]``:

* the *kinetic* branch is the root with omega -> 0 as k -> 0; its phase speed
  tends to the kinetic-wave speed dj/drho (eq. ``eq:kvel2``, eq. ``eq:rekvel``);
* the *dynamic* branch is the root that stays finite at k = 0 (omega -> -i mu for
  eq. ``eq:wk``): the relaxation of the velocity towards eq. ``eq:uniform``.

The paper calls both roots of eq. ``eq:wk`` dynamic modes and the kinetic wave
a separate (eq. ``eq:kvel``) mechanism; the name "kinetic branch" here only says
which root carries the kinetic wave at long wavelengths (for (mu, nu) = (2, -1)
it is the root 2k, for (-2, -1) the root 0).

The square root is taken continuously from k = 0 (``b * sqrt(1 - 4c/b^2)``), so
the labels cannot swap unless the discriminant vanishes for real k (for eq.
``eq:wk`` only when nu = 1, at k = |mu|/2). A perturbation grows when Im omega > 0.

Checks of the paper's algebra (see also tests/test_theory_dispersion.py):

* eq. ``eq:linear`` and eq. ``eq:wk`` are right; for (mu, nu) = (2, -1) the roots
  are exactly 2k and -2i, for (-2, -1) exactly 0 and 2k + 2i, as the paper says.
* eq. ``eq:tubeset`` as printed has two typos: the coefficient of eps_p should
  read g - (v0^2/W)(df_xy/dp - i k D df_xx/dp) (f_xx and f_xy are swapped), and
  the eps_v coefficient should carry the factor p0: i p0 (k v0 - omega). With
  both corrections it gives eq. ``eq:omega`` exactly, which is what this module
  solves (:func:`tube_linear_matrix` is the corrected eq. ``eq:tubeset``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwaves.errors import InputError
from granwaves.theory.laws import (
    Law,
    derivative,
    require_finite,
    require_law_positive,
    require_nonnegative,
    require_packing_fraction,
    require_positive,
)

BRANCHES = ("kinetic", "dynamic")
#: branch names for mu = 0, where both roots start at omega = 0 (eq:wk with the + and - sign)
SIGN_BRANCHES = ("plus", "minus")


def model_branch_names(mu: float) -> tuple[str, str]:
    """Names of the two columns returned by :func:`model_omega`."""
    return SIGN_BRANCHES if mu == 0 else BRANCHES


def _roots_kinetic_first(b, c):
    """Roots of Omega^2 + b Omega + c = 0 as (kinetic, dynamic), b != 0.

    The dynamic root is (-b - s)/2 with s = b sqrt(1 - 4c/b^2) (principal root,
    s -> b as c -> 0); the kinetic one is c / dynamic (product of the roots), which
    has no cancellation as k -> 0.
    """
    s = b * np.sqrt(1.0 - 4.0 * c / (b * b))
    dynamic = -0.5 * (b + s)
    kinetic = c / dynamic
    return kinetic, dynamic


# --------------------------------------------------------------------------- model force


def uniform_velocity(rho0: float, mu: float, nu: float) -> float:
    """v = rho0^((1-nu)/mu), the uniform solution eq. ``eq:uniform`` of eq. ``eq:force``."""
    if mu == 0:
        raise InputError("mu = 0: eq:uniform v = rho^((1-nu)/mu) divides by mu")
    require_positive("rho0", rho0)
    return float(rho0 ** ((1.0 - nu) / mu))


def model_kinetic_speed(mu: float, nu: float) -> float:
    """U = dj/drho = (mu - nu + 1)/mu at rho = 1, from j = rho^((mu-nu+1)/mu), eq. ``eq:kvel2``."""
    require_finite("mu", mu)
    require_finite("nu", nu)
    if mu == 0:
        raise InputError("mu = 0: the kinetic speed (mu - nu + 1)/mu of eq:kvel2 divides by mu")
    return (mu - nu + 1.0) / mu + 0.0  # + 0.0: no "-0.0"


def model_linear_matrix(k, mu: float, nu: float) -> np.ndarray:
    """Eq. ``eq:linear`` written as omega * (eps_rho, eps_v) = M(k) (eps_rho, eps_v).

    Row 1 is the mass equation (omega - k) eps_rho - k eps_v = 0; row 2 the momentum
    equation [k + i(1-nu)] eps_rho + [(k - omega) - i mu] eps_v = 0. Shape (..., 2, 2).
    """
    k = np.asarray(k, dtype=complex)
    m = np.empty(k.shape + (2, 2), dtype=complex)
    m[..., 0, 0] = k
    m[..., 0, 1] = k
    m[..., 1, 0] = k + 1j * (1.0 - nu)
    m[..., 1, 1] = k - 1j * mu
    return m


def model_omega(k, mu: float, nu: float) -> np.ndarray:
    """omega(k) of eq. ``eq:wk`` for the force eq. ``eq:force`` about rho = v = 1.

    omega = [2k - i mu +- sqrt(4k[k + i(1-nu)] - mu^2)] / 2, returned with shape
    (..., 2) as [kinetic, dynamic] (module docstring). For mu = 0 (where rho = 1 is
    uniform for any v, and the paper's v = 1 is used) the branches are [+, -].
    """
    require_finite("mu", mu)
    require_finite("nu", nu)
    k = np.asarray(k, dtype=float)
    if not np.all(np.isfinite(k)):
        raise InputError("k must be finite")
    # Omega = omega - k solves Omega^2 + i mu Omega - k (k + i (1 - nu)) = 0
    c = -k * (k + 1j * (1.0 - nu))
    if mu == 0:
        s = np.sqrt(-4.0 * c + 0j)
        first, second = 0.5 * s, -0.5 * s
    else:
        first, second = _roots_kinetic_first(1j * mu, c)
    return np.stack([k + first, k + second], axis=-1)


# --------------------------------------------------------------------------- tube


@dataclass(frozen=True)
class TubeFlow:
    """A uniform tube flow, eq. ``eq:tubeuni``: p0, v0 and the Bagnold laws at p0."""

    p0: float
    v0: float
    f_xy: float
    df_xy: float
    f_xx: float
    df_xx: float
    D: float
    W: float
    g: float


def tube_flow(p0: float, f_xx: Law, f_xy: Law, D: float, W: float, g: float) -> TubeFlow:
    """Evaluate eq. ``eq:tubeuni`` (v0 = -sqrt(p0 g W / f_xy(p0))) and the laws at p0."""
    p0 = require_packing_fraction("p", p0)
    D = require_nonnegative("D", D)
    W = require_positive("W", W)
    g = require_positive("g", g)
    fxy = require_law_positive("f_xy", f_xy, p0)
    fxx = require_finite("f_xx(p)", f_xx(p0))
    v0 = -float(np.sqrt(p0 * g * W / fxy))
    return TubeFlow(p0, v0, fxy, derivative(f_xy, p0), fxx, derivative(f_xx, p0), D, W, g)


def _tube_coefficients(k, flow: TubeFlow):
    """b, c of eq. ``eq:omega`` written as Omega^2 + b Omega + c = 0."""
    f = flow
    h = f.f_xy - 1j * k * f.D * f.f_xx
    gk = f.g - (f.v0**2 / f.W) * (f.df_xy - 1j * k * f.D * f.df_xx)
    b = -1j * (2.0 * f.v0 / (f.p0 * f.W)) * h
    c = 1j * k * gk
    return b, c


def tube_omega(k, p0: float, f_xx: Law, f_xy: Law, D: float, W: float, g: float) -> np.ndarray:
    """omega(k) of eq. ``eq:omega`` (Omega = omega - k v0), shape (..., 2), [kinetic, dynamic]::

        Omega^2 - i (2 v0/(p0 W)) (f_xy - i k D f_xx) Omega
            + i k [g - (v0^2/W)(df_xy/dp - i k D df_xx/dp)] = 0,

    with the laws evaluated at p0 and v0 from eq. ``eq:tubeuni``. As k -> 0 the kinetic
    branch's phase speed tends to U(p0) of eq. ``eq:rekvel``.
    """
    flow = tube_flow(p0, f_xx, f_xy, D, W, g)
    k = np.asarray(k, dtype=float)
    b, c = _tube_coefficients(k, flow)
    kinetic, dynamic = _roots_kinetic_first(b + 0 * k, c)
    return np.stack([k * flow.v0 + kinetic, k * flow.v0 + dynamic], axis=-1)


def tube_linear_matrix(k, flow: TubeFlow) -> np.ndarray:
    """The corrected eq. ``eq:tubeset`` as omega * (eps_p, eps_v) = M (eps_p, eps_v).

    Linearising p (v_t + v v_x) = -p g + f_xy(p) v^2/W - (D/W) d(f_xx(p) v^2)/dx
    (eq. ``eq:motion`` with eq. ``eq:reforce`` per unit mass and width, v < 0) gives
    (k v0 - omega) eps_p + p0 k eps_v = 0 and
    [g - (v0^2/W)(f_xy' - i k D f_xx')] eps_p
        + [i p0 (k v0 - omega) - (2 v0/W)(f_xy - i k D f_xx)] eps_v = 0.
    """
    f = flow
    k = np.asarray(k, dtype=complex)
    gk = f.g - (f.v0**2 / f.W) * (f.df_xy - 1j * k * f.D * f.df_xx)
    h = f.f_xy - 1j * k * f.D * f.f_xx
    m = np.empty(k.shape + (2, 2), dtype=complex)
    m[..., 0, 0] = k * f.v0
    m[..., 0, 1] = f.p0 * k
    # i p0 (k v0 - omega) eps_v = (2 v0/W) h eps_v - gk eps_p
    m[..., 1, 0] = gk / (1j * f.p0)
    m[..., 1, 1] = k * f.v0 - (2.0 * f.v0 / f.W) * h / (1j * f.p0)
    return m


# --------------------------------------------------------------------------- summaries


@dataclass(frozen=True)
class Stability:
    """Phase speeds Re omega/k and growth rates Im omega of both branches over a k grid."""

    k: np.ndarray
    omega: np.ndarray  # (nk, 2) complex, [kinetic, dynamic]
    max_growth: float
    k_at_max_growth: float
    branch_at_max_growth: str
    unstable: bool  # some Im omega > tolerance
    marginal: bool  # not unstable, but some |Im omega| <= tolerance at k > 0

    @property
    def phase_speed(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.omega.real / self.k[:, None]

    @property
    def growth(self) -> np.ndarray:
        return self.omega.imag


def stability(
    k: np.ndarray, omega: np.ndarray, rtol: float = 1.0e-10, names: tuple[str, str] = BRANCHES
) -> Stability:
    """Decide "unstable" (some ``Im omega > rtol * (1 + |omega|)``) on the grid ``k``."""
    k = np.asarray(k, dtype=float)
    omega = np.asarray(omega)
    tol = rtol * (1.0 + np.abs(omega))
    growth = omega.imag
    i, j = np.unravel_index(int(np.argmax(growth)), growth.shape)
    unstable = bool(np.any(growth > tol))
    positive_k = (k > 0)[:, None]
    marginal = (not unstable) and bool(np.any((np.abs(growth) <= tol) & positive_k))
    return Stability(
        k=k,
        omega=omega,
        max_growth=float(growth[i, j]),
        k_at_max_growth=float(k[i]),
        branch_at_max_growth=names[j],
        unstable=unstable,
        marginal=marginal,
    )


def wavenumber_grid(k_max: float, n: int) -> np.ndarray:
    """n wavenumbers in (0, k_max] (k = 0 is left out: Re omega/k is undefined there)."""
    require_positive("kmax", k_max)
    if n < 2:
        raise InputError(f"nk = {n} must be >= 2")
    return np.linspace(k_max / n, k_max, n)
