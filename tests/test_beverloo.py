"""Beverloo's law's measurement and fit (granwaves.analysis.beverloo) on synthetic data of
known truth: the rate of a steady discharge after a transient, a clog, the fit's
parameters from exact rates, and its error bars (the seeds' pooled scatter) covering
the true exponent and k as often as they claim. Pure numpy, about 3 s."""

from __future__ import annotations

import numpy as np
import pytest

from granwaves.analysis.beverloo import (
    beverloo_constant,
    bulk_density,
    discharge_rate,
    fit_beverloo,
)

D = 0.2  # particle diameter (cm)
OPENINGS = np.array([1.0, 1.25, 1.5, 1.75, 2.0])  # 5-10 d


def _outflow(rate: float, n_total: int, t_end: float, rng, start: float = 0.05):
    """Cumulative outflow sampled every 5 ms: nothing until ``start``, then Poisson
    arrivals at ``rate`` until the hopper is empty."""
    t = np.arange(0.0, t_end, 0.005)
    steps = rng.poisson(rate * 0.005, len(t)) * (t > start)
    return t, np.minimum(np.cumsum(steps), n_total)


def test_the_rate_of_a_steady_discharge_after_a_transient():
    """The slope while 10-50 % are out is the arrival rate to its Poisson error (N out in
    the window ~ 400: 5 %), the halves agree (steady), nothing clogged."""
    rng = np.random.default_rng(3)
    t, n = _outflow(2000.0, 1000, 0.6, rng)
    r = discharge_rate(t, n, 1000)
    assert r.rate == pytest.approx(2000.0, rel=0.1)
    assert r.steady and r.usable and not r.clogged
    assert 0.05 < r.t0 < r.t1 <= 0.35


def test_an_accelerating_outflow_is_not_steady_and_a_clog_is_flagged():
    t = np.arange(0.0, 0.6, 0.005)
    accel = np.floor(1e5 * t**4)  # the slope grows 3.3x across the window: halves +-30 %
    assert not discharge_rate(t, accel, 1000).steady
    rng = np.random.default_rng(4)
    t, n = _outflow(800.0, 1000, 0.8, rng)
    n = np.where(t > 0.4, n[np.searchsorted(t, 0.4)], n)  # stops at 0.4 s, 30 % out
    r = discharge_rate(t, n, 1000)
    assert r.clogged and not r.usable


def test_the_fit_recovers_exact_rates():
    """Rates exactly A (D0 - k d)^n (plus seed scatter of 1e-6, for the pooled error):
    the free fit returns n and k; the fit at the known n returns k and A."""
    rng = np.random.default_rng(5)
    for n_true in (1.5, 2.5):
        op = np.repeat(OPENINGS, 3)
        w = 3000.0 * (op - 1.4 * D) ** n_true * np.exp(rng.normal(0, 1e-6, len(op)))
        free = fit_beverloo(op, w, D)
        assert free.exponent == pytest.approx(n_true, abs=1e-4)
        assert free.k == pytest.approx(1.4, abs=1e-4)
        fixed = fit_beverloo(op, w, D, exponent=n_true)
        assert fixed.fixed and fixed.exponent_err == 0.0 and fixed.dof == 3
        assert fixed.prefactor() == pytest.approx(3000.0, rel=1e-4)
        assert fixed.k == pytest.approx(1.4, abs=1e-5)


@pytest.mark.parametrize(("n_true", "seeds"), [(2.5, 3), (1.5, 4)])
def test_the_error_bars_cover_the_truth(n_true, seeds):
    """120 synthetic sweeps (5 openings x ``seeds`` seeds, 5 % lognormal seed scatter):
    the one-sigma bars of n and k cover the truth in 56-80 % of them (68 % claimed;
    binomial 2.5 sigma), and n is unbiased to a third of its error."""
    rng = np.random.default_rng(11)
    hits_n = hits_k = 0
    z = []
    draws = 120
    for _ in range(draws):
        op = np.repeat(OPENINGS, seeds)
        w = 3000.0 * (op - 1.4 * D) ** n_true * np.exp(rng.normal(0.0, 0.05, len(op)))
        f = fit_beverloo(op, w, D)
        hits_n += abs(f.exponent - n_true) < f.exponent_err
        hits_k += abs(f.k - 1.4) < f.k_err
        z.append(f.z_exponent(n_true))
    assert 0.56 <= hits_n / draws <= 0.80
    assert 0.56 <= hits_k / draws <= 0.80
    assert abs(np.mean(z)) < 1.0 / 3.0


def test_beverloo_constant_and_bulk_density():
    """C = A <m> / (rho_b sqrt(g)); the bulk density of a pile of uniform density 1.5 in
    its lower 60 % of slices (the top slice half full does not count)."""
    mass = np.array([1.5, 1.5, 1.5, 1.5, 0.75, 0.0, 0.0])
    assert bulk_density(mass, np.ones(7)) == pytest.approx(1.5)
    op = np.repeat(OPENINGS, 2)
    w = 100.0 * (op - 1.0 * D) ** 2.5 * np.exp(np.tile([1e-6, -1e-6], 5))
    fit = fit_beverloo(op, w, D, exponent=2.5)
    assert beverloo_constant(fit, 0.01, 1.5, 981.0) == pytest.approx(1.0 / (1.5 * 981**0.5))
