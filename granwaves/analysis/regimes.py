"""The static-friction regimes of the paper's tube, and its stagnant zones.

Section "Waves with static friction" finds three behaviours as mu_wp changes:
(1) mu_wp >= 1.0: the particles "eventually form static column(s)"; (2) mu_wp <= 0.6:
they "constantly increase their speeds" (no steady state within the run); (3) in
between, a steady state "where density waves travel with almost constant
velocities". :func:`flow_regime` makes that call from the centre-of-mass velocity
v_cm(t) of the fields and its acceleration with an error (residuals' autocorrelation
time, :mod:`granwaves.stats`): *steady* only when dv/dt is zero within 3 errors and
the error is small enough to tell (3 sigma below ``accel_fraction`` g), *accelerating*
when it is significantly non-zero, *static* when the column has stopped, *free fall*
when a = -g with no wall force (the paper's regime 2), *intermittent* when the flow
stops and restarts (:func:`intermittency`), otherwise *undetermined*; each with the
wall force as a fraction of the weight; a run whose contacts are meaningless
(:mod:`.validity`, the recorded overlaps) is *invalid*;
:func:`stagnant_zones` finds dense bins at near-zero velocity
(the zones of eq. ``eq:tubesep``) and measures their spacing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granwaves.fields import Fields
from granwaves.stats import autocorrelation_time

STATIC = "static column"
ACCELERATING = "accelerating"
STEADY = "steady waves"
FREE_FALL = "free fall"
INTERMITTENT = "intermittent"
INVALID = "invalid"
UNDETERMINED = "undetermined"
REGIMES = (FREE_FALL, ACCELERATING, STEADY, INTERMITTENT, STATIC, INVALID, UNDETERMINED)


@dataclass(frozen=True)
class RegimeOptions:
    stop_speed: float = 2.0  # cm/s: a column slower than this (and ...) has stopped
    stop_fraction: float = 0.05  # ... slower than this fraction of its peak speed
    tail: float = 0.5  # the acceleration is measured over this last fraction of the run
    blocks: int = 8  # block errors of the acceleration
    z: float = 3.0  # significance of the acceleration
    accel_fraction: float = 0.05  # steady needs 3 errors below this fraction of g
    free_fall_tolerance: float = 0.02  # free fall: |a/g + 1| below this (or 3 errors) ...
    free_fall_wall: float = 0.02  # ... and the walls carry less than this fraction of the weight
    min_episodes: int = 2  # intermittent: at least this many stops and as many restarts ...
    min_episode_samples: int = 3  # ... each lasting at least this many samples ...
    flow_factor: float = 5.0  # ... the restarts faster than this times stop_speed
    dense_factor: float = 1.5  # stagnant bin: density above this times the mean ...
    slow_fraction: float = 0.2  # ... and |vy| below this times |v_cm| (or stop_speed)


def _acceleration(t: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """Least-squares slope dv/dt and its error, the residuals' correlation included:
    the OLS error times sqrt(2 tau) (tau of the residuals, in samples)."""

    coef = np.polyfit(t, v, 1)
    resid = v - np.polyval(coef, t)
    n = len(t)
    sxx = float(((t - t.mean()) ** 2).sum())
    if n < 3 or sxx == 0:
        return float(coef[0]), math.inf
    s2 = float(resid @ resid) / (n - 2)
    tau = autocorrelation_time(resid)
    return float(coef[0]), math.sqrt(s2 / sxx * 2.0 * tau)


def wall_force_fraction(fields: Fields, start: int = 0) -> float | None:
    """The fraction of the weight the walls carry, sum(wall f_y) / (M g), averaged over
    the samples from ``start`` (None without the force fields). 1 = a static column
    held by its walls, 0 = no stress reaches the walls (free fall)."""
    if not fields.has_forces:
        return None
    g = fields.gravity or 981.0
    weight = np.nansum(fields.mass[start:], axis=1) * g
    fy = np.nansum(fields.wall_fy[start:], axis=1)
    ok = weight > 0
    return float(np.mean(fy[ok] / weight[ok])) if ok.any() else None


def _episodes(moving: np.ndarray, min_len: int) -> tuple[int, int]:
    """(stops, restarts): runs of False / True at least ``min_len`` long, a restart being a
    moving run that follows a stop."""
    runs, cur, n = [], bool(moving[0]), 0
    for m in moving:
        if bool(m) == cur:
            n += 1
        else:
            runs.append((cur, n))
            cur, n = bool(m), 1
    runs.append((cur, n))
    runs = [(m, k) for m, k in runs if k >= min_len]
    merged: list[bool] = []
    for m, _ in runs:
        if not merged or merged[-1] != m:
            merged.append(m)
    stops = sum(1 for m in merged if not m)
    restarts = sum(1 for a, b in zip(merged, merged[1:], strict=False) if not a and b)
    return stops, restarts


def intermittency(v: np.ndarray, opts: RegimeOptions) -> dict:
    """The stop-and-go test: |v_cm| falls below ``stop_speed`` and flows again above
    ``flow_factor * stop_speed``, at least ``min_episodes`` times each, every episode at
    least ``min_episode_samples`` samples (between the two thresholds a sample keeps the
    state it had: hysteresis, so noise around one threshold is not an episode). A steady
    flow (never below stop_speed), a static column (never flowing again) or a fall
    (stops at most once, at the start) fails it."""
    speed = np.abs(v)
    state = np.empty(len(speed), bool)
    moving = bool(speed[0] > opts.stop_speed)
    for k, s in enumerate(speed):
        if s < opts.stop_speed:
            moving = False
        elif s > opts.flow_factor * opts.stop_speed:
            moving = True
        state[k] = moving
    stops, restarts = _episodes(state, opts.min_episode_samples)
    return {
        "stops": stops,
        "restarts": restarts,
        "stopped_fraction": float(np.mean(~state)),
        "intermittent": stops >= opts.min_episodes and restarts >= opts.min_episodes,
    }


def flow_regime(fields: Fields, opts: RegimeOptions | None = None) -> dict:
    """The regime of a run's v_cm(t) and wall force, in this order: "static column" (it has
    stopped), "free fall" (a/g = -1 within the tolerance and the walls carry almost none
    of the weight: the paper's regime 2, "constantly increase their speeds"),
    "intermittent" (the stop-and-go test of :func:`intermittency`), "accelerating"
    (|dv/dt| significantly non-zero, with wall force), "steady waves" (zero within 3
    errors, the errors small enough to tell), else "undetermined"; with the figures,
    ``wall_force_fraction`` among them."""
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
    wall = wall_force_fraction(fields, start)
    inter = intermittency(v[start:], opts)
    out.update(wall_force_fraction=wall, intermittency=inter)
    falls = abs(accel / g + 1.0) < max(opts.free_fall_tolerance, opts.z * accel_err / g)
    if end < max(opts.stop_speed, opts.stop_fraction * peak):
        out.update(regime=STATIC, reason=f"final speed {end:.3g} cm/s of peak {peak:.3g}")
    elif falls and (wall is None or abs(wall) < opts.free_fall_wall):
        wall_text = "no wall force recorded" if wall is None else f"walls carry {wall:.1%}"
        out.update(
            regime=FREE_FALL,
            reason=f"a/g = {accel / g:.4f} +- {accel_err / g:.2g}, {wall_text} of the weight",
        )
    elif inter["intermittent"]:
        out.update(
            regime=INTERMITTENT,
            reason=f"{inter['stops']} stops and {inter['restarts']} restarts of |v_cm| "
            f"(< {opts.stop_speed:g} then > {opts.flow_factor * opts.stop_speed:g} cm/s); "
            f"stopped {inter['stopped_fraction']:.0%} of the time",
        )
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
