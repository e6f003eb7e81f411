"""The static-friction regimes of the paper's tube, and its stagnant zones.

Section "Waves with static friction" finds three behaviours as mu_wp changes:
(1) mu_wp >= 1.0: the particles "eventually form static column(s)"; (2) mu_wp <= 0.6:
they "constantly increase their speeds" (no steady state within the run); (3) in
between, a steady state "where density waves travel with almost constant
velocities". :func:`flow_regime` makes that call from the centre-of-mass velocity
v_cm(t) of the fields and its acceleration with an error (residuals' autocorrelation
time, :mod:`granwaves.stats`): *steady* only when dv/dt is zero within 3 errors and
the error is small enough to tell (3 sigma below ``accel_fraction`` g), *accelerating*
when it is significantly non-zero, *static* when the column has stopped, otherwise
*undetermined*; a run whose contacts are meaningless (:mod:`.validity`) is *invalid*;
:func:`stagnant_zones` finds dense bins at near-zero velocity
(the zones of eq. ``eq:tubesep``) and measures their spacing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granwaves.analysis.fieldsio import Fields

STATIC = "static column"
ACCELERATING = "accelerating"
STEADY = "steady waves"
INVALID = "invalid"
UNDETERMINED = "undetermined"
REGIMES = (STEADY, ACCELERATING, STATIC, INVALID, UNDETERMINED)


@dataclass(frozen=True)
class RegimeOptions:
    stop_speed: float = 2.0  # cm/s: a column slower than this (and ...) has stopped
    stop_fraction: float = 0.05  # ... slower than this fraction of its peak speed
    tail: float = 0.5  # the acceleration is measured over this last fraction of the run
    blocks: int = 8  # block errors of the acceleration
    z: float = 3.0  # significance of the acceleration
    accel_fraction: float = 0.05  # steady needs 3 errors below this fraction of g
    dense_factor: float = 1.5  # stagnant bin: density above this times the mean ...
    slow_fraction: float = 0.2  # ... and |vy| below this times |v_cm| (or stop_speed)


def _acceleration(t: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """Least-squares slope dv/dt and its error, the residuals' correlation included:
    the OLS error times sqrt(2 tau) (tau of the residuals, in samples)."""
    from granwaves.stats import autocorrelation_time

    coef = np.polyfit(t, v, 1)
    resid = v - np.polyval(coef, t)
    n = len(t)
    sxx = float(((t - t.mean()) ** 2).sum())
    if n < 3 or sxx == 0:
        return float(coef[0]), math.inf
    s2 = float(resid @ resid) / (n - 2)
    tau = autocorrelation_time(resid)
    return float(coef[0]), math.sqrt(s2 / sxx * 2.0 * tau)


def flow_regime(fields: Fields, opts: RegimeOptions | None = None) -> dict:
    """ "static column", "accelerating", "steady waves" or "undetermined", with the figures."""
    opts = opts or RegimeOptions()
    v = fields.cm_velocity()
    ok = np.isfinite(v)
    t, v = fields.time[ok], v[ok]
    if len(v) < 4 * opts.blocks:
        return {"regime": None, "reason": f"not enough samples ({len(v)})"}
    peak = float(np.max(np.abs(v)))
    end = float(np.mean(np.abs(v[-max(1, len(v) // 10) :])))
    g = fields.gravity if fields.gravity else 981.0
    start = int(len(v) * (1 - opts.tail))
    accel, accel_err = _acceleration(t[start:], v[start:])
    speeding_up = accel * np.mean(v[start:]) > 0
    out = {
        "peak_speed": peak,
        "final_speed": end,
        "acceleration": accel,
        "acceleration_err": accel_err,
        "acceleration_over_g": accel / g,
        "acceleration_over_g_err": accel_err / g,
    }
    resolution = opts.accel_fraction * g
    if end < max(opts.stop_speed, opts.stop_fraction * peak):
        out.update(regime=STATIC, reason=f"final speed {end:.3g} cm/s of peak {peak:.3g}")
    elif abs(accel) > opts.z * accel_err:
        how = "still grows" if speeding_up else "falls"
        out.update(
            regime=ACCELERATING,
            reason=f"|v_cm| {how} at {abs(accel):.3g} +- {accel_err:.2g} cm/s^2 = "
            f"{abs(accel) / g:.3f} g",
        )
    elif opts.z * accel_err < resolution:
        out.update(
            regime=STEADY,
            reason=f"dv/dt = {accel:.3g} +- {accel_err:.2g} cm/s^2: zero within errors",
        )
    else:
        out.update(
            regime=UNDETERMINED,
            reason=f"dv/dt = {accel:.3g} +- {accel_err:.2g} cm/s^2: too uncertain to call "
            f"steady (3 errors above {opts.accel_fraction:g} g)",
        )
    return out


def _runs(mask: np.ndarray, periodic: bool) -> list[np.ndarray]:
    """Index arrays of the contiguous True runs of ``mask`` (joined across the ends if periodic)."""
    idx = np.flatnonzero(mask)
    if not len(idx):
        return []
    groups = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    if periodic and len(groups) > 1 and groups[0][0] == 0 and groups[-1][-1] == len(mask) - 1:
        groups[0] = np.concatenate([groups[-1] - len(mask), groups[0]])
        groups.pop()
    return groups


def stagnant_zones(fields: Fields, opts: RegimeOptions | None = None) -> dict:
    """Dense, nearly motionless bins per sample; their count and spacing (cm).

    A bin is stagnant when its density exceeds ``dense_factor`` times the mean and
    its |vy| is below ``slow_fraction`` |v_cm| (or ``stop_speed``). Zones are runs of
    adjacent stagnant bins; the spacing is the distance between consecutive zone
    centres (periodic), pooled over samples with at least two zones. With at most one
    zone per sample the spacing is at least L (the paper's L = 15 and 30 tubes).
    """
    opts = opts or RegimeOptions()
    n = fields.density
    mean_n = np.nanmean(n)
    v_cm = np.abs(fields.cm_velocity())
    slow = np.maximum(opts.slow_fraction * np.nan_to_num(v_cm), opts.stop_speed)[:, None]
    stagnant = (n > opts.dense_factor * mean_n) & (np.abs(np.nan_to_num(fields.vy)) < slow)
    centres = 0.5 * (fields.edges[1:] + fields.edges[:-1])
    h = float(np.mean(np.diff(fields.edges)))
    zones_per_sample, spacings = [], []
    for row in stagnant:
        runs = _runs(row, fields.periodic)
        zones_per_sample.append(len(runs))
        c = np.sort([float(np.mean(r)) * h + centres[0] for r in runs])
        if len(c) >= 2:
            d = np.diff(c)
            if fields.periodic:
                d = np.append(d, c[0] + fields.length - c[-1])
            spacings.extend(d.tolist())
    zones = np.asarray(zones_per_sample)
    return {
        "fraction_of_samples_with_zones": float(np.mean(zones > 0)) if len(zones) else 0.0,
        "mean_zones_per_sample": float(np.mean(zones)) if len(zones) else 0.0,
        "spacing": float(np.mean(spacings)) if spacings else None,
        "spacing_err": (
            float(np.std(spacings, ddof=1) / math.sqrt(len(spacings)))
            if len(spacings) > 1
            else None
        ),
        "spacing_at_least_length": not spacings,
        "theory_spacing": None,
        "theory_note": (
            "eq:tubesep needs f_xy, f_yy and the static pressure P_s, which a run does not "
            "give; granwaves theory tube computes D(p) for given values"
        ),
    }
