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

In 3-d (a cylinder of diameter D, ``settled.csv`` with z, wall_fz and the pair stress)
the same balance with the cross-section's area over its perimeter, the hydraulic radius
R_h = A / P (W / 2 between two walls, D / 4 in a cylinder: :func:`hydraulic_radius`),
gives lambda = R_h / (K mu_w) = D / (4 K mu_w) and P_s = rho_b g D / (4 mu_w), rho_b the
bulk density (mass per volume); sigma_w is the inward radial wall force per wall area
pi D h of a depth bin. The settled state also holds each sphere's pair stress, so K is
measured directly as well: K = sigma_w / sigma_yy, sigma_yy the mean vertical stress of
the bin's spheres (minus their summed stress/atom over the bin's volume), and the
friction the wall mobilises, mu_mob = sum |F_y| / sum F_n of the wall forces.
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
    wall_stress: np.ndarray  # 2-d: dyn/cm per length of one wall; 3-d: dyn/cm^2
    rho_b: float  # g/cm^2 (2-d, mass per area) or g/cm^3 (3-d, mass per volume)
    width: float
    gravity: float
    dimension: int = 2
    vertical_stress: np.ndarray | None = None  # 3-d: sigma_yy per bin (dyn/cm^2)
    mu_mobilised: float | None = None  # 3-d: sum |F_y| / sum F_n over the wall contacts

    @property
    def hydraulic_radius(self) -> float:
        return hydraulic_radius(self.width, self.dimension)


def hydraulic_radius(width: float, dimension: int) -> float:
    """The cross-section's area over its walls' perimeter: W / 2 (2-d), D / 4 (cylinder)."""
    return width / (2.0 if dimension == 2 else 4.0)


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
    if "z" in data.dtype.names:
        return _pipe_profile(data, width, density, gravity, bin_height, mass)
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


def _pipe_profile(
    data: np.ndarray, width: float, density: float, gravity: float, bin_height: float, mass: str
) -> Profile:
    """The 3-d profile: the inward radial wall force per wall area pi D h of each depth
    bin, and the bin's mean vertical stress from its spheres' pair stress."""
    y, r = data["y"], data["radius"]
    m = particle_mass(r, density, mass)
    top = float(np.max(y + r))
    depth = top - y
    height = top - float(np.min(y - r))
    area = math.pi * width**2 / 4.0
    rho_b = float(np.sum(m)) / (area * height)
    nb = max(1, int(height // bin_height))
    edges = np.arange(nb + 1) * bin_height
    k = np.clip(np.digitize(depth, edges) - 1, 0, nb - 1)
    dx, dz = data["x"] - 0.5 * width, data["z"] - 0.5 * width
    rho = np.maximum(np.hypot(dx, dz), 1e-300)
    f_in = -(data["wall_fx"] * dx + data["wall_fz"] * dz) / rho  # the wall pushes inwards
    wall = np.bincount(k, f_in, nb) / (math.pi * width * bin_height)
    sigma_yy = -np.bincount(k, data["pair_stress_yy"], nb) / (area * bin_height)
    touching = f_in > 0
    mu_mob = float(np.sum(np.abs(data["wall_fy"][touching])) / np.sum(f_in[touching]))
    centres = 0.5 * (edges[1:] + edges[:-1])
    return Profile(centres, wall, rho_b, width, gravity, 3, sigma_yy, mu_mob)


def measured_k(profile: Profile, skip: int = 1) -> float | None:
    """K = sum sigma_w / sum sigma_yy over the depth bins below the first ``skip`` (the
    top's loose spheres carry almost no stress); None without the pair stress (2-d)."""
    if profile.vertical_stress is None:
        return None
    s_yy = float(np.sum(profile.vertical_stress[skip:]))
    return float(np.sum(profile.wall_stress[skip:])) / s_yy if s_yy > 0 else None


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
        "hydraulic_radius": profile.hydraulic_radius,
    }


def derived(fit: dict, mu_w: float, width: float, gravity: float) -> dict:
    """K from lambda, the mobilised friction from P_s (Janssen's relations above:
    K = R_h / (mu_w lambda), mu_eff = rho_b g R_h / P_s; R_h = W / 2 unless the fit
    says otherwise, D / 4 for a pipe)."""
    if fit.get("P_s") is None:
        return {}
    lam, p_s, rho_b = fit["lambda"], fit["P_s"], fit["rho_b"]
    r_h = fit.get("hydraulic_radius", width / 2.0)
    return {
        "K": r_h / (mu_w * lam),
        "mu_eff": rho_b * gravity * r_h / p_s if p_s > 0 else math.inf,
    }


def criterion(p_s: float, mu_w: float, rho_b: float, width: float, gravity: float) -> dict:
    """The paper's static-column criterion mu > rho g W / P_s with the measured P_s."""
    ratio = rho_b * gravity * width / p_s if p_s > 0 else math.inf
    return {
        "rho_g_W_over_P_s": ratio,
        "static_by_paper": mu_w > ratio,  # rho g W < mu P_s (one wall, as the paper writes)
        "static_two_walls": 2.0 * mu_w > ratio,  # both walls: rho g W < 2 mu P_s
    }
