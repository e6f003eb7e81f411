"""Long-lived states (granwaves.analysis.longrun): change points of the mean flow.

A telegraph signal (the mean flow switching between two states) under AR(1) noise of
the simulations' correlation time must give its switches back; the same noise without
switches must give none in at least 18 of 20 realisations (the test of "converges").
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from granwaves.analysis.longrun import LongPoint, LongRun, area_fraction, change_points


def ar1(n: int, tau: float, sigma: float, rng) -> np.ndarray:
    rho = np.exp(-1.0 / tau)
    return lfilter([sigma * np.sqrt(1 - rho * rho)], [1, -rho], rng.standard_normal(n))


def test_switches_are_found_where_they_are():
    rng = np.random.default_rng(1)
    n, tau = 9000, 12.0
    x = ar1(n, tau, 3.0, rng) - 13.0
    x[3000:5500] += 2.5  # a state 2.5 cm/s faster for 12.5 s of 45
    cps = change_points(x, tau)
    assert cps.n_switches == 2
    assert abs(cps.indices[0] - 3000) < 4 * cps.block and abs(cps.indices[1] - 5500) < 4 * cps.block
    assert abs(cps.means[1] - cps.means[0] - 2.5) < 1.0  # 3 errors of the difference


def test_no_switches_in_stationary_noise():
    rng = np.random.default_rng(2)
    found = [change_points(ar1(9000, 12.0, 3.0, rng), 12.0).n_switches for _ in range(20)]
    assert sum(f == 0 for f in found) >= 18, found


def test_seeds_that_differ_by_their_packing_are_explained_by_it():
    """Four seeds whose means lie on a line in the area fraction: chi2/dof of the seeds
    is large, of the line ~1."""
    runs = []
    for i, phi in enumerate((0.70, 0.72, 0.73, 0.74)):
        v = -15.0 + 90.0 * (phi - 0.70) + 0.1 * (-1) ** i
        runs.append(LongRun(f"s{i}", 337, 45.0, v, 0.1, 0.05, change_points(np.zeros(4), 1), phi))
    p = LongPoint(337, runs)
    assert p.chi2_dof > 50
    fit = p.phi_fit()
    assert fit["chi2_dof"] < 3 and abs(fit["slope"] - 90.0) < 10


def test_area_fraction_from_particles_data(tmp_path):
    (tmp_path / "particles.data").write_text(
        "LAMMPS data\n\n2 atoms\n\nAtoms # sphere\n\n"
        "1 1 0.2 1.0 0.5 0.5 0.0\n2 1 0.4 1.0 0.5 1.5 0.0\n\nVelocities\n\n1 0 0 0\n2 0 0 0\n"
    )
    phi = area_fraction(tmp_path, 15.0, 1.0)
    assert abs(phi - np.pi * (0.01 + 0.04) / 15.0) < 1e-12
