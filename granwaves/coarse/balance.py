"""Where a uniform flow exists: the density rho* at which the measured wall friction
carries the weight, <f> / (rho g W) = 1 (eq. ``eq:terminal``'s balance), and the theory
evaluated there (issue 26: at the tube's mean density the walls carry only 0.63-0.95 of
the weight, so V0, J' and eq. ``eq:omega`` are undefined at n0; the weight is carried by
the dense regions).

rho* is the first upward crossing of 1 by the marginal cell means of f / (rho g W) (per
density cell, over all velocities), linear between the two cells that straddle it. Its
error is the standard error between the replicates (seeds, or time blocks), each
replicate's own crossing found the same way; a replicate without a crossing makes the
error NaN (the crossing is then not resolved).
"""

from __future__ import annotations

import math

import numpy as np

from granwaves.coarse.closures import Closures
from granwaves.coarse.prediction import Estimate, Prediction, predict


def _crossing(rho: np.ndarray, ratio: np.ndarray) -> float:
    """The first rho where ``ratio`` (finite cells only) goes from below 1 to 1 or above."""
    ok = np.isfinite(ratio)
    r, q = rho[ok], ratio[ok]
    up = np.flatnonzero((q[:-1] < 1.0) & (q[1:] >= 1.0))
    if up.size == 0:
        return math.nan
    i = int(up[0])
    return float(r[i] + (1.0 - q[i]) * (r[i + 1] - r[i]) / (q[i + 1] - q[i]))


def balance_density(closures: Closures, W: float, g: float) -> Estimate:
    """rho* with <f>(rho*) = rho* g W (module docstring); NaN if the data never cross."""
    rho = closures.rho_centres
    weight = rho * g * W
    mean, _, _ = closures.cell_table("f", marginal=True)
    value = _crossing(rho, mean / weight)
    per = []
    for rep in closures.replicates:
        n, s = rep.count.sum(axis=1), rep.sums["f"].sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cell = np.where(
                n >= max(1, closures.min_count // len(closures.replicates)), s / n, np.nan
            )
        per.append(_crossing(rho, cell / weight))
    m = len(per)
    err = math.nan
    if m >= 2 and all(math.isfinite(x) for x in per):
        err = float(np.std(per, ddof=1) / math.sqrt(m))
    return Estimate(value, err, m)


def predict_at_balance(
    closures: Closures, W: float, g: float, length: float
) -> tuple[Estimate, Prediction | None]:
    """rho* and the theory's prediction there (uniform flow V0, J', eq:omega's growth),
    or None when the measured states never carry the weight."""
    rho_star = balance_density(closures, W, g)
    if not math.isfinite(rho_star.value):
        return rho_star, None
    return rho_star, predict(closures, rho_star.value, W, g, length)
