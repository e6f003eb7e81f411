"""Janssen's law for a settled column: the wall normal stress against depth.

A column of grains on a floor between two walls (width W) whose friction mu_w is fully
mobilised carries, at depth z below its top, the vertical stress

    sigma_yy(z) = rho_b g W / (2 mu_w K) (1 - exp(-z / lambda)),   lambda = W / (2 mu_w K)

(vertical force balance of a slice, the wall normal stress sigma_w = K sigma_yy), so the
wall normal stress saturates at

    P_s = K sigma_yy(inf) = rho_b g W / (2 mu_w)                     (per wall)

with rho_b the column's mass per area. :func:`janssen_profile` measures sigma_w(z) from
the side walls' force on each disc of a settled column (``settled.csv`` of
:mod:`granwaves.engines.settle`: the sum of |F_x| of the discs of a depth bin over the two walls'
length 2 h); :func:`fit_janssen` fits ``P_s (1 - exp(-z / lambda))`` (least squares,
errors from the fit's covariance) and gives K = W / (2 mu_w lambda) and the mobilised
friction mu_eff = rho_b g W / (2 P_s). The paper's criterion (section "Waves with static
friction", eq. ``eq:vsteady``'s condition): a column stays static when rho g W < mu P_s;
:func:`criterion` evaluates it with the measured P_s (per wall, and for the two walls,
2 mu P_s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granwaves.geometry import particle_mass
from granwaves.model.schema import DEFAULT_MASS


@dataclass(frozen=True)
class Profile:
    depth: np.ndarray  # cm, bin centres below the column's top
    wall_stress: np.ndarray  # dyn/cm, wall normal force per length of one wall
    rho_b: float  # g/cm^2, the column's mass per area
    width: float
    gravity: float


def janssen_profile(
    csv: Path,
    width: float,
    density: float,
    gravity: float,
    bin_height: float = 1.0,
    mass: str = DEFAULT_MASS,
) -> Profile:
    """The wall normal stress profile of a settled column (``settled.csv``)."""

    data = np.genfromtxt(csv, delimiter=",", names=True)
    y, r, fx = data["y"], data["radius"], data["wall_fx"]
    m = particle_mass(r, density, mass)
    top = float(np.max(y + r))
    depth = top - y
    height = top - float(np.min(y - r))
    rho_b = float(np.sum(m)) / (width * height)
    nb = max(1, int(height // bin_height))
    edges = np.arange(nb + 1) * bin_height
    k = np.clip(np.digitize(depth, edges) - 1, 0, nb - 1)
    stress = np.bincount(k, np.abs(fx), nb) / (2.0 * bin_height)
    centres = 0.5 * (edges[1:] + edges[:-1])
    return Profile(centres, stress, rho_b, width, gravity)


def fit_janssen(profile: Profile) -> dict:
    """``sigma_w = P_s (1 - exp(-z / lambda))`` fitted; P_s, lambda with errors."""
    # lazy: scipy.optimize +326 ms at import (bench_imports.py)
    from scipy.optimize import curve_fit

    z, s = profile.depth, profile.wall_stress

    def model(z, p_s, lam):
        return p_s * (1.0 - np.exp(-z / lam))

    p0 = (float(np.max(s)) or 1.0, max(float(z[len(z) // 3]), 1e-3))
    try:
        (p_s, lam), cov = curve_fit(model, z, s, p0=p0, bounds=([0, 1e-4], [np.inf, 1e4]))
        err = np.sqrt(np.diag(cov))
    except (RuntimeError, ValueError):
        return {"P_s": None, "lambda": None, "note": "the fit did not converge"}
    resid = s - model(z, p_s, lam)
    return {
        "P_s": float(p_s),
        "P_s_err": float(err[0]),
        "lambda": float(lam),
        "lambda_err": float(err[1]),
        "rms_residual": float(np.sqrt(np.mean(resid**2))),
        "rho_b": profile.rho_b,
        "hydrostatic_at_bottom": profile.rho_b * profile.gravity * float(z[-1]),
    }


def derived(fit: dict, mu_w: float, width: float, gravity: float) -> dict:
    """K from lambda, the mobilised friction from P_s (Janssen's relations above)."""
    if fit.get("P_s") is None:
        return {}
    lam, p_s, rho_b = fit["lambda"], fit["P_s"], fit["rho_b"]
    return {
        "K": width / (2.0 * mu_w * lam),
        "mu_eff": rho_b * gravity * width / (2.0 * p_s) if p_s > 0 else math.inf,
    }


def criterion(p_s: float, mu_w: float, rho_b: float, width: float, gravity: float) -> dict:
    """The paper's static-column criterion mu > rho g W / P_s with the measured P_s."""
    ratio = rho_b * gravity * width / p_s if p_s > 0 else math.inf
    return {
        "rho_g_W_over_P_s": ratio,
        "static_by_paper": mu_w > ratio,  # rho g W < mu P_s (one wall, as the paper writes)
        "static_two_walls": 2.0 * mu_w > ratio,  # both walls: rho g W < 2 mu P_s
    }
