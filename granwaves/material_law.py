"""The Hertz-Mindlin material law (``contact.model = "hertz_mindlin"``, issue 25 item 2).

A second contact law beside the paper's (eqs. ``eq:fnormal``, ``eq:fshear``:
:mod:`granwaves.contact`), the one 3-d DEM users expect: material constants in SI units
(the ``[material]`` section: Young's modulus E in Pa, Poisson ratio nu, coefficients of
restitution and friction, optional rolling resistance), rotation on. It is LAMMPS's

    hertz/material E e nu damping coeff_restitution
    tangential mindlin NULL x_gammat mu   [rolling sds k_roll gamma_roll mu_roll]

the same words in 2-d (discs) and 3-d (spheres). Walls are of the grains' material
(LAMMPS's wall fix mixes E, nu with themselves). With same-material bodies LAMMPS takes

* ``E* = E / (2 (1 - nu^2))``, ``G* = E / (4 (2 - nu) (1 + nu))``;
* normal ``F_e = (4/3) E* sqrt(R* delta) delta`` (Hertz; ``R*`` the effective radius,
  ``R* = r_i`` at a wall), i.e. the paper's Hertz form with ``k_N = 4/3 E*``;
* damping ``-eta_n v_n``, ``eta_n = b(e) sqrt(m* F_e / delta)``,
  ``b(e) = -sqrt(5) ln e / sqrt(pi^2 + ln^2 e)`` (``coeff_restitution``: the
  EDEM/LIGGGHTS form ``2 sqrt(5/6) beta sqrt(S_n m*)``, ``S_n = 2 E* sqrt(R* delta)``);
  the collision ODE then has the restitution e at every speed (solved to 1e-10 in
  :meth:`HertzMindlin.collision`). Tsuji's polynomial (``damping tsuji``) as the installed
  LAMMPS has it gives 0.928 for e = 0.9 (the ODE, and LAMMPS measured: 0.92838), with
  the sqrt(2) of later LAMMPS 0.90018 (:func:`tsuji_restitution`): granwaves uses
  coeff_restitution;
* tangential Mindlin spring ``k_t = 8 G* a`` (``a = sqrt(R* delta)``), capped with its
  damping at ``mu |F_n|``; tangential damping ``x_gammat eta_n`` with
  ``x_gammat = sqrt(4 G* / E*) = sqrt(2 (1 - nu) / (2 - nu))``: the Hertz-Mindlin of
  Tsuji et al. 1992 / EDEM / LIGGGHTS (``eta_t = 2 sqrt(5/6) beta sqrt(S_t m*)``,
  ``S_t = 8 G* a``), not LAMMPS's example value 1.0;
* rolling (``rolling_friction > 0``): LAMMPS ``sds``, a spring-dashpot-slider whose
  torque ``R* k_roll xi_r`` is capped at ``R* mu_roll |F_n|``: a sphere rolling on a
  wall then decelerates at ``mu_roll g / (1 + I / (m r^2))`` (:func:`rolling_deceleration`).

Units: the scenario's are cgs; :meth:`HertzMindlin.from_settings` converts SI once
(:data:`PA`, :data:`N_PER_M`, :data:`N_S_PER_M`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from granwaves.errors import InputError

#: int_0^1 (1 - u^2.5)^-1/2 du = (2/5) B(2/5, 1/2): the Hertz half-contact integral
HERTZ_HALF_INTEGRAL = 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)

#: contact.model: the paper's law (granwaves.contact) or the material law of this module
CONTACT_MODELS = ("paper", "hertz_mindlin")
MATERIAL_MODEL = "hertz_mindlin"

#: SI -> cgs, the one place: 1 Pa = 10 dyn/cm^2, 1 N/m = 1e3 dyn/cm, 1 N s/m = 1e3 g/s
PA = 10.0
N_PER_M = 1.0e3
N_S_PER_M = 1.0e3

#: moment of inertia over m r^2 of the two particle shapes (particles.mass)
INERTIA_FACTOR = {"sphere": 0.4, "disc": 0.5}

#: the Rayleigh time's wave-speed factor (0.1631 nu + 0.8766), Li et al. 2005
RAYLEIGH_A, RAYLEIGH_B = 0.1631, 0.8766


@dataclass(frozen=True)
class MaterialSettings:
    """``[material]``: the grains' (and walls') material in SI units."""

    youngs_modulus: float  # Pa
    poisson_ratio: float
    restitution: float  # particle-particle
    friction: float  # particle-particle sliding
    rolling_friction: float  # mu_roll particle-particle (0: no rolling resistance)
    rolling_stiffness: float  # N/m, sds spring
    rolling_damping: float  # N s/m, sds dashpot
    wall_restitution: float
    wall_friction: float
    wall_rolling_friction: float


def tsuji_damping(e: float, sqrt2: bool = False) -> float:
    """LAMMPS ``damping tsuji``'s prefactor of ``sqrt(m* F_e / delta)``: Tsuji et al. 1992's
    polynomial alpha(e), as the installed LAMMPS (the 2025 wheel, version 20250722) has
    it; LAMMPS after it multiplies alpha by sqrt(2) (``sqrt2=True``)."""
    a = 1.2728 - 4.2783 * e + 11.087 * e**2 - 22.348 * e**3 + 27.467 * e**4
    a += -18.022 * e**5 + 4.8218 * e**6
    return math.sqrt(2.0) * a if sqrt2 else a


def restitution_damping(e: float) -> float:
    """LAMMPS ``damping coeff_restitution``'s prefactor for a Hertz law (0 for e = 1)."""
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {e}")
    lg = math.log(e)
    return -math.sqrt(1.5) * 2.0 * math.sqrt(5.0 / 6.0) * lg / math.sqrt(math.pi**2 + lg * lg)


def hertz_restitution(damp: float) -> float:
    """Restitution of ``d'' = -d^1.5 - damp d^(1/4) d'`` (the damped Hertz ODE in its own
    units: it is independent of speed, mass and stiffness), DOP853 at rtol 1e-11."""
    return _damped_hertz(1.0, 1.0, damp, 1.0).restitution


def tsuji_restitution(e: float, sqrt2: bool = False) -> float:
    """The restitution ``damping tsuji`` gives when asked for ``e``."""
    return hertz_restitution(tsuji_damping(e, sqrt2))


@dataclass(frozen=True)
class Collision:
    """A head-on contact of the material law: times (s), restitution, deepest overlap (cm)."""

    t_peak: float
    duration: float
    restitution: float
    max_overlap: float


def _rhs(stiff: float, m_eff: float, damp: float):
    """``d'' = -(K / m) d^1.5 - damp sqrt(K sqrt(d) / m) d'``, K = (4/3) E* sqrt(R*)."""

    def rhs(_t, y):
        d = max(y[0], 0.0)
        return [
            y[1],
            -stiff / m_eff * d**1.5 - damp * math.sqrt(stiff * math.sqrt(d) / m_eff) * y[1],
        ]

    return rhs


def _damped_hertz(stiff: float, m_eff: float, damp: float, v: float) -> Collision:
    """The head-on contact ``m d'' = -K d^1.5 - damp sqrt(m K sqrt(d)) d'`` from first
    touch (d = 0, d' = v), DOP853 at rtol 1e-11, events at the deepest overlap and at
    separation (the damping force of LAMMPS is not clamped: never stuck for e > 0)."""
    # lazy: scipy.integrate +597 ms at import (bench_imports.py)
    from scipy.integrate import solve_ivp

    def separated(_t, y):
        return y[0]

    def deepest(_t, y):
        return y[1]

    separated.terminal, separated.direction, deepest.direction = True, -1.0, -1.0
    d_max = (5.0 * m_eff * v * v / (4.0 * stiff)) ** 0.4
    sol = solve_ivp(
        _rhs(stiff, m_eff, damp),
        (0.0, 50.0 * d_max / v),
        [0.0, v],
        method="DOP853",
        rtol=1e-11,
        atol=1e-14 * d_max,
        events=(separated, deepest),
    )
    t_peak, d_peak = float(sol.t_events[1][0]), float(sol.y_events[1][0][0])
    if not len(sol.t_events[0]):
        return Collision(t_peak, math.inf, 0.0, d_peak)
    t_end, v_end = float(sol.t_events[0][0]), float(sol.y_events[0][0][1])
    return Collision(t_peak, t_end, -v_end / v, d_peak)


@dataclass(frozen=True)
class HertzMindlin:
    """The material law in cgs (E in dyn/cm^2; see the module docstring)."""

    E: float
    nu: float
    restitution: float
    friction: float
    rolling_friction: float
    k_roll: float  # dyn/cm
    gamma_roll: float  # g/s
    wall_restitution: float
    wall_friction: float
    wall_rolling_friction: float

    @classmethod
    def from_settings(cls, s: MaterialSettings) -> HertzMindlin:
        """``[material]`` (SI) -> cgs: the one conversion."""
        return cls(
            E=s.youngs_modulus * PA,
            nu=s.poisson_ratio,
            restitution=s.restitution,
            friction=s.friction,
            rolling_friction=s.rolling_friction,
            k_roll=s.rolling_stiffness * N_PER_M,
            gamma_roll=s.rolling_damping * N_S_PER_M,
            wall_restitution=s.wall_restitution,
            wall_friction=s.wall_friction,
            wall_rolling_friction=s.wall_rolling_friction,
        )

    # ---- moduli ------------------------------------------------------------------
    @property
    def effective_modulus(self) -> float:
        """``E* = E / (2 (1 - nu^2))`` (two bodies of this material, as LAMMPS mixes them)."""
        return self.E / (2.0 * (1.0 - self.nu**2))

    @property
    def effective_shear_modulus(self) -> float:
        """``G* = E / (4 (2 - nu) (1 + nu))`` (LAMMPS's mix_stiffnessG of equal bodies)."""
        return self.E / (4.0 * (2.0 - self.nu) * (1.0 + self.nu))

    @property
    def k_N(self) -> float:
        """``4/3 E*``: the Hertz ``k_N`` of ``F_e = k_N sqrt(R* delta) delta``."""
        return 4.0 / 3.0 * self.effective_modulus

    @property
    def x_gammat(self) -> float:
        """``eta_t / eta_n = sqrt(4 G* / E*) = sqrt(2 (1 - nu) / (2 - nu))``."""
        return math.sqrt(4.0 * self.effective_shear_modulus / self.effective_modulus)

    def side(self, wall: bool) -> tuple[float, float, float]:
        """(restitution, friction, rolling friction) of a pair or a wall contact."""
        if wall:
            return self.wall_restitution, self.wall_friction, self.wall_rolling_friction
        return self.restitution, self.friction, self.rolling_friction

    # ---- LAMMPS ------------------------------------------------------------------
    def lammps_args(self, wall: bool = False) -> str:
        """The model words after ``pair_coeff a b`` (or ``fix wall/gran ... granular``)."""
        e, mu, mu_r = self.side(wall)
        n = _num
        words = (
            f"hertz/material {n(self.E)} {n(e)} {n(self.nu)} damping coeff_restitution "
            f"tangential mindlin NULL {n(self.x_gammat)} {n(mu)}"
        )
        if mu_r > 0:
            words += f" rolling sds {n(self.k_roll)} {n(self.gamma_roll)} {n(mu_r)}"
        return words

    # ---- the head-on collision -----------------------------------------------------
    def max_overlap(self, m_eff: float, r_eff: float, v: float) -> float:
        """Undamped ``delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)``."""
        return (15.0 * m_eff * v * v / (16.0 * self.effective_modulus * math.sqrt(r_eff))) ** 0.4

    def contact_time(self, m_eff: float, r_eff: float, v: float) -> float:
        """Undamped Hertz contact time ``2.868 (m*^2 / (R* E*^2 v))^(1/5)``
        (= 2 * 1.4716 delta_max / v)."""
        return 2.0 * HERTZ_HALF_INTEGRAL * self.max_overlap(m_eff, r_eff, v) / v

    def collision(self, m_eff: float, r_eff: float, v: float, wall: bool = False) -> Collision:
        """The damped head-on contact (normal force and coeff_restitution damping only)."""
        e = self.side(wall)[0]
        return _damped_hertz(self.k_N * math.sqrt(r_eff), m_eff, restitution_damping(e), v)

    def contact_timescale(self, m_eff: float, r_eff: float, v: float) -> float:
        """The time a step must resolve: the undamped contact time (damping only shortens
        the approach; ``run.dt_from_contact`` divides it by ``run.steps_per_contact``)."""
        return self.contact_time(m_eff, r_eff, v)

    def rayleigh_time(self, radius: float, volume_density: float) -> float:
        """``pi r sqrt(rho / G) / (0.1631 nu + 0.8766)``, G = E / (2 (1 + nu)): the time
        a Rayleigh wave crosses a grain (what EDEM-style time steps are a fraction of)."""
        g = self.E / (2.0 * (1.0 + self.nu))
        return (
            math.pi * radius * math.sqrt(volume_density / g) / (RAYLEIGH_A * self.nu + RAYLEIGH_B)
        )

    def facts(self, mass: float, radius: float, v: float) -> dict:
        """The manifest's ``material_law``: cgs moduli, the deck's words and the undamped
        contact times and overlaps of a mean pair and a mean grain at a wall at ``v``."""
        pair, wall = (mass / 2.0, radius / 2.0), (mass, radius)
        return {
            "model": MATERIAL_MODEL,
            "E_dyn_per_cm2": self.E,
            "E_star": self.effective_modulus,
            "G_star": self.effective_shear_modulus,
            "x_gammat": self.x_gammat,
            "lammps_pair": self.lammps_args(wall=False),
            "lammps_wall": self.lammps_args(wall=True),
            "impact_speed": v,
            "contact_time": {
                "pair": self.contact_time(*pair, v),
                "wall": self.contact_time(*wall, v),
            },
            "max_overlap": {"pair": self.max_overlap(*pair, v), "wall": self.max_overlap(*wall, v)},
        }

    def equivalent_kn(self, r_ref: float) -> float:
        """The paper's ``kn`` (``F = kn delta^1.5``) the law has at effective radius r_ref."""
        return self.k_N * math.sqrt(r_ref)


def _num(x: float) -> str:
    """Shortest text that reads back as the same double (as the deck writes numbers)."""
    return repr(float(x))


def rolling_deceleration(mu_roll: float, gravity: float, mass: str) -> float:
    """Deceleration of a particle rolling without slipping on a flat wall under the sds
    torque at its cap ``mu_roll m g r``: ``mu_roll g / (1 + I / (m r^2))`` (sphere 5/7,
    disc 2/3 of ``mu_roll g``)."""
    return mu_roll * gravity / (1.0 + INERTIA_FACTOR[mass])


def rolling_speed(v0: float, mass: str) -> float:
    """Speed at which a particle launched sliding with ``v0`` and no spin starts rolling:
    ``v0 / (1 + I / (m r^2))`` (sphere 5/7 v0, disc 2/3 v0)."""
    return v0 / (1.0 + INERTIA_FACTOR[mass])


def slip_time(v0: float, mu: float, gravity: float, mass: str, mu_roll: float = 0.0) -> float:
    """Duration of the sliding phase of a particle launched at ``v0`` without spin on a wall
    that presses it with m g: ``v0 - mu g t = (mu - mu_roll) g t / k`` (k = I / (m r^2);
    the sds torque at its cap from the start): ``t = v0 / (g (mu + (mu - mu_roll) / k))``
    (mu_roll = 0: sphere 2 v0 / (7 mu g), disc v0 / (3 mu g))."""
    k = INERTIA_FACTOR[mass]
    return v0 / (gravity * (mu + (mu - mu_roll) / k))


def check_material(model) -> None:
    """InputError naming the ``[material]`` key whose value is impossible, or the key the
    material law cannot go with (``model``: the scenario's
    :class:`granwaves.model.ScenarioModel`)."""
    m = model.material
    if model.contact.model == MATERIAL_MODEL:
        if model.run.radius_classes != 0:
            raise InputError(
                "run.radius_classes must be 0 with contact.model = 'hertz_mindlin': "
                "hertz/material is exact at every radius (no classes to map)"
            )
        if model.particles.init == "settled":
            raise InputError(
                "particles.init = 'settled' is not available with contact.model = "
                "'hertz_mindlin' (the settling stage's floor speaks the paper's law); use "
                "'spaced', 'lattice' or 'file'"
            )
    if m.youngs_modulus <= 0:
        raise InputError(f"material.youngs_modulus must be positive (Pa), got {m.youngs_modulus}")
    if not -1.0 < m.poisson_ratio < 0.5:
        raise InputError(f"material.poisson_ratio must be in (-1, 0.5), got {m.poisson_ratio}")
    for key in ("restitution", "wall_restitution"):
        if not 0.0 < getattr(m, key) <= 1.0:
            raise InputError(f"material.{key} must be in (0, 1], got {getattr(m, key)}")
    for key in (
        "friction",
        "wall_friction",
        "rolling_friction",
        "wall_rolling_friction",
        "rolling_stiffness",
        "rolling_damping",
    ):
        if getattr(m, key) < 0:
            raise InputError(f"material.{key} must not be negative, got {getattr(m, key)}")
