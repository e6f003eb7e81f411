"""The paper's contact law mapped onto LIGGGHTS ``model hertz/stiffness``.

LIGGGHTS-PUBLIC 3.8 (manual ``gran_model_hertz_stiffness``; source
``normal_model_hertz_stiffness.h``, checked by :mod:`granwaves.validate.liggghts_cases`
against a run) computes, with ``s = sqrt(R* delta)`` and the per-type-pair
``fix property/global`` values k_n, k_t, gamma_n, gamma_t::

    F_n = k_n s delta - gamma_n M* s v_n            (= k_n sqrt(R*) delta^1.5 - ...)
    F_t = -gamma_t M* s v_t        (tangential no_history, capped at cof F_n)

(R* = r_i, M* = m_i at a wall). The paper (eq:fnormal, eq:fshear) has
``kn delta^1.5 - gamma_n m_e v_n`` and ``-gamma_t m_e v_t`` with constant gammas. So

* elastic: ``k_n = kn / sqrt(R_ref)`` per type pair, exact at the reference radii
  (the radius classes of :mod:`granwaves.contact`, as for LAMMPS);
* normal damping: LIGGGHTS' damping grows as sqrt(delta), the paper's is constant,
  so no choice matches at all speeds. ``gamma_n`` is solved (brentq) so that a
  head-on collision of the reference pair at :func:`reference_speed` has the
  paper's restitution; :func:`restitution_table` gives the error at other speeds;
* tangential: ``gamma_t`` (and ``k_t`` for mu > 0) is chosen so that the tangential
  impulse per unit sliding speed over one collision at the reference speed is the
  paper's ``gamma_t m_e t_c``; :func:`restitution_table` reports its error too.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from granwaves.contact import ContactLaw

#: Speeds (cm/s) over which the mapping's errors are reported: the runs' impacts.
SPEED_RANGE = (1.0, 3.0, 10.0, 30.0, 100.0, 300.0)
#: cof standing for "no Coulomb cap" (paper: mu = 0 means a purely viscous shear force)
NO_CAP_COF = 1.0e6


#: gravity (cm/s^2) used for the reference speed of a run without gravity
STANDARD_GRAVITY = 981.0


#: reference impact speeds as fractions of sqrt(g d) (d = mean diameter), per contact kind
REFERENCE_FRACTION = {"pair": 0.75, "wall": 0.47}


def reference_speed(gravity: float, radius_mean: float, kind: str = "pair") -> float:
    """The documented reference impact speed of ``kind`` ("pair" or "wall"):
    REFERENCE_FRACTION[kind] * sqrt(g d); g = 981 when the run has none (collision
    tests then use the tube's mapping)."""
    g = gravity if gravity > 0 else STANDARD_GRAVITY
    return REFERENCE_FRACTION[kind] * math.sqrt(g * 2.0 * radius_mean)


@dataclass(frozen=True)
class Collision:
    """One head-on collision from first touch: restitution, duration and the
    integral of sqrt(R* delta) dt over it (the tangential impulse factor)."""

    restitution: float
    duration: float
    sqrt_integral: float


def collision(law: str, k: float, gamma: float, r_eff: float, m_eff: float, v: float) -> Collision:
    """Integrate ``m delta'' = -F_n`` from delta = 0, delta' = v until separation.

    ``law = "paper"``: F_n = k delta^1.5 + gamma m delta' (eq:fnormal);
    ``law = "liggghts"``: F_n = k sqrt(R) delta^1.5 + gamma m sqrt(R delta) delta'
    (hertz/stiffness, k and gamma its property/global values). scipy DOP853.
    """
    # lazy: scipy.integrate +319 ms at import (bench_imports.py)
    from scipy.integrate import solve_ivp

    sq_r = math.sqrt(r_eff)
    stiff = k / m_eff if law == "paper" else k * sq_r / m_eff

    def rhs(_t, y):
        d = max(y[0], 0.0)
        damp = gamma if law == "paper" else gamma * sq_r * math.sqrt(d)
        return [y[1], -stiff * d**1.5 - damp * y[1], sq_r * math.sqrt(d)]

    def separated(_t, y):
        return y[0]

    separated.terminal, separated.direction = True, -1.0
    d_max = (5.0 * m_eff * v * v / (4.0 * (stiff * m_eff))) ** 0.4
    t_end = 60.0 * d_max / v
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        [0.0, v, 0.0],
        method="DOP853",
        rtol=1e-10,
        atol=[1e-16, 1e-12, 1e-20],
        events=separated,
    )
    if not len(sol.t_events[0]):
        return Collision(0.0, math.inf, float(sol.y[2, -1]))
    y = sol.y_events[0][0]
    return Collision(-y[1] / v, float(sol.t_events[0][0]), float(y[2]))


def solve_damping(k: float, gamma_paper: float, r_eff: float, m_eff: float, v_ref: float) -> float:
    """The hertz/stiffness gamma_n giving the paper's restitution at ``v_ref``."""
    # lazy: scipy.optimize +337 ms at import (bench_imports.py)
    from scipy.optimize import brentq

    if gamma_paper == 0:
        return 0.0
    target = collision("paper", k, gamma_paper, r_eff, m_eff, v_ref).restitution
    k_s = k / math.sqrt(r_eff)

    def miss(g: float) -> float:
        return collision("liggghts", k_s, g, r_eff, m_eff, v_ref).restitution - target

    lo, hi = 1e-6, 1.0
    while miss(hi) > 0:
        hi *= 10.0
    return float(brentq(miss, lo, hi, xtol=1e-12, rtol=1e-12))


@dataclass(frozen=True)
class LiggghtsPair:
    """hertz/stiffness values for one type pair, and where they are exact."""

    k_n: float
    k_t: float
    gamma_n: float
    gamma_t: float
    cof: float
    r_eff: float
    m_eff: float
    v_ref: float
    tangential: str  # "no_history" (mu = 0) or "history"

    def as_dict(self) -> dict:
        return asdict(self)


def map_contact(law: ContactLaw, r_eff: float, m_eff: float, v_ref: float) -> LiggghtsPair:
    """Map the paper's ``law`` (kn, kt, gamma_n, gamma_t, mu) at (r_eff, m_eff, v_ref)."""
    kn, mu = law.kn, law.mu
    k_n = kn / math.sqrt(r_eff)
    g_n = solve_damping(kn, law.gamma_n, r_eff, m_eff, v_ref)
    paper = collision("paper", kn, law.gamma_n, r_eff, m_eff, v_ref)
    lig = collision("liggghts", k_n, g_n, r_eff, m_eff, v_ref)
    # tangential impulse per unit v_t: paper gamma_t m t_c, LIGGGHTS gamma_t' m int(s dt)
    scale = paper.duration / lig.sqrt_integral
    if mu == 0:
        return LiggghtsPair(
            k_n, 0.0, g_n, law.gamma_t * scale, NO_CAP_COF, r_eff, m_eff, v_ref, "no_history"
        )
    return LiggghtsPair(
        k_n, law.kt * scale, g_n, law.gamma_t * scale, mu, r_eff, m_eff, v_ref, "history"
    )


def restitution_table(
    law: ContactLaw, mapped: LiggghtsPair, speeds: tuple[float, ...] = SPEED_RANGE
) -> list[dict]:
    """Per impact speed: the paper's and LIGGGHTS' restitution, their difference, the
    relative error of the energy loss 1 - e^2, and the tangential impulse ratio - 1."""
    rows = []
    for v in speeds:
        p = collision("paper", law.kn, law.gamma_n, mapped.r_eff, mapped.m_eff, v)
        g = collision("liggghts", mapped.k_n, mapped.gamma_n, mapped.r_eff, mapped.m_eff, v)
        loss_p, loss_g = 1.0 - p.restitution**2, 1.0 - g.restitution**2
        t_ratio = (
            mapped.gamma_t * g.sqrt_integral / (law.gamma_t * p.duration) - 1.0
            if law.gamma_t > 0
            else 0.0
        )
        rows.append(
            {
                "v": v,
                "e_paper": p.restitution,
                "e_liggghts": g.restitution,
                "de": g.restitution - p.restitution,
                "loss_error": loss_g / loss_p - 1.0 if loss_p > 0 else 0.0,
                "tangential_impulse_error": t_ratio,
            }
        )
    return rows


def type_radii(radius_mean: float, class_radii: tuple[float, ...] | None) -> np.ndarray:
    """Reference radius of every particle type: the classes' or the mean."""
    return np.asarray(class_radii if class_radii else (radius_mean,), dtype=float)
