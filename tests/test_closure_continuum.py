"""The continuum solver with measured closures (theory/closure_continuum.py) against the
linear theory of theory/measured.py (the generalised eq:omega): a small kinetic-branch
sinusoid on a uniform Bagnold flow (f = (a0 + a1 rho) V^2, sigma = c^2 rho) grows or
decays at Im omega and moves at Re omega / k; mass is conserved to rounding; the
pattern-speed tracker returns the speed of a travelling profile."""

from __future__ import annotations

import numpy as np
import pytest

from granwaves.theory.closure_continuum import ClosureFlow, contrast, evolve, pattern_speed
from granwaves.theory.measured import measured_omega, uniform_flow

G, W, L, RHO0 = 981.0, 1.0, 15.0, 0.4


def friction(rho, v):
    return (0.02 + 0.2 * rho) * v**2


def _mode(c2: float, n: int, t_end: float):
    def stress(rho, v):
        return c2 * rho + 0.0 * v

    flow = uniform_flow(RHO0, friction, stress, W, G, (-300.0, -1.0))
    k = 2 * np.pi / L * 2
    omega = measured_omega(np.array([k]), flow)[0, 0]  # the kinetic root
    y = (np.arange(n) + 0.5) * L / n
    a = 1e-3
    b = (omega - k * flow.v0) * a / (RHO0 * k)  # its eigenvector (mass equation)
    rho = RHO0 + a * np.cos(k * y)
    v = flow.v0 + np.real(b * np.exp(1j * k * y))
    cf = ClosureFlow(friction, stress, W, G, (0.0, 1.0), (-1000.0, 1000.0))
    ev = evolve(rho, v, L, cf, t_end, 0.02)
    mode = np.fft.rfft(ev.rho - RHO0, axis=1)[:, 2]
    growth = np.polyfit(ev.time, np.log(np.abs(mode)), 1)[0]
    speed = -np.polyfit(ev.time, np.unwrap(np.angle(mode)), 1)[0] / k
    return omega, growth, speed, ev


@pytest.mark.parametrize("c2", [16.0, 400.0])  # c = 4 < |J' - V0| = 6.3: unstable; 20: stable
def test_a_small_mode_grows_and_moves_as_the_linear_theory_says(c2):
    omega, growth, speed, ev = _mode(c2, 240, 0.25)
    assert np.sign(growth) == np.sign(omega.imag)
    assert growth == pytest.approx(omega.imag, rel=0.10)  # 0.430 vs 0.464; -7.55 vs -7.52
    assert speed == pytest.approx(omega.real / (4 * np.pi / L), rel=0.005)
    assert abs(ev.mass_drift) < 1e-12
    assert ev.clipped_fraction == 0.0


def test_pattern_speed_of_a_travelling_profile():
    y = np.arange(150) * 0.1
    t = np.arange(20) * 0.01
    rho = np.array([0.3 + 0.1 * np.exp(-(((y - 5.0 - 12.0 * ti) % 15.0 - 7.5) ** 2)) for ti in t])
    np.testing.assert_allclose(pattern_speed(rho, 0.1, 0.01), 12.0, rtol=0.02)
    assert contrast(rho)[0] == pytest.approx(rho[0].std() / rho[0].mean())
