"""Convergence order of the integrators on a smooth, persistent contact (a disc on a floor).

A disc released from a fraction of its rest overlap oscillates on the floor without
leaving it, so the force (eq:fnormal) is smooth along the whole trajectory; the truth is
a tight scipy integration. Velocity Verlet is 2nd order for the elastic force, but only
1st order with damping: like LAMMPS fix nve it evaluates the damping with the half-step
velocity. The six-value Gear predictor-corrector is 5th order once started with the
true higher derivatives.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from granwaves.dem.reference import hertz_rest_overlap
from granwaves.dem.scenarios import GRAVITY, disc_on_floor, paper_contacts
from granwaves.geometry import disc_mass

RADIUS = 0.1
T_END = 2.0e-3


def _setup(gamma):
    pair, wall = paper_contacts(gamma_n=gamma, gamma_t=gamma)
    mass = float(disc_mass(np.array([RADIUS]), 1.0)[0])
    stiff = wall.k_N * math.sqrt(RADIUS)
    d_rest = hertz_rest_overlap(wall.k_N, RADIUS, mass * GRAVITY)
    return pair, wall, mass, stiff, d_rest, 0.4 * d_rest


def _truth(wall, mass, stiff, d0):
    def rhs(_t, s):
        y, vy = s
        d = RADIUS - y
        return [vy, (stiff * max(d, 0.0) ** 1.5 - wall.eta_n0 * mass * vy) / mass - GRAVITY]

    sol = solve_ivp(rhs, (0.0, T_END), [RADIUS - d0, 0.0], method="DOP853", rtol=1e-13, atol=1e-16)
    assert np.min(RADIUS - sol.y[0]) > 0.3 * d0  # contact never opens: smooth force
    return sol.y[0, -1]


def _errors(integrator, gamma, dts, exact_start=False):
    pair, wall, mass, stiff, d_rest, d0 = _setup(gamma)
    y_end = _truth(wall, mass, stiff, d0)
    errs = []
    for dt in dts:
        dem = disc_on_floor(wall, pair, dt, d0, RADIUS, integrator=integrator)
        if exact_start:
            dem.setup()
            acc = stiff * d0**1.5 / mass - GRAVITY  # at rest: jerk = -eta a, snap below
            jerk = -wall.eta_n0 * acc
            snap = -1.5 * stiff * math.sqrt(d0) * acc / mass - wall.eta_n0 * jerk
            dem.integrator.set_higher_derivatives(np.array([[0.0, jerk]]), np.array([[0.0, snap]]))
        dem.run(int(round(T_END / dt)))
        errs.append(abs(dem.positions[0, 1] - y_end) / d_rest)
    errs = np.array(errs)
    return errs, np.log2(errs[:-1] / errs[1:])


@pytest.mark.parametrize(("gamma", "order"), [(0.0, 2.0), (500.0, 1.0)])
def test_verlet_order(gamma, order):
    errs, orders = _errors("verlet", gamma, [8e-6, 4e-6, 2e-6])
    assert np.all(np.abs(orders - order) < 0.05), orders


@pytest.mark.parametrize("gamma", [0.0, 500.0])
def test_gear_fifth_order_with_exact_start(gamma):
    errs, orders = _errors("gear5", gamma, [1.6e-5, 8e-6], exact_start=True)
    assert orders[0] > 4.5, (errs, orders)


def test_gear_default_start_is_second_order_with_damping():
    """Starting with zero jerk costs three orders: the documented O(dt**2) start-up error."""
    errs, orders = _errors("gear5", 500.0, [8e-6, 4e-6, 2e-6])
    assert np.all(np.abs(orders - 2.0) < 0.1), orders


def test_gear_predictor_is_taylor_shift():
    """The Pascal-triangle predictor moves a quintic polynomial exactly by one step."""
    from granwaves.dem.integrators import Gear5

    dt = 0.1
    coef = np.array([0.3, -1.2, 0.7, 2.0, -0.5, 0.25])  # x(t) = sum c_k t^k
    g = Gear5(dt)
    g.initialize(np.full((1, 2), coef[0]), np.full((1, 2), coef[1]), np.full((1, 2), 2 * coef[2]))
    g.set_higher_derivatives(*(np.full((1, 2), math.factorial(k) * coef[k]) for k in (3, 4, 5)))
    x, v = g.predict()
    assert x[0, 0] == pytest.approx(np.polyval(coef[::-1], dt), rel=1e-14)
    assert v[0, 0] == pytest.approx(np.polyval(np.polyder(coef[::-1]), dt), rel=1e-14)
