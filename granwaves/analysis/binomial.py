"""Binomial intervals for the fraction of seeds in a regime (issue 21's regime map).

:func:`wilson` is Wilson's score interval: for k of n seeds in a regime, the p whose
normal approximation puts k/n within z standard errors, ``(k + z^2/2 +- z sqrt(k (n -
k) / n + z^2 / 4)) / (n + z^2)``. With z = 1 it is a 68 % interval; unlike the Wald
interval k/n +- sqrt(p (1 - p) / n) it is never empty at k = 0 or n and keeps close to
its nominal coverage for the eight seeds of a map point (tests/test_binomial_regimes.py
measures the coverage on draws of known p).
"""

from __future__ import annotations

import math

#: one standard error: a 68 % interval
Z68 = 1.0


def wilson(k: int, n: int, z: float = Z68) -> tuple[float, float]:
    """Wilson score interval (lower, upper) of a binomial fraction k / n."""
    if n <= 0:
        return (0.0, 1.0)
    if not 0 <= k <= n:
        raise ValueError(f"k = {k} must be within 0 ... n = {n}")
    z2 = z * z
    centre = k + z2 / 2.0
    half = z * math.sqrt(k * (n - k) / n + z2 / 4.0)
    return (max(0.0, (centre - half) / (n + z2)), min(1.0, (centre + half) / (n + z2)))


def fraction_with_interval(k: int, n: int) -> str:
    """``k/n (lo-hi)``: the count and its 68 % Wilson interval as fractions."""
    lo, hi = wilson(k, n)
    return f"{k}/{n} ({lo:.2f}-{hi:.2f})"
