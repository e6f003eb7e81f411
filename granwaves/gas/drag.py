"""Interphase drag laws of the 1-D gas (docs/gas.md, "Drag laws"), cgs units.

Every law gives each grain's drag coefficient ``c`` (g/s): the gas pulls grain i with
``c_i (u_g - v_i)``. A law is a function of the cell's solid fraction ``phi``, the cell's
interstitial slip speed ``|u_g - u_p|`` (cm/s), the grain's diameter ``d`` and volume ``V``
and the gas's viscosity ``mu`` and density ``rho``.

A bed law is written as the pressure gradient ``G(U_s)`` a fixed bed of solid fraction
``phi`` needs to pass the superficial flux ``U_s = (1 - phi) |u_g - u_p|``
(Darcy, Kozeny-Carman, Ergun); the momentum balance of the gas (:mod:`granwaves.gas.column`)
then gives ``beta = (1 - phi)^2 G / U_s`` per unit volume and ``c_i = beta V_i / phi``.

* 2-d (discs as parallel cylinders of unit length in cross flow):
  ``happel``: Happel's (1959) cell model, ``K = a^2 / (8 phi) [-ln phi - (1 - phi^2) /
  (1 + phi^2)]``; ``gebart``: Gebart's (1992) hexagonal array, ``K = 16 / (9 pi sqrt 6)
  (sqrt(phi_max / phi) - 1)^{5/2} a^2``, ``phi_max = pi / (2 sqrt 3)``. Both with the
  Forchheimer term of Ergun's form ``1.75 rho phi U_s^2 / ((1 - phi)^3 d)`` (inertia;
  borrowed from spheres, not measured for cylinder arrays) at phi >= 0.2; below, the
  isolated cylinder's drag (Sucker & Brauer 1975, ``C_D = 1.18 + 6.8 Re^-0.89 + 1.96
  Re^-0.5 - 0.0004 Re / (1 + 3.64e-7 Re^2)``, 1e-4 < Re < 2e5) times ``(1 - phi)^-2.65``
  (Wen & Yu's voidage function, borrowed from spheres) or Darcy's term where larger.
* 3-d spheres: ``ergun``: Ergun (1952), ``G = 150 mu phi^2 U_s / ((1-phi)^3 d^2) + 1.75 rho
  phi U_s^2 / ((1-phi)^3 d)`` at phi >= 0.2, Wen & Yu (1966) below (Schiller & Naumann's
  isolated sphere times ``(1 - phi)^-2.65``): Gidaspow's (1994) join;
  ``di_felice``: Di Felice (1994), ``F = C_D(Re) rho pi d^2 / 8 (1-phi)^2 |u| u
  (1-phi)^-chi``, ``C_D = (0.63 + 4.8 / sqrt Re)^2``, ``Re = rho d (1-phi) |u| / mu``,
  ``chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: the densest solid fraction a bed law accepts (the hexagonal packing of discs is 0.9069)
PHI_CAP = 0.88
#: slip speeds below this (cm/s) are taken at it (the laws' Re -> 0 limits are finite in c)
SLIP_FLOOR = 1.0e-12
#: Gebart's hexagonal close packing of cylinders
GEBART_PHI_MAX = math.pi / (2.0 * math.sqrt(3.0))
#: the solid fraction from which a bed law applies (Gidaspow's switch, 1 - 0.8), and Wen
#: & Yu's voidage exponent below it
DENSE_PHI, WEN_YU = 0.2, 2.65
#: Ergun's viscous and inertial constants
ERGUN_VISCOUS, ERGUN_INERTIAL = 150.0, 1.75


def _clip(phi: np.ndarray) -> np.ndarray:
    return np.minimum(np.maximum(np.asarray(phi, dtype=float), 1.0e-9), PHI_CAP)


def reynolds(rho: float, speed: np.ndarray, d: np.ndarray, mu: float) -> np.ndarray:
    """Grain Reynolds number ``rho |u| d / mu``."""
    return rho * np.abs(speed) * d / mu


# ---- isolated grains -------------------------------------------------------------
def sucker_brauer_cd(re: np.ndarray) -> np.ndarray:
    """Drag coefficient of an isolated cylinder in cross flow (Sucker & Brauer 1975):
    force per length ``C_D rho u^2 d / 2``."""
    re = np.maximum(np.asarray(re, dtype=float), 1.0e-12)
    return 1.18 + 6.8 * re**-0.89 + 1.96 * re**-0.5 - 4.0e-4 * re / (1.0 + 3.64e-7 * re**2)


def lamb_drag_per_length(mu: float, rho: float, u: float, d: float) -> float:
    """Lamb's (1911) Oseen drag per length of a cylinder at Re << 1:
    ``4 pi mu u / (1/2 - gamma - ln(Re / 8))`` (the 2-d Stokes law; its reference)."""
    re = rho * u * d / mu
    return 4.0 * math.pi * mu * u / (0.5 - 0.5772156649 - math.log(re / 8.0))


def schiller_naumann_cd(re: np.ndarray) -> np.ndarray:
    """Isolated sphere: ``24 / Re (1 + 0.15 Re^0.687)`` below Re = 1000, 0.44 above."""
    re = np.maximum(np.asarray(re, dtype=float), 1.0e-12)
    return np.where(re < 1000.0, 24.0 / re * (1.0 + 0.15 * re**0.687), 0.44)


def isolated_cylinder(slip, d, mu, rho) -> np.ndarray:
    """``c`` of an isolated cylinder of unit length: ``C_D rho |u| d / 2``."""
    return 0.5 * mu * reynolds(rho, slip, d, mu) * sucker_brauer_cd(reynolds(rho, slip, d, mu))


def isolated_sphere(slip, d, mu, rho) -> np.ndarray:
    """``c`` of an isolated sphere: ``C_D rho |u| pi d^2 / 8`` (3 pi mu d at Re -> 0)."""
    re = reynolds(rho, slip, d, mu)
    return math.pi / 8.0 * mu * d * re * schiller_naumann_cd(re)


# ---- beds ------------------------------------------------------------------------
def happel_permeability(phi: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Happel's cell model, flow across parallel cylinders of radius ``a`` (cm^2)."""
    phi = _clip(phi)
    return a**2 / (8.0 * phi) * (-np.log(phi) - (1.0 - phi**2) / (1.0 + phi**2))


def gebart_permeability(phi: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Gebart's hexagonal array, flow across the cylinders (cm^2); 0 at phi_max."""
    phi = np.minimum(_clip(phi), GEBART_PHI_MAX * (1.0 - 1e-9))
    c1 = 16.0 / (9.0 * math.pi * math.sqrt(6.0))
    return c1 * (np.sqrt(GEBART_PHI_MAX / phi) - 1.0) ** 2.5 * a**2


def forchheimer_gradient(phi, us, d, rho) -> np.ndarray:
    """Ergun's inertial term ``1.75 rho phi U_s^2 / ((1 - phi)^3 d)`` (dyn/cm^3)."""
    phi = _clip(phi)
    return ERGUN_INERTIAL * rho * phi * us**2 / ((1.0 - phi) ** 3 * d)


def ergun_gradient(phi, us, d, mu, rho) -> np.ndarray:
    """Ergun's pressure gradient across a fixed bed of spheres at superficial flux ``us``."""
    phi = _clip(phi)
    viscous = ERGUN_VISCOUS * mu * phi**2 * us / ((1.0 - phi) ** 3 * d**2)
    return viscous + forchheimer_gradient(phi, us, d, rho)


def kozeny_carman_gradient(phi, us, d, mu) -> np.ndarray:
    """Kozeny-Carman (constant 180): ``180 mu phi^2 U_s / ((1 - phi)^3 d^2)``."""
    phi = _clip(phi)
    return 180.0 * mu * phi**2 * us / ((1.0 - phi) ** 3 * d**2)


def cylinder_bed_gradient(permeability: Callable) -> Callable:
    """A 2-d bed law: Darcy with ``permeability(phi, a)`` plus the Forchheimer term."""

    def gradient(phi, us, d, mu, rho):
        return mu * us / permeability(phi, 0.5 * d) + forchheimer_gradient(phi, us, d, rho)

    return gradient


def darcy_gradient(permeability: Callable) -> Callable:
    """Darcy's viscous term alone, ``mu U_s / K``."""

    def gradient(phi, us, d, mu):
        return mu * us / permeability(phi, 0.5 * d)

    return gradient


def ergun_viscous(phi, us, d, mu) -> np.ndarray:
    """Ergun's viscous term ``150 mu phi^2 U_s / ((1-phi)^3 d^2)``."""
    phi = _clip(phi)
    return ERGUN_VISCOUS * mu * phi**2 * us / ((1.0 - phi) ** 3 * d**2)


class BedLaw:
    """``c`` of a bed law, ``beta V / phi``, as Gidaspow (1994) joins Ergun to Wen & Yu: at
    ``phi >= DENSE_PHI`` the bed law, viscous (``viscous``, linear in U_s) and inertial
    (Ergun's 1.75 term); below, the isolated grain's drag times ``(1 - phi)^-2.65`` (Wen &
    Yu), or the bed's viscous term where it is larger (a cylinder array screens Stokes's
    paradox at Re -> 0). Dense: ``c = A + B |slip|`` with ``A = (1-phi)^2 V G_visc(1) /
    phi`` and ``B = 1.75 rho V / d``; :meth:`prepare` computes what does not depend on the
    slip once per evaluation of the gas."""

    def __init__(self, viscous: Callable, isolated: Callable) -> None:
        self.viscous, self.isolated = viscous, isolated

    def prepare(self, phi, d, volume, mu, rho) -> Callable:
        """``c(slip)`` for grains of fixed ``phi``, ``d``, ``volume`` (arrays)."""
        phi = _clip(phi)
        eps = 1.0 - phi
        a = self.viscous(phi, 1.0, d, mu) * eps**2 * volume / phi
        b = ERGUN_INERTIAL * rho * volume / d
        dense = phi >= DENSE_PHI
        dilute = ~dense
        voidage = eps[dilute] ** -WEN_YU
        d_dilute, a_dilute = d[dilute], a[dilute]
        isolated = self.isolated

        def c(slip) -> np.ndarray:
            slip = np.maximum(np.abs(slip), SLIP_FLOOR)
            out = a + b * slip
            if len(voidage):
                iso = isolated(slip[dilute], d_dilute, mu, rho) * voidage
                out[dilute] = np.maximum(iso, a_dilute)
            return out

        return c

    def __call__(self, phi, slip, d, volume, mu, rho) -> np.ndarray:
        phi, slip = np.atleast_1d(phi), np.atleast_1d(slip)
        d, volume = np.broadcast_to(d, phi.shape), np.broadcast_to(volume, phi.shape)
        return self.prepare(phi, np.asarray(d, float), np.asarray(volume, float), mu, rho)(slip)


class FreeLaw:
    """A law with nothing to prepare (Di Felice's): ``prepare`` binds its arguments."""

    def __init__(self, law: Callable) -> None:
        self.law = law

    def prepare(self, phi, d, volume, mu, rho) -> Callable:
        return lambda slip: self.law(phi, slip, d, volume, mu, rho)

    def __call__(self, phi, slip, d, volume, mu, rho) -> np.ndarray:
        return self.law(phi, slip, d, volume, mu, rho)


def di_felice(phi, slip, d, volume, mu, rho) -> np.ndarray:
    """Di Felice's (1994) voidage function on the isolated sphere's drag (``c``, g/s)."""
    eps = 1.0 - _clip(phi)
    slip = np.maximum(np.abs(slip), SLIP_FLOOR)
    re = np.maximum(rho * d * eps * slip / mu, 1.0e-12)
    cd = (0.63 + 4.8 / np.sqrt(re)) ** 2
    chi = 3.7 - 0.65 * np.exp(-((1.5 - np.log10(re)) ** 2) / 2.0)
    return cd * rho * math.pi * d**2 / 8.0 * eps**2 * slip * eps ** (-chi)


#: gas.drag -> (law c(phi, slip, d, V, mu, rho), the dimension it is written for)
DRAG_LAWS: dict[str, tuple[BedLaw | FreeLaw, int]] = {
    "happel": (BedLaw(darcy_gradient(happel_permeability), isolated_cylinder), 2),
    "gebart": (BedLaw(darcy_gradient(gebart_permeability), isolated_cylinder), 2),
    "ergun": (BedLaw(ergun_viscous, isolated_sphere), 3),
    "di_felice": (FreeLaw(di_felice), 3),
}

#: the bed laws' pressure gradient G(phi, U_s, d, mu, rho) (the fixed-bed reference)
BED_GRADIENTS: dict[str, Callable] = {
    "happel": cylinder_bed_gradient(happel_permeability),
    "gebart": cylinder_bed_gradient(gebart_permeability),
    "ergun": ergun_gradient,
}
