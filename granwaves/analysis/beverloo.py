"""Beverloo's law: the discharge rate of an open hopper against its opening (issue 25).

A hopper's steady discharge does not depend on its fill height; dimensional analysis
with a "free-fall arch" of the size of the opening D0, less an empty annulus of about
k/2 particle diameters d at its rim, gives Beverloo's law

    W = C rho_b sqrt(g) (D0 - k d)^n,  n = 5/2 in 3-d (a cone, mass per time),
                                        n = 3/2 in 2-d (the paper's wedge, discs),

rho_b the bulk density (g/cm^3 in 3-d, g/cm^2 for discs) and C, k of order 0.6 and 1.5.

Two pure functions, no files:

* :func:`discharge_rate` measures one run's rate: the slope of the cumulative outflow
  (``fields.npz`` ``outflow``, from ``outflow.dat``) while a set fraction of the
  particles has left (:data:`WINDOW`), with the slopes of its two halves (a steady
  discharge has them equal) and a clog flag (nothing left for :data:`CLOG_SECONDS`);
* :func:`fit_beverloo` fits log W = log A + n log(D0 - k d) to the runs of several
  openings. The error is the scatter between seeds: the log-rates' variance about their
  opening's mean, pooled over the openings (the seed-to-seed scatter is multiplicative,
  the same fraction at every opening), gives each opening's mean its standard error,
  and the weighted least squares its parameters' covariance. ``exponent`` fixes n
  (then k and C are fitted, the test of the law's form is the free fit's n).
  ``tests/test_beverloo.py`` shows on synthetic rates of known A, k, n that the bars
  cover the truth as often as they claim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit

#: the steady part of a discharge: from this fraction of the particles out to that one
WINDOW = (0.1, 0.5)
#: a run whose outflow did not change for this long before its window closed is clogged
CLOG_SECONDS = 0.1
#: the two halves of the window must agree to this fraction for a steady discharge
STEADY_TOLERANCE = 0.25
#: at least this many samples in the window
MIN_SAMPLES = 6
#: Beverloo's exponent by dimension
EXPONENT = {2: 1.5, 3: 2.5}


@dataclass(frozen=True)
class DischargeRate:
    """One run's discharge: ``rate`` (particles/s) over [t0, t1], the rates of the
    window's halves, how many samples, and whether it is steady or clogged."""

    rate: float
    t0: float
    t1: float
    first_half: float
    second_half: float
    samples: int
    clogged: bool
    out_fraction: float  # the fraction of the particles out at the end of the run

    @property
    def steady(self) -> bool:
        """Both halves within :data:`STEADY_TOLERANCE` of the window's rate."""
        halves = np.array([self.first_half, self.second_half])
        ok = np.isfinite(halves).all() and self.rate > 0
        return bool(ok and np.all(np.abs(halves / self.rate - 1.0) <= STEADY_TOLERANCE))

    @property
    def usable(self) -> bool:
        """A rate the fit may use: measured, positive, not clogged."""
        return bool(np.isfinite(self.rate) and self.rate > 0 and not self.clogged)


def _slope(t: np.ndarray, n: np.ndarray) -> float:
    if len(t) < 2:
        return math.nan
    return float(np.polyfit(t, n, 1)[0])


def discharge_rate(
    t: np.ndarray, n_out: np.ndarray, n_total: int, window: tuple[float, float] = WINDOW
) -> DischargeRate:
    """The rate of a discharge from its cumulative outflow ``n_out`` at times ``t``: the
    least-squares slope while between ``window`` fractions of ``n_total`` have left (to
    the run's end if it stopped earlier). Clogged: the outflow was constant for the last
    :data:`CLOG_SECONDS` of the run while the window was still open."""
    t, n_out = np.asarray(t, dtype=float), np.asarray(n_out, dtype=float)
    lo, hi = window[0] * n_total, window[1] * n_total
    start = int(np.argmax(n_out >= lo)) if (n_out >= lo).any() else len(t)
    stop = int(np.argmax(n_out >= hi)) + 1 if (n_out >= hi).any() else len(t)
    tail = t >= t[-1] - CLOG_SECONDS
    clogged = bool(n_out[-1] < hi and t[-1] - t[0] > CLOG_SECONDS and np.ptp(n_out[tail]) == 0)
    if clogged:  # the window ends where the outflow stopped
        stop = min(stop, int(np.argmax(n_out >= n_out[-1])) + 1)
    tw, nw = t[start:stop], n_out[start:stop]
    out_fraction = float(n_out[-1] / n_total)
    if len(tw) < MIN_SAMPLES:
        nan = math.nan
        return DischargeRate(nan, nan, nan, nan, nan, len(tw), clogged, out_fraction)
    half = len(tw) // 2
    return DischargeRate(
        rate=_slope(tw, nw),
        t0=float(tw[0]),
        t1=float(tw[-1]),
        first_half=_slope(tw[: half + 1], nw[: half + 1]),
        second_half=_slope(tw[half:], nw[half:]),
        samples=len(tw),
        clogged=clogged,
        out_fraction=out_fraction,
    )


@dataclass(frozen=True)
class BeverlooFit:
    """W = A (D0 - k d)^n fitted in log space; ``*_err`` are one standard error from the
    scatter between seeds. ``fixed``: n was held at ``exponent``. ``chi2``/``dof``: the
    openings' means about the curve, in their errors (about 1 when the law fits)."""

    exponent: float
    exponent_err: float
    k: float
    k_err: float
    log_prefactor: float
    log_prefactor_err: float
    chi2: float
    dof: int
    scatter: float  # the seeds' relative scatter (pooled standard deviation of log W)
    openings: int
    runs: int
    fixed: bool

    def prefactor(self) -> float:
        """A (the rate's units per cm^n)."""
        return math.exp(self.log_prefactor)

    def z_exponent(self, expected: float) -> float:
        """(n - expected) / error: |z| < 2 agrees."""
        return (self.exponent - expected) / self.exponent_err


def _group(openings: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, ...]:
    """Each opening's mean log-rate and seed count, and the pooled scatter of log W."""
    values = np.unique(openings)
    means, counts, ss, dof = [], [], 0.0, 0
    for value in values:
        logs = np.log(rates[openings == value])
        means.append(logs.mean())
        counts.append(len(logs))
        ss += float(((logs - logs.mean()) ** 2).sum())
        dof += len(logs) - 1
    if dof < 1:
        raise ValueError("Beverloo fit: the error needs two seeds at an opening at least")
    return values, np.array(means), np.array(counts), math.sqrt(ss / dof)


def fit_beverloo(
    openings: np.ndarray, rates: np.ndarray, diameter: float, exponent: float | None = None
) -> BeverlooFit:
    """Fit W = A (D0 - k d)^n to the ``rates`` of runs at ``openings`` D0 (several seeds
    per opening), d = ``diameter``; ``exponent`` fixes n. Errors: the pooled seed
    scatter of log W, each opening's mean weighted by its count (see the module)."""
    openings, rates = np.asarray(openings, dtype=float), np.asarray(rates, dtype=float)
    d0, logw, counts, scatter = _group(openings, rates)
    sigma = scatter / np.sqrt(counts)
    k_max = 0.99 * float(d0.min()) / diameter

    def model(x, log_a, k, n):
        return log_a + n * np.log(x - k * diameter)

    if exponent is None:
        f, p0 = model, [0.0, 1.0, 2.0]
        bounds = ([-np.inf, -10.0, 0.3], [np.inf, k_max, 6.0])
    else:

        def f(x, log_a, k):
            return model(x, log_a, k, exponent)

        p0, bounds = [0.0, 1.0], ([-np.inf, -10.0], [np.inf, k_max])
    p0[0] = float(np.mean(logw - (p0[2] if exponent is None else exponent) * np.log(d0)))
    p, cov = curve_fit(f, d0, logw, p0=p0, sigma=sigma, absolute_sigma=True, bounds=bounds)
    err = np.sqrt(np.diag(cov))
    chi2 = float((((logw - f(d0, *p)) / sigma) ** 2).sum())
    n, n_err = (p[2], err[2]) if exponent is None else (exponent, 0.0)
    return BeverlooFit(
        exponent=float(n),
        exponent_err=float(n_err),
        k=float(p[1]),
        k_err=float(err[1]),
        log_prefactor=float(p[0]),
        log_prefactor_err=float(err[0]),
        chi2=chi2,
        dof=len(d0) - len(p),
        scatter=scatter,
        openings=len(d0),
        runs=len(rates),
        fixed=exponent is not None,
    )


def beverloo_constant(fit: BeverlooFit, mean_mass: float, bulk_density: float, g: float) -> float:
    """C of W = C rho_b sqrt(g) (D0 - k d)^n from a fit of the particle rate: A <m> /
    (rho_b sqrt(g)) (dimensionless when n = 5/2 in 3-d or 3/2 in 2-d)."""
    return fit.prefactor() * mean_mass / (bulk_density * math.sqrt(g))


def bulk_density(mass: np.ndarray, area: np.ndarray, fill: float = 0.6) -> float:
    """The settled pile's bulk density at t = 0: the mass over the volume (2-d: area) of
    the slices below ``fill`` of the pile's height (``mass`` (nb,) and ``area`` (nb,) of
    the first sample; the pile's top: its highest slice holding particles)."""
    filled = np.nonzero(mass > 0)[0]
    if len(filled) == 0:
        return math.nan
    top = max(1, int(fill * (filled[-1] + 1)))
    return float(mass[:top].sum() / area[:top].sum())
