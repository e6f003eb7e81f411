"""Janssen's law in a cylinder (granwaves.analysis.janssen, 3-d): the geometry factor
R_h = D / 4, the inward radial wall force, the measured K = sigma_w / sigma_yy and the
mobilised wall friction, on a synthetic column of known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granwaves.analysis.janssen import (
    derived,
    fit_janssen,
    hydraulic_radius,
    janssen_profile,
    measured_k,
)
from granwaves.engines.settle import SETTLED_3D_EXTRA

D, R, H = 1.2, 0.1, 6.0  # pipe diameter, sphere radius, column height (cm)


def _pipe_column(tmp_path, p_s=900.0, lam=1.2, k=0.6, mu_mob=0.4, noise=0.0, seed=0):
    """Spheres on rings at the wall and on the axis, layers 0.2 cm apart; the wall spheres
    of each 1 cm depth bin carry an inward radial force summing to sigma_w(z) pi D h, with
    sigma_w = p_s (1 - exp(-z / lam)), an upward friction mu_mob times it, and every
    sphere of the bin a pair stress summing to -sigma_w / k times the bin's volume."""
    rng = np.random.default_rng(seed)
    layers, ring = 30, 8
    phi = 2 * np.pi * (np.arange(ring) + 0.25) / ring
    rho = 0.5 * D - R
    xs = np.concatenate([0.5 * D + rho * np.cos(phi), [0.5 * D]])
    zs = np.concatenate([0.5 * D + rho * np.sin(phi), [0.5 * D]])
    per = len(xs)
    x, z = np.tile(xs, layers), np.tile(zs, layers)
    y = np.repeat(R + 0.2 * np.arange(layers), per)
    at_wall = np.tile(np.r_[np.ones(ring, bool), False], layers)
    depth = (y.max() + R) - y
    centre = np.floor(depth) + 0.5
    sigma = p_s * (1 - np.exp(-centre / lam))
    walls_per_bin, spheres_per_bin = 5 * ring, 5 * per  # 5 layers per 1 cm bin
    f_n = np.where(at_wall, sigma * math.pi * D / walls_per_bin, 0.0)
    f_n *= 1 + noise * rng.normal(size=len(y))
    ux, uz = (x - 0.5 * D) / rho, (z - 0.5 * D) / rho
    area = math.pi * D**2 / 4
    s_yy = -(sigma / k) * area / spheres_per_bin
    n = len(y)
    cols = {
        "x": x,
        "y": y,
        "z": z,
        "vx": np.zeros(n),
        "vy": np.zeros(n),
        "vz": np.zeros(n),
        "radius": np.full(n, R),
        "wall_fx": -f_n * np.where(at_wall, ux, 0.0),
        "wall_fy": mu_mob * f_n,
        "wall_fz": -f_n * np.where(at_wall, uz, 0.0),
    }
    for name in SETTLED_3D_EXTRA[1:]:
        cols[name] = s_yy if name.endswith("_yy") else np.zeros(n)
    path = tmp_path / "settled.csv"
    np.savetxt(
        path,
        np.column_stack(list(cols.values())),
        delimiter=",",
        header=",".join(cols),
        comments="",
    )
    return path, n


def test_hydraulic_radius_of_the_slab_and_the_cylinder():
    assert hydraulic_radius(1.0, 2) == 0.5  # lambda = W / (2 K mu)
    assert hydraulic_radius(1.2, 3) == pytest.approx(0.3)  # lambda = D / (4 K mu)


def test_the_pipe_profile_recovers_p_s_lambda_k_and_the_friction(tmp_path):
    path, n = _pipe_column(tmp_path)
    prof = janssen_profile(path, D, 2.5, 981.0, mass="sphere")
    assert prof.dimension == 3 and prof.depth[0] == pytest.approx(0.5)
    m = 4 / 3 * math.pi * R**3 * 2.5
    assert prof.rho_b == pytest.approx(n * m / (math.pi * D**2 / 4 * H), rel=1e-12)
    f = fit_janssen(prof)
    assert f["P_s"] == pytest.approx(900.0, rel=1e-6)
    assert f["lambda"] == pytest.approx(1.2, rel=1e-6)
    assert measured_k(prof) == pytest.approx(0.6, rel=1e-9)
    assert prof.mu_mobilised == pytest.approx(0.4, rel=1e-9)
    # Janssen in a cylinder: K = D / (4 mu lambda), mu_eff = rho_b g D / (4 P_s)
    d = derived(f, 0.5, D, 981.0)
    assert d["K"] == pytest.approx(D / (4 * 0.5 * 1.2), rel=1e-6)
    assert d["mu_eff"] == pytest.approx(f["rho_b"] * 981.0 * D / (4 * 900.0), rel=1e-6)


def test_a_planar_fit_of_the_pipe_would_be_off_by_the_geometry_factor(tmp_path):
    """Negative control: the 2-d relation K = W / (2 mu lambda) on the pipe's fit gives
    twice the cylinder's K, so the factor D / 4 is what the test above checks."""
    f = fit_janssen(janssen_profile(_pipe_column(tmp_path)[0], D, 2.5, 981.0, mass="sphere"))
    planar = D / (2 * 0.5 * f["lambda"])
    assert planar == pytest.approx(2 * derived(f, 0.5, D, 981.0)["K"], rel=1e-12)
    assert abs(planar - D / (4 * 0.5 * 1.2)) > 0.5


def test_fit_errors_cover_the_truth_on_noisy_pipe_columns(tmp_path):
    """20 % noise on each wall force, 30 columns: the fitted lambda is within 2 of its
    errors of the truth in most of them."""
    inside = 0
    for seed in range(30):
        path, _ = _pipe_column(tmp_path, noise=0.2, seed=seed)
        f = fit_janssen(janssen_profile(path, D, 2.5, 981.0, mass="sphere"))
        inside += abs(f["lambda"] - 1.2) < 2 * f["lambda_err"]
    assert inside >= 24
