"""Independent references for validating the DEM: the contact ODE and Coulomb's limit by hand.

* :func:`normal_collision` integrates the two-body normal contact of eq. ``eq:fnormal`` as
  LAMMPS maps it (``hertz`` + ``damping mass_velocity``),
  ``m_eff d'' = -k_N sqrt(R_eff) d**1.5 - eta_n0 m_eff d'``, from first touch
  (``d = 0, d' = v``) to separation (``d = 0`` again) with ``scipy.integrate.solve_ivp``
  at tight tolerances (:func:`granwaves.contact.hertz_collision_ode`, the one ODE):
  coefficient of restitution ``e = -d'(t_c) / v`` and contact time ``t_c``. A pair has
  ``R_eff = r_i r_j / (r_i + r_j)``, ``m_eff = m_i m_j / (m_i + m_j)``;
  a flat rigid wall ``R_eff = r_i``, ``m_eff = m_i``.
* :func:`hertz_rest_overlap`, :func:`coulomb_limit`, :func:`sticking_displacement`,
  :func:`sliding_acceleration`: a disc pressed on a wall by a load and pushed along it
  (eq. ``eq:fshear`` with mu > 0): below ``mu |F_n|`` it sticks, the spring stretching
  to ``F / k_t``; above, the wall's tangential force is ``mu |F_n|`` and the disc
  accelerates at ``(F - mu |F_n|) / m``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from granwaves.contact import hertz_collision_ode


@dataclass(frozen=True)
class CollisionResult:
    """Outcome of one normal contact: restitution, duration, deepest overlap."""

    restitution: float
    contact_time: float
    max_overlap: float


def pair_effective(r_i: float, r_j: float, m_i: float, m_j: float) -> tuple[float, float]:
    """(R_eff, m_eff) of a pair, as ``GranularModel::check_contact`` / ``PairGranular``."""
    return r_i * r_j / (r_i + r_j), m_i * m_j / (m_i + m_j)


def normal_collision(
    k_N: float,
    eta_n0: float,
    r_eff: float,
    m_eff: float,
    v_impact: float,
    rtol: float = 1e-12,
) -> CollisionResult:
    """Integrate ``m_eff d'' = -k_N sqrt(R_eff) d**1.5 - eta_n0 m_eff d'`` through one contact.

    Starts at first touch (d = 0, d' = v_impact) and stops when d returns to 0;
    raises ``RuntimeError`` if the discs never separate (an overdamped contact).
    """
    if min(k_N, r_eff, m_eff, v_impact) <= 0 or eta_n0 < 0:
        raise ValueError("k_N, r_eff, m_eff, v_impact must be positive and eta_n0 >= 0")
    stiff = k_N * math.sqrt(r_eff) / m_eff
    # the undamped contact lasts 2.94 d_max / v (d_max from energy balance): horizon
    d_max0 = (1.25 * v_impact**2 / stiff) ** 0.4
    horizon = 100.0 * d_max0 / v_impact
    sol = hertz_collision_ode(stiff, eta_n0, v_impact, horizon, rtol, 1e-3 * rtol * d_max0)
    if sol.status != 1 or len(sol.t_events[0]) == 0:
        raise RuntimeError("the contact did not end: overdamped collision")
    t_c = float(sol.t_events[0][0])
    v_out = float(sol.y_events[0][0][1])
    return CollisionResult(-v_out / v_impact, t_c, float(sol.y_events[1][0][0]))


def hertz_rest_overlap(k_N: float, r_eff: float, load: float) -> float:
    """Overlap at which the Hertz force carries ``load``: k_N sqrt(R_eff) d**1.5 = load."""
    return (load / (k_N * math.sqrt(r_eff))) ** (2.0 / 3.0)


def coulomb_limit(mu: float, normal_force: float) -> float:
    """Largest tangential force a contact sustains: ``mu |F_n|`` (eq. ``eq:fshear``)."""
    return mu * abs(normal_force)


def sticks(push: float, mu: float, normal_force: float) -> bool:
    """Whether a steady tangential push is held by static friction."""
    return abs(push) < coulomb_limit(mu, normal_force)


def sticking_displacement(push: float, k_t: float) -> float:
    """Settled tangential spring displacement of a sticking contact: ``F / k_t``."""
    return push / k_t


def sliding_acceleration(push: float, mu: float, normal_force: float, mass: float) -> float:
    """Acceleration of a disc sliding under a push: ``(F - mu |F_n|) / m`` (F > mu |F_n|)."""
    return (push - coulomb_limit(mu, normal_force)) / mass
