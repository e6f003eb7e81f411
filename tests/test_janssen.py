"""Janssen's law fitted to a column of known wall stress (granwaves.analysis.janssen)."""

from __future__ import annotations

import numpy as np
import pytest

from granwaves.analysis.janssen import criterion, derived, fit_janssen, janssen_profile


def _column(tmp_path, p_s=400.0, lam=1.5, noise=0.0, seed=0):
    """Discs on rows 0.2 cm apart (5 a row, W = 1, 10 cm high); the wall discs of each row
    carry |F_x| so that each 1 cm bin has wall stress p_s (1 - exp(-z / lam))."""
    rng = np.random.default_rng(seed)
    r = 0.1
    rows = 50
    y = np.repeat(0.1 + 0.2 * np.arange(rows), 5)
    x = np.tile(0.1 + 0.2 * np.arange(5), rows)
    top = y.max() + r
    z = top - y
    fx = np.zeros_like(y)
    wall = (x < 0.15) | (x > 0.85)
    # per bin of height h = 1: sum |F_x| = 2 h sigma(z_bin); 10 wall discs per bin
    zc = np.floor(z) + 0.5
    target = p_s * (1 - np.exp(-zc / lam)) * (1 + noise * rng.normal(size=len(y)))
    fx[wall] = (2.0 * target / 10.0)[wall] * np.where(x[wall] < 0.5, 1, -1)
    path = tmp_path / "settled.csv"
    rows_out = np.column_stack([x, y, 0 * x, 0 * x, np.full_like(x, r), fx, 0 * x])
    np.savetxt(
        path, rows_out, delimiter=",", header="x,y,vx,vy,radius,wall_fx,wall_fy", comments=""
    )
    return path


def test_fit_recovers_the_saturation_and_the_length(tmp_path):
    prof = janssen_profile(_column(tmp_path), 1.0, 1.0, 981.0)
    assert prof.depth[0] == pytest.approx(0.5)
    f = fit_janssen(prof)
    assert f["P_s"] == pytest.approx(400.0, rel=1e-6)
    assert f["lambda"] == pytest.approx(1.5, rel=1e-6)
    # Janssen: K = W / (2 mu lambda); mu_eff = rho_b g W / (2 P_s)
    d = derived(f, 1.2, 1.0, 981.0)
    assert d["K"] == pytest.approx(1.0 / (2 * 1.2 * 1.5))
    assert d["mu_eff"] == pytest.approx(f["rho_b"] * 981.0 / 800.0)
    c = criterion(f["P_s"], 1.2, f["rho_b"], 1.0, 981.0)
    assert c["rho_g_W_over_P_s"] == pytest.approx(f["rho_b"] * 981.0 / 400.0)
    assert c["static_by_paper"] == (1.2 > c["rho_g_W_over_P_s"])


def test_fit_errors_cover_the_truth_on_noisy_columns(tmp_path):
    """Noisy wall forces (20 % per disc), 30 columns: the fitted P_s is within 2 of its
    errors of the truth in most of them (the fit's covariance is an honest error)."""
    inside = 0
    for seed in range(30):
        f = fit_janssen(janssen_profile(_column(tmp_path, noise=0.2, seed=seed), 1.0, 1.0, 981.0))
        inside += abs(f["P_s"] - 400.0) < 2 * f["P_s_err"]
    assert inside >= 24
