"""Shared statistics: autocorrelation times, block errors, agreement tests, means over runs.

One place for the error bars of granwaves (analysis, report, validate):

* :func:`autocorrelation_time`: the integrated autocorrelation time
  ``tau = 1/2 + sum_{t>=1} rho(t)`` (in samples) with Sokal's automatic window
  (sum up to the first lag ``M >= c tau``, c = 5);
* :func:`block_mean`: a time series' mean with the standard error of block means, the
  blocks at least ``2 tau`` long; a record shorter than :data:`MIN_TAUS` tau gives no
  error (``err`` None and a note) instead of one it cannot support;
* :func:`z_score`: two numbers agree when they differ by less than :data:`AGREE_SIGMA`
  combined standard errors (:func:`granwaves.report.common.agree` says so with the z);
* :func:`mean_over_runs`: the mean over independent runs (seeds, replicas) with the
  standard error *between* runs, the runs' own errors and chi2/dof of their scatter.

A 1-sigma interval from these covers the truth about 68 % of the time
(``tests/test_stats.py`` measures it on correlated noise of known tau).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: two numbers agree when |a - b| < AGREE_SIGMA * sqrt(ea^2 + eb^2)
AGREE_SIGMA = 2.0
#: a one-sided effect (a growth rate, an acceleration) is significant above this many sigma
SIGNIFICANT_SIGMA = 3.0
#: blocks are at least this many autocorrelation times long
BLOCK_TAUS = 2.0
#: a record shorter than this many autocorrelation times gives no error bar
MIN_TAUS = 10.0
#: fewest blocks for a block error
MIN_BLOCKS = 4


def _acf(x: np.ndarray) -> np.ndarray:
    x = x - x.mean()
    f = np.fft.rfft(x, n=2 * x.size)
    acf = np.fft.irfft(f * np.conj(f))[: x.size]
    return acf / acf[0]


def autocorrelation_window(
    series: Sequence[float] | np.ndarray, window_c: float = 5.0
) -> tuple[float, int, int]:
    """(raw tau, window M, samples) of Sokal's estimate ``1/2 + sum_{t=1}^{M} rho(t)``."""
    x = np.asarray(series, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 8 or np.var(x) == 0:
        return 0.5, 0, int(x.size)
    acf = _acf(x)
    tau, m = 0.5, 0
    for m in range(1, x.size):
        tau += acf[m]
        if m >= window_c * tau:
            break
    return max(0.5, float(tau)), m, int(x.size)


def autocorrelation_time(series: Sequence[float] | np.ndarray, window_c: float = 5.0) -> float:
    """Integrated autocorrelation time (samples, >= 0.5) with Sokal's automatic window,
    corrected for the bias of the estimated mean.

    Subtracting the sample mean lowers every estimated rho(t) by about 2 tau / n, so the
    windowed sum underestimates tau by the factor 1 - (2 M + 1) / n (M the window); the
    estimate is divided by it (at most by 5). NaN entries are dropped; a constant or
    very short series gives 0.5 (uncorrelated).
    """
    tau, m, n = autocorrelation_window(series, window_c)
    if m == 0:
        return tau
    return tau / max(1.0 - (2 * m + 1) / n, 0.2)


def field_autocorrelation_time(x: np.ndarray) -> float:
    """tau (samples) of a space-time field x(t, y): the variance-weighted mean over bins
    of each bin's integrated autocorrelation time."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        return autocorrelation_time(x)
    var = np.nanvar(x, axis=0)
    ok = np.isfinite(var) & (var > 0)
    if not np.any(ok):
        return 0.5
    taus = np.array([autocorrelation_time(x[:, i]) for i in np.flatnonzero(ok)])
    return float(np.average(taus, weights=var[ok]))


@dataclass(frozen=True)
class BlockEstimate:
    """A mean with its block error (None when the record is too short for one)."""

    mean: float
    err: float | None
    tau: float  # samples
    n_samples: int
    n_blocks: int
    block_length: int  # samples
    note: str = ""

    @property
    def record_taus(self) -> float:
        return self.n_samples / self.tau if self.tau > 0 else math.inf

    def to_json(self) -> dict:
        return {
            "mean": self.mean,
            "err": self.err,
            "tau_samples": self.tau,
            "n_samples": self.n_samples,
            "n_blocks": self.n_blocks,
            "block_length_samples": self.block_length,
            "record_over_tau": self.record_taus,
            "note": self.note,
        }


def block_length(tau: float, n_samples: int, min_length: int = 1) -> int:
    """Samples per block: at least ``BLOCK_TAUS * tau`` and ``min_length``."""
    return max(int(min_length), int(math.ceil(BLOCK_TAUS * tau)), 1) if n_samples else 1


def block_bounds(
    n_samples: int, length: int, max_blocks: int | None = None
) -> list[tuple[int, int]]:
    """Consecutive equal blocks of at least ``length`` samples (at most ``max_blocks``)."""
    nb = n_samples // max(1, length)
    if max_blocks is not None:
        nb = min(nb, max_blocks)
    if nb < 1:
        return []
    size = n_samples // nb
    return [(i * size, (i + 1) * size) for i in range(nb)]


def short_record_note(n_samples: int, tau: float) -> str:
    """The note of a record too short for an error bar ('' when long enough)."""
    if n_samples >= MIN_TAUS * tau:
        return ""
    return (
        f"record of {n_samples} samples is shorter than {MIN_TAUS:g} autocorrelation times "
        f"(tau = {tau:.3g} samples): no error bar"
    )


def block_mean(
    series: Sequence[float] | np.ndarray, tau: float | None = None, min_length: int = 1
) -> BlockEstimate:
    """Mean of a (correlated) time series with its standard error.

    ``tau`` defaults to the series' own autocorrelation time. The record is cut in
    blocks at least ``2 tau`` long; with fewer than MIN_BLOCKS of them, or a record
    shorter than MIN_TAUS tau, ``err`` is None and ``note`` says why. Otherwise the
    error is :func:`error_of_mean` (the long-block limit of the block error).
    """
    x = np.asarray(series, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return BlockEstimate(math.nan, None, math.nan, 0, 0, 0, "no finite samples")
    t = autocorrelation_time(x) if tau is None else float(tau)
    length = block_length(t, n, min_length)
    bounds = block_bounds(n, length)
    note = short_record_note(n, t)
    if len(bounds) < MIN_BLOCKS and not note:
        note = f"only {len(bounds)} blocks of {length} samples (>= 2 tau): no error bar"
    err = None if note else error_of_mean(x, t)
    return BlockEstimate(float(x.mean()), err, t, n, len(bounds), length, note)


def error_of_mean(x: np.ndarray, tau: float) -> float:
    """Standard error of the mean of a correlated series, ``sqrt(2 tau var / n)``.

    This is the limit of the block error for blocks much longer than tau (blocks of a
    few tau are themselves correlated and give too small an error); the variance is
    corrected for the estimated mean, ``var / (1 - 2 tau / n)``.
    """
    n = x.size
    if n < 2:
        return math.inf
    var = float(np.var(x)) / max(1.0 - 2.0 * tau / n, 0.2)
    return math.sqrt(2.0 * tau * var / n)


def block_error(estimates: Sequence[float]) -> float | None:
    """Standard error of the mean of per-block estimates (blocks >= 2 tau long), scaled by
    Student's t so that +-1 error is a 68.3 % interval for few blocks."""
    # lazy: scipy.stats +1006 ms at import (bench_imports.py)
    from scipy.stats import t as student

    e = np.asarray([v for v in estimates if v is not None and np.isfinite(v)], dtype=float)
    if e.size < 3:
        return None
    se = float(e.std(ddof=1) / math.sqrt(e.size))
    return se * float(student.ppf(0.5 + 0.6827 / 2, e.size - 1))


def z_score(a: float | None, ea: float | None, b: float | None, eb: float | None) -> float | None:
    """(a - b) / sqrt(ea^2 + eb^2); None when a value or both errors are missing."""
    vals = (a, b)
    if any(v is None or not math.isfinite(v) for v in vals):
        return None
    errs = [e for e in (ea, eb) if e is not None and math.isfinite(e)]
    if not errs:
        return None
    se = math.sqrt(sum(e * e for e in errs))
    if se == 0:
        return 0.0 if a == b else math.copysign(math.inf, a - b)  # type: ignore[operator]
    return (a - b) / se  # type: ignore[operator]


def significant(value: float | None, err: float | None, sigma: float = SIGNIFICANT_SIGMA) -> bool:
    """value > sigma * err (one-sided), False when the error is missing."""
    if value is None or err is None or not (math.isfinite(value) and math.isfinite(err)):
        return False
    return value > sigma * err


@dataclass(frozen=True)
class RunMean:
    """A quantity measured in several independent runs."""

    mean: float | None
    err: float | None  # standard error between runs (the runs' own error if one run)
    n_runs: int
    values: tuple[float, ...]
    within_errs: tuple[float | None, ...]
    chi2_dof: float | None  # scatter of the runs against their mean, in their own errors
    between_runs: bool  # err is the scatter between runs (n_runs >= 2)

    def __float__(self) -> float:
        """``float(branch.speed)`` is ``branch["speed"]`` (NaN when there is no mean)."""
        return math.nan if self.mean is None else float(self.mean)

    def __format__(self, spec: str) -> str:
        """``f"{m:.3g}"`` formats the mean like a float; ``f"{m}"`` gives "mean ± err"."""
        if spec:
            return format(float(self), spec)
        return str(self)

    def __str__(self) -> str:
        if self.mean is None:
            return "n/a"
        return f"{self.mean:.4g}" + (f" ± {self.err:.2g}" if self.err is not None else "")

    def to_json(self) -> dict:
        return {
            "mean": self.mean,
            "err": self.err,
            "n_runs": self.n_runs,
            "values": list(self.values),
            "within_run_errs": list(self.within_errs),
            "chi2_dof": self.chi2_dof,
            "err_is_between_runs": self.between_runs,
        }


def mean_over_runs(
    values: Sequence[float | None], errs: Sequence[float | None] | None = None
) -> RunMean:
    """Mean over runs with the standard error between runs (runs are independent).

    One run: its own error. chi2/dof = sum ((v_i - mean) / e_i)^2 / (n - 1) over the
    runs with an error: >> 1 means the runs differ by more than their own errors say.
    """
    errs = list(errs) if errs is not None else [None] * len(values)
    pairs = [
        (float(v), None if e is None or not math.isfinite(e) else float(e))
        for v, e in zip(values, errs, strict=True)
        if v is not None and math.isfinite(v)
    ]
    if not pairs:
        return RunMean(None, None, 0, (), (), None, False)
    v = np.array([p[0] for p in pairs])
    own = tuple(p[1] for p in pairs)
    n = len(v)
    mean = float(v.mean())
    if n == 1:
        return RunMean(mean, own[0], 1, (mean,), own, None, False)
    err = float(v.std(ddof=1) / math.sqrt(n))
    with_err = [(x, e) for x, e in pairs if e is not None and e > 0]
    chi2 = None
    if len(with_err) == n:
        chi2 = float(sum(((x - mean) / e) ** 2 for x, e in with_err) / (n - 1))
    return RunMean(mean, err, n, tuple(float(x) for x in v), own, chi2, True)


def consistency_chi2(values: Sequence[float], errs: Sequence[float]) -> tuple[float, int]:
    """chi2 of values against their weighted mean, and its degrees of freedom."""
    v = np.asarray(values, dtype=float)
    e = np.asarray(errs, dtype=float)
    ok = np.isfinite(v) & np.isfinite(e) & (e > 0)
    v, e = v[ok], e[ok]
    if v.size < 2:
        return math.nan, 0
    w = 1.0 / e**2
    mean = float((w * v).sum() / w.sum())
    return float((w * (v - mean) ** 2).sum()), int(v.size - 1)
