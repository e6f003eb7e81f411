"""chi2 of targets against measured observables, the best region, parameter intervals.

* Per target: ``chi2 = (measured - target)^2 / (sigma_target^2 + sigma_measured^2)``;
  the measured error is the between-run standard error of the point (an unknown
  measured error counts as 0: only the target's error is used). A target whose
  observable the runs do not show gets its ``missing_chi2`` (default 25) or, if larger,
  the worst chi2 it reaches where it was measured.
* Total: the sum over targets. A parameter point where some target's scenario point
  was not run has no total (NaN) and cannot be in the best region.
* **Best region**: the points with ``chi2 <= chi2_min + delta``, where delta is the
  chi2 quantile at ``level`` (default 0.68) for k degrees of freedom, k = the number of
  parameters that take more than one value (delta = 0.99 for one parameter, 2.28 for
  two, 3.51 for three at 68 %): the joint confidence region of the parameters for
  Gaussian errors and a locally linear model.
* **Parameter intervals**: the profile of chi2 along each parameter (minimum over the
  others), interpolated linearly between grid values (on a log axis when all values
  are positive and span a factor of 4 or more), and the interval where it stays
  within ``chi2.ppf(level, 1)`` (0.99 at 68 %) of its minimum; the best value is the
  vertex of the parabola through the grid minimum and its two neighbours. The interval
  runs from the first to the last grid value inside the cut (``disjoint`` when a value
  between them is outside: a noisy or two-valleyed profile); one that reaches the
  grid's end is marked open on that side.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import stats

DEFAULT_LEVEL = 0.68


def target_chi2(value: float, target_error: float, measured: dict[str, Any]) -> float | None:
    """chi2 of one target against one measured observable (None when not measured)."""
    if measured.get("value") is None:
        return None
    var = target_error**2 + (measured.get("error") or 0.0) ** 2
    return float((measured["value"] - value) ** 2 / var)


def delta_chi2(k: int, level: float = DEFAULT_LEVEL) -> float:
    """The delta-chi2 of a ``level`` confidence region for k parameters."""
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    return float(stats.chi2.ppf(level, max(k, 1)))


def free_parameters(values: dict[str, np.ndarray]) -> list[str]:
    """The parameters that take more than one value on the grid."""
    return [k for k, v in values.items() if len(set(v.tolist())) > 1]


def best_region(chi2: np.ndarray, k: int, level: float = DEFAULT_LEVEL) -> dict[str, Any]:
    """Indices of the points within delta-chi2 of the minimum (NaN totals excluded)."""
    chi2 = np.asarray(chi2, dtype=float)
    finite = np.isfinite(chi2)
    if not finite.any():
        return {"best": None, "chi2_min": None, "delta": None, "members": []}
    best = int(np.nanargmin(np.where(finite, chi2, np.inf)))
    delta = delta_chi2(k, level)
    members = np.flatnonzero(finite & (chi2 <= chi2[best] + delta)).tolist()
    return {
        "best": best,
        "chi2_min": float(chi2[best]),
        "delta": delta,
        "level": level,
        "dof": k,
        "members": members,
    }


def _axis(values: np.ndarray) -> tuple[np.ndarray, bool]:
    positive = bool(np.all(values > 0))
    use_log = positive and values.max() / values.min() >= 4.0
    return (np.log(values) if use_log else values.astype(float)), use_log


def profile(param: np.ndarray, chi2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Grid values of one parameter and the minimum chi2 at each (NaN excluded)."""
    param = np.asarray(param, dtype=float)
    chi2 = np.asarray(chi2, dtype=float)
    grid = np.unique(param[np.isfinite(chi2)])
    prof = np.array([np.nanmin(chi2[(param == g) & np.isfinite(chi2)]) for g in grid])
    return grid, prof


def parameter_interval(
    param: np.ndarray, chi2: np.ndarray, level: float = DEFAULT_LEVEL, scale: float = 1.0
) -> dict[str, Any]:
    """Best value and ``level`` interval of one parameter from its chi2 profile
    (``scale``: the delta-chi2 multiplied by it, see :func:`scale_factor`)."""
    grid, prof = profile(param, chi2)
    if grid.size == 0:
        return {"best": None, "low": None, "high": None}
    if grid.size == 1:
        return {"best": float(grid[0]), "low": None, "high": None, "note": "one grid value"}
    x, use_log = _axis(grid)
    i = int(np.argmin(prof))
    cut = prof[i] + delta_chi2(1, level) * scale
    best_x = x[i]
    if 0 < i < grid.size - 1:
        xs, ys = x[i - 1 : i + 2], prof[i - 1 : i + 2]
        a, b, _ = np.polyfit(xs, ys, 2)
        if a > 0:
            best_x = float(np.clip(-b / (2 * a), xs[0], xs[-1]))

    inside = np.flatnonzero(prof <= cut)  # includes i; may be disjoint (a noisy profile)

    def crossing(j: int, step: int) -> tuple[float, bool]:
        if not 0 <= j + step < grid.size:
            return float(x[j]), True  # never crossed: open at the grid's end
        x0, x1, y0, y1 = x[j], x[j + step], prof[j], prof[j + step]
        return float(x0 + (cut - y0) * (x1 - x0) / (y1 - y0)), False

    lo, lo_open = crossing(int(inside[0]), -1)
    hi, hi_open = crossing(int(inside[-1]), +1)
    disjoint = bool(inside.size != inside[-1] - inside[0] + 1)
    best_x = float(np.clip(best_x, lo, hi))  # the vertex never leaves the interval
    back = np.exp if use_log else (lambda v: v)
    return {
        "best": float(back(best_x)),
        "best_grid": float(grid[i]),
        "low": float(back(lo)),
        "high": float(back(hi)),
        "low_open": lo_open,
        "high_open": hi_open,
        "log_axis": use_log,
        "disjoint": disjoint,
        "profile": {"values": grid.tolist(), "chi2": prof.tolist()},
        "cut": float(cut),
    }


def scale_factor(chi2_min: float, dof: int) -> float:
    """S^2 = max(1, chi2_min / dof): when the best point does not fit (chi2/dof >> 1),
    the scatter says the errors (or the model) are off by S, and intervals from an
    unscaled delta-chi2 would be too narrow; the scaled ones multiply delta by S^2
    (the Particle Data Group's prescription for inconsistent measurements)."""
    return max(1.0, chi2_min / dof) if dof > 0 else 1.0


def summarize_fit(
    table_values: dict[str, np.ndarray], chi2: np.ndarray, level: float = DEFAULT_LEVEL
) -> dict[str, Any]:
    """Best region and per-parameter intervals of a chi2 table."""
    free = free_parameters(table_values)
    region = best_region(chi2, len(free), level)
    intervals = {k: parameter_interval(table_values[k], chi2, level) for k in free}
    return {"free_parameters": free, "region": region, "intervals": intervals}


def is_finite(x: Any) -> bool:
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)
