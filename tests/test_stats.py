"""granwaves.stats against series of known truth: AR(1) noise of known tau.

The coverage test: over many realisations of correlated noise with a known mean, the
stated 1-sigma interval must contain the truth 68.3 % of the time. The acceptance band
is 3 binomial standard errors for the number of realisations (a correct estimator fails
it about once in 370 runs of the test; one that is 10 % too small fails it always).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from granwaves.stats import (
    autocorrelation_time,
    block_error,
    block_mean,
    consistency_chi2,
    mean_over_runs,
    z_score,
)


def ar1(n: int, tau: float, rng: np.random.Generator) -> np.ndarray:
    """Stationary AR(1) noise, mean 0, integrated autocorrelation time ``tau`` samples."""
    rho = (2 * tau - 1) / (2 * tau + 1)
    burn = int(20 * tau)
    x = lfilter([1.0], [1.0, -rho], rng.standard_normal(n + burn))
    return x[burn:]


@pytest.mark.parametrize("tau", [5.0, 20.0])
def test_autocorrelation_time_of_ar1(tau):
    rng = np.random.default_rng(7)
    est = [autocorrelation_time(ar1(int(100 * tau), tau, rng)) for _ in range(200)]
    # the mean-bias correction of the windowed sum slightly overshoots (~ +10 % at 100 tau)
    assert np.mean(est) == pytest.approx(tau, rel=0.15)


@pytest.mark.parametrize("tau", [5.0, 20.0])
def test_error_bars_cover_the_truth(tau):
    """Records of 50 tau, 1000 realisations: coverage 68.3 % +- 3 binomial sigma; a
    realisation whose tau estimate makes the record look shorter than 10 tau gives no
    error (rare: < 3 %)."""
    rng = np.random.default_rng(11)
    n_real = 1000
    hits, stated = 0, 0
    for _ in range(n_real):
        b = block_mean(ar1(int(50 * tau), tau, rng))
        if b.err is None:
            assert "shorter than 10" in b.note
            continue
        assert b.block_length >= 2 * b.tau
        stated += 1
        hits += abs(b.mean) < b.err
    assert stated > 0.97 * n_real
    coverage = hits / stated
    band = 3 * math.sqrt(0.683 * 0.317 / stated)
    print(f"tau = {tau}: coverage {coverage:.3f} over {stated} realisations")
    assert abs(coverage - 0.683) < band, coverage


def test_short_record_gives_no_error():
    rng = np.random.default_rng(3)
    b = block_mean(ar1(50, 20.0, rng), tau=20.0)
    assert b.err is None and "shorter than 10" in b.note


def test_uncorrelated_mean_is_the_plain_standard_error():
    rng = np.random.default_rng(5)
    x = rng.standard_normal(20000)
    b = block_mean(x)
    assert b.err == pytest.approx(1 / math.sqrt(x.size), rel=0.1)


def test_block_error_is_student_scaled():
    # 4 blocks: t(3) at 84.1 % is 1.197 times the standard error
    e = block_error([1.0, 2.0, 3.0, 4.0])
    se = np.std([1, 2, 3, 4], ddof=1) / 2
    assert e == pytest.approx(1.197 * se, rel=0.01)
    assert block_error([1.0, 2.0]) is None


def test_mean_over_runs_uses_the_scatter_between_runs():
    m = mean_over_runs([20.8, 27.4, 27.8], [1.0, 1.0, 1.0])
    assert m.mean == pytest.approx(25.33, abs=0.01)
    assert m.err == pytest.approx(np.std([20.8, 27.4, 27.8], ddof=1) / math.sqrt(3))
    assert m.between_runs and m.n_runs == 3
    assert m.chi2_dof == pytest.approx(np.var([20.8, 27.4, 27.8], ddof=1), rel=1e-9)
    one = mean_over_runs([5.0], [0.5])
    assert one.err == 0.5 and not one.between_runs
    assert mean_over_runs([None, math.nan]).mean is None


def test_agreement_and_chi2():
    assert z_score(10.0, 1.0, 12.0, 1.0) == pytest.approx(-math.sqrt(2.0))
    assert z_score(None, 1.0, 1.0, 1.0) is None and z_score(1.0, None, 2.0, None) is None
    chi2, dof = consistency_chi2([1.0, 3.0], [1.0, 1.0])
    assert (chi2, dof) == (2.0, 1)
