"""The normal submodel of the contact law (eq. ``eq:fnormal``): one class per law.

A :class:`NormalLaw` owns everything that depends on the elastic normal force
``F_e(delta)``: its ``pair_style granular`` word, how the paper's stiffness ``kn`` maps
onto LAMMPS's ``k_N`` at a reference radius (LAMMPS multiplies by ``R_eff**radius_power``),
the numpy engine's elastic force, the head-on collision ODE
``m_eff d'' = -F_e(d) - gamma_n m_eff d'`` with its contact time and largest overlap,
the overlap at which ``F_e`` carries a load (the overlap record inverts it), and its
LIGGGHTS model (None: LIGGGHTS refuses the law). The damping is always LAMMPS's
``damping mass_velocity``: ``-eta_n0 m_eff v_n`` with ``eta_n0 = gamma_n``.

* :class:`Hertz` (``contact.normal = "hertz"``, the paper's law):
  ``F_e = k_N sqrt(R_eff) delta**1.5`` (LAMMPS ``hertz``), ``k_N = kn / sqrt(R_ref)``.
* :class:`LinearSpringDashpot` (``contact.normal = "linear"``): ``F_e = k_N delta``
  (LAMMPS ``hooke``), ``k_N = kn`` at every radius; its collision is the damped
  harmonic oscillator, solved in closed form (:meth:`LinearSpringDashpot.collision`).

:data:`NORMAL_LAWS` maps the key's values to the classes; :func:`normal_law` looks one up;
:data:`DEFAULT_NORMAL` is the default (Hertz), written only here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

#: int_0^1 (1 - u**2.5)**-0.5 du = (2/5) B(2/5, 1/2): Hertz half-period integral.
_HERTZ_HALF_INTEGRAL = 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)


@dataclass(frozen=True)
class DampedContact:
    """One head-on contact of the normal law (eq. ``eq:fnormal``), from first touch.

    ``t_peak``: time to the deepest overlap; ``duration``: until the overlap returns to
    0 (inf if it never does: with strong damping the damping force turns attractive
    near the end and the discs stay stuck); ``restitution``: -v_out / v_in (0 if stuck).
    """

    t_peak: float
    duration: float
    restitution: float


class NormalLaw:
    """The elastic normal force ``F_e = k_N R_eff**radius_power delta**exponent``."""

    name: ClassVar[str]  # the value of contact.normal
    lammps_word: ClassVar[str]  # pair_style granular's normal model
    exponent: ClassVar[float]
    radius_power: ClassVar[float]
    liggghts_model: ClassVar[str | None] = None  # None: LIGGGHTS has no mapping
    kn_unit: ClassVar[str]
    elastic_formula: ClassVar[str]  # the deck's comments: F_e in LAMMPS's terms
    ov_inequality: ClassVar[str]  # flow.lmp's overlap bound for x = delta / s_i

    # ---- LAMMPS mapping --------------------------------------------------------------
    def k_N(self, kn: float, r_ref: float) -> float:
        """LAMMPS's ``k_N`` giving the paper's ``kn delta**exponent`` at ``R_eff = r_ref``."""
        raise NotImplementedError

    def k_N_formula(self, kn: str, r_ref: str) -> str:
        """The same as an equal-style expression of the deck's variables."""
        raise NotImplementedError

    def force_error(self, r_eff: float, r_ref: float) -> float:
        """Relative error of the mapped elastic force at ``r_eff`` (mapped at ``r_ref``)."""
        return (r_eff / r_ref) ** self.radius_power - 1.0

    def overlap_denominator(self, k_N: str, r_eff: str, s: str) -> str:
        """``k_N R_eff**p s**(exponent + 1)`` in deck syntax: flow.lmp's ``ov_w`` divides
        twice the pair virial's eigenvalue by it, so ``x**exponent (1 - x) <= ov_w``."""
        raise NotImplementedError

    # ---- numpy force --------------------------------------------------------------
    def elastic(self, k_N, r_eff, delta):
        """The elastic normal force (arrays), as LAMMPS evaluates it."""
        raise NotImplementedError

    def energy(self, k_N, r_eff, delta):
        """The elastic energy stored in the contacts (arrays)."""
        raise NotImplementedError

    def rest_overlap(self, k_N: float, r_eff: float, load: float) -> float:
        """The overlap at which ``F_e`` carries ``load``."""
        return (load / (k_N * r_eff**self.radius_power)) ** (1.0 / self.exponent)

    # ---- the collision -----------------------------------------------------------
    def contact_time(self, kn: float, m_eff: float, v_impact: float) -> float:
        """Duration of an undamped contact ``m_eff d'' = -kn d**exponent`` at speed v."""
        raise NotImplementedError

    def max_overlap(self, kn: float, m_eff: float, v_impact: float) -> float:
        """Largest overlap of an undamped contact at impact speed ``v_impact``."""
        raise NotImplementedError

    def collision_ode(
        self, stiff: float, gamma: float, v_impact: float, horizon: float, rtol: float, atol: float
    ):
        """The normal collision ODE of eq. ``eq:fnormal``, the one place it is written:
        ``d'' = -stiff d**exponent - gamma d'`` (``stiff = kn / m_eff``, or
        ``k_N R_eff**p / m_eff`` as LAMMPS maps it) from first touch (d = 0,
        d' = v_impact), scipy's DOP853 up to ``horizon``. Returns the solution; its events
        are the separation (d back to 0, terminal) and the deepest overlap (d' = 0)."""
        # lazy: scipy.integrate +368 ms at import (bench_imports.py)
        from scipy.integrate import solve_ivp

        e = self.exponent

        def rhs(_t, y):
            return [y[1], -stiff * max(y[0], 0.0) ** e - gamma * y[1]]

        def separated(_t, y):
            return y[0]

        def deepest(_t, y):
            return y[1]

        separated.terminal, separated.direction, deepest.direction = True, -1.0, -1.0
        return solve_ivp(
            rhs,
            (0.0, horizon),
            [0.0, v_impact],
            method="DOP853",
            rtol=rtol,
            atol=atol,
            events=(separated, deepest),
        )

    def collision(self, kn: float, gamma_n: float, m_eff: float, v_impact: float) -> DampedContact:
        """Integrate ``m_eff d'' = -kn d**exponent - gamma_n m_eff d'`` (DOP853, rtol 1e-10)."""
        if min(kn, m_eff, v_impact) <= 0 or gamma_n < 0:
            raise ValueError("kn, m_eff, v_impact must be positive and gamma_n >= 0")
        undamped = self.contact_time(kn, m_eff, v_impact)
        sol = self.collision_ode(kn / m_eff, gamma_n, v_impact, 50.0 * undamped, 1e-10, 1e-14)
        t_peak = float(sol.t_events[1][0])
        if len(sol.t_events[0]):
            return DampedContact(
                t_peak, float(sol.t_events[0][0]), -sol.y_events[0][0][1] / v_impact
            )
        return DampedContact(t_peak, math.inf, 0.0)


class Hertz(NormalLaw):
    """LAMMPS ``hertz``: ``F_e = k_N sqrt(R_eff) delta**1.5``; paper ``kn delta**1.5``."""

    name = "hertz"
    lammps_word = "hertz"
    exponent = 1.5
    radius_power = 0.5
    liggghts_model = "hertz/stiffness"
    kn_unit = "dyn/cm^1.5"
    elastic_formula = "k_N sqrt(R_eff) delta^1.5"
    ov_inequality = "x^1.5 (1 - x) <= ov_w_i = 2 lambda_i / (k_N,min sqrt(r_i r_min / s_i) s_i^2.5)"

    def k_N(self, kn: float, r_ref: float) -> float:
        return kn / math.sqrt(r_ref)

    def k_N_formula(self, kn: str, r_ref: str) -> str:
        return f"{kn}/sqrt({r_ref})"

    def force_error(self, r_eff: float, r_ref: float) -> float:
        return math.sqrt(r_eff / r_ref) - 1.0

    def overlap_denominator(self, k_N: str, r_eff: str, s: str) -> str:
        return f"{k_N}*sqrt({r_eff})*{s}^2.5"

    def elastic(self, k_N, r_eff, delta):
        # pair granular: a = sqrt(R_eff delta), Fne = k_N a delta
        return k_N * np.sqrt(delta * r_eff) * delta

    def energy(self, k_N, r_eff, delta):
        return 0.4 * k_N * np.sqrt(r_eff) * delta**2.5

    def rest_overlap(self, k_N: float, r_eff: float, load: float) -> float:
        return (load / (k_N * math.sqrt(r_eff))) ** (2.0 / 3.0)

    def contact_time(self, kn: float, m_eff: float, v_impact: float) -> float:
        """Energy conservation gives ``d_max = (5 m v**2 / (4 kn))**0.4`` and
        ``t_c = 2 (d_max / v) * int_0^1 (1 - u**2.5)**-0.5 du`` (= 2.9432 d_max / v)."""
        if kn <= 0 or m_eff <= 0 or v_impact <= 0:
            raise ValueError("kn, m_eff and v_impact must be positive")
        return 2.0 * _HERTZ_HALF_INTEGRAL * self.max_overlap(kn, m_eff, v_impact) / v_impact

    def max_overlap(self, kn: float, m_eff: float, v_impact: float) -> float:
        return (5.0 * m_eff * v_impact**2 / (4.0 * kn)) ** 0.4


class LinearSpringDashpot(NormalLaw):
    """LAMMPS ``hooke``: ``F_e = k_N delta`` with ``k_N = kn`` (no radius dependence).

    With ``damping mass_velocity`` a head-on contact is the damped oscillator
    ``d'' + gamma d' + w0**2 d = 0``, ``w0**2 = kn / m_eff``: underdamped
    (``w0 > gamma / 2``), ``d = (v / w) exp(-gamma t / 2) sin(w t)`` with
    ``w = sqrt(w0**2 - gamma**2 / 4)``, so the contact lasts ``pi / w``, the restitution
    is ``exp(-gamma pi / (2 w))`` and the deepest overlap is at ``atan2(2 w, gamma) / w``
    (LAMMPS does not clamp the attractive damping force at the end of the contact unless
    ``limit_damping`` is given, and granwaves does not give it). Overdamped, d never
    returns to 0: the discs stay stuck.
    """

    name = "linear"
    lammps_word = "hooke"
    exponent = 1.0
    radius_power = 0.0
    liggghts_model = None
    kn_unit = "dyn/cm"
    elastic_formula = "k_N delta"
    ov_inequality = "x (1 - x) <= ov_w_i = 2 lambda_i / (k_N,min s_i^2)"

    def k_N(self, kn: float, r_ref: float) -> float:
        return float(kn)

    def k_N_formula(self, kn: str, r_ref: str) -> str:
        return kn

    def overlap_denominator(self, k_N: str, r_eff: str, s: str) -> str:
        return f"{k_N}*{s}^2"

    def elastic(self, k_N, r_eff, delta):
        return k_N * delta

    def energy(self, k_N, r_eff, delta):
        return 0.5 * k_N * delta**2

    def contact_time(self, kn: float, m_eff: float, v_impact: float) -> float:
        if kn <= 0 or m_eff <= 0 or v_impact <= 0:
            raise ValueError("kn, m_eff and v_impact must be positive")
        return math.pi * math.sqrt(m_eff / kn)

    def max_overlap(self, kn: float, m_eff: float, v_impact: float) -> float:
        return v_impact * math.sqrt(m_eff / kn)

    def collision(self, kn: float, gamma_n: float, m_eff: float, v_impact: float) -> DampedContact:
        """The closed form (see the class docstring), no integration."""
        if min(kn, m_eff, v_impact) <= 0 or gamma_n < 0:
            raise ValueError("kn, m_eff, v_impact must be positive and gamma_n >= 0")
        w0sq, half = kn / m_eff, 0.5 * gamma_n
        if w0sq > half * half:
            w = math.sqrt(w0sq - half * half)
            return DampedContact(
                math.atan2(w, half) / w, math.pi / w, math.exp(-half * math.pi / w)
            )
        s = math.sqrt(half * half - w0sq)
        t_peak = 1.0 / half if s == 0 else math.log((half + s) / (half - s)) / (2.0 * s)
        return DampedContact(t_peak, math.inf, 0.0)


#: contact.normal -> its law
NORMAL_LAWS: dict[str, NormalLaw] = {law.name: law for law in (Hertz(), LinearSpringDashpot())}

#: the default of ``contact.normal`` and of every ``normal`` argument: the paper's law
DEFAULT_NORMAL: str = Hertz.name


def normal_law(name: str) -> NormalLaw:
    """The :class:`NormalLaw` of ``contact.normal = name`` (KeyError if unknown)."""
    return NORMAL_LAWS[name]
