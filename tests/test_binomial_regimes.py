"""Wilson 68 % intervals for regime fractions: coverage on draws of known p."""

from __future__ import annotations

import numpy as np
import pytest

from granwaves.analysis.binomial import fraction_with_interval, wilson


def test_wilson_closed_form_and_edges():
    lo, hi = wilson(4, 8)  # (4 + 1/2 -+ sqrt(4 * 4 / 8 + 1/4)) / 9
    assert lo == pytest.approx((4.5 - 1.5) / 9) and hi == pytest.approx((4.5 + 1.5) / 9)
    assert wilson(0, 8)[0] == 0.0 and wilson(0, 8)[1] > 0.0  # never empty at k = 0
    assert wilson(8, 8)[1] == 1.0 and wilson(8, 8)[0] < 1.0
    assert fraction_with_interval(2, 8).startswith("2/8 (")


@pytest.mark.parametrize("n", [8, 20])
def test_wilson_68_covers_the_true_fraction(n):
    """Draws of known p: the interval holds p in about 68 % of the draws (Wilson's
    coverage oscillates with p at small n; averaged over p it is close to nominal)."""
    rng = np.random.default_rng(7)
    coverages = []
    for p in np.linspace(0.05, 0.95, 19):
        k = rng.binomial(n, p, 4000)
        inside = [lo <= p <= hi for lo, hi in (wilson(int(x), n) for x in k)]
        coverages.append(np.mean(inside))
    mean = float(np.mean(coverages))
    assert 0.62 < mean < 0.76, coverages
    # Wilson's known dip where n p ~ 1 (n = 20, p = 0.05: k = 0 in 36 % of the draws and
    # the k = 0 interval [0, 0.048] just misses p): nowhere below that
    assert min(coverages) > 0.35
