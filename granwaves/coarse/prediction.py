"""The theory's prediction from measured closures (issue 26, item 5).

With the closures of :mod:`granwaves.coarse.closures` at a point's mean density rho0,
:mod:`granwaves.theory.measured` gives the uniform flow V0 (f(rho0, V0) = rho0 g W,
the balance of eq. ``eq:terminal``), the kinetic-wave speed J'(rho0) of eq.
``eq:rekvel`` from the friction law, the same speed read off the measured flux-density
relation dJ/drho (eq. ``eq:kvel`` for small fluctuations), and the growth rate of the
generalised eq. ``eq:omega`` over the tube's wavenumbers 2 pi / L ... 2 pi / (1 cm).
Each number's error is the delete-one jackknife over the closure's replicates:
the quantity is recomputed with each jackknife law.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from granwaves.coarse.closures import Closures
from granwaves.theory.laws import MeasuredClosure, jackknife_error
from granwaves.theory.measured import growth, uniform_flow

#: shortest wavelength of the stability band (cm): the binned fields' 1 cm, 5 diameters
SHORTEST_WAVELENGTH = 1.0


@dataclass(frozen=True)
class Estimate:
    """A value with its jackknife standard error and the replicates it came from."""

    value: float
    err: float
    n: int

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Prediction:
    """The theory's numbers for one point (cgs; V and speeds negative downward)."""

    rho0: float
    uniform_velocity: Estimate  # V0
    kinetic_speed: Estimate  # J'(rho0) from f(rho, V)
    flux_slope: Estimate  # dJ/drho of the measured J(rho)
    sound_speed: Estimate  # sqrt(d sigma / d rho) at (rho0, V0)
    max_growth: Estimate  # 1/s, largest Im omega of eq:omega (generalised)
    k_at_max: float
    branch_at_max: str
    inside_measured_range: bool
    balance: Estimate  # <f> / (rho0 g W) over the cells at rho0 (no fit): 1 = balanced
    v_searched: tuple[float, float]  # the velocities measured at rho0 (the root's range)

    def as_dict(self) -> dict:
        d = asdict(self)
        return d


def _estimate(fn: Callable[[int | None], float], n_jack: int) -> Estimate:
    value = fn(None)
    jack = [fn(i) for i in range(n_jack)]
    good = [x for x in jack if math.isfinite(x)]
    ok = math.isfinite(value) and len(good) == n_jack and n_jack >= 2
    err = float(jackknife_error(good)) if ok else math.nan
    return Estimate(float(value), err, n_jack)


def _law(c: MeasuredClosure, i: int | None):
    return c.law if i is None else c.jackknife[i]


def wavenumbers(length: float, n: int = 200) -> np.ndarray:
    """2 pi / L ... 2 pi / SHORTEST_WAVELENGTH (the periodic tube's modes and between)."""
    return np.linspace(2 * np.pi / length, 2 * np.pi / SHORTEST_WAVELENGTH, n)


def _cell_index(closures: Closures, rho0: float) -> int:
    return int(np.argmin(np.abs(closures.rho_centres - rho0)))


def measured_velocities(closures: Closures, rho0: float, W: float = 1.0, g: float = 981.0):
    """Where the uniform flow is searched: the V range of the cells at rho0 holding enough
    samples, if those cells *straddle* the weight (some cell's friction two errors above
    rho0 g W and some two below: the data themselves cross the balance); otherwise
    (NaN, NaN): the measured states at rho0 do not balance, and the fit is not trusted
    to (its extrapolation at the edge of the data finds spurious roots)."""
    i = _cell_index(closures, rho0)
    mean, err, _ = closures.cell_table("f")
    full = np.isfinite(mean[i]) & np.isfinite(err[i])
    if not full.any():
        return (math.nan, math.nan)
    weight = closures.rho_centres[i] * g * W
    above = np.any(mean[i, full] - 2 * err[i, full] > weight)
    below = np.any(mean[i, full] + 2 * err[i, full] < weight)
    if not (above and below):
        return (math.nan, math.nan)
    v = closures.v_centres[full]
    return (float(v.min()), float(v.max()))


def balance(closures: Closures, rho0: float, W: float, g: float) -> Estimate:
    """<f> / (rho0 g W) of the samples in the density cell of ``rho0`` (all V), with the
    error between replicates: below 1, the states at that density accelerate."""
    mean, err, _ = closures.cell_table("f", marginal=True)
    i = _cell_index(closures, rho0)
    weight = closures.rho_centres[i] * g * W
    return Estimate(float(mean[i] / weight), float(err[i] / weight), closures.n_replicates)


def predict(closures: Closures, rho0: float, W: float, g: float, length: float) -> Prediction:
    """The prediction at ``rho0`` (module docstring)."""
    fr, st, fl = closures.friction, closures.stress, closures.flux
    n_jack = len(fr.jackknife)
    k = wavenumbers(length)
    v_range = measured_velocities(closures, rho0, W, g)

    def flow(i):
        return uniform_flow(rho0, _law(fr, i), _law(st, i), W, g, v_range)

    flows = {i: flow(i) for i in [None, *range(n_jack)]}
    g0 = growth(flows[None], k)

    def max_growth(i):
        return growth(flows[i], k).max_growth

    lo, hi = fr.rho_range
    return Prediction(
        rho0=rho0,
        uniform_velocity=_estimate(lambda i: flows[i].v0, n_jack),
        kinetic_speed=_estimate(lambda i: flows[i].kinetic_speed, n_jack),
        flux_slope=_estimate(lambda i: float(_law(fl, i).d_rho(rho0)), n_jack),
        sound_speed=_estimate(lambda i: flows[i].sound_speed, n_jack),
        max_growth=_estimate(max_growth, n_jack),
        k_at_max=g0.k_at_max,
        branch_at_max=g0.branch,
        inside_measured_range=bool(lo <= rho0 <= hi),
        balance=balance(closures, rho0, W, g),
        v_searched=v_range,
    )


def curves(closures: Closures, rho: np.ndarray, W: float, g: float) -> dict[str, np.ndarray]:
    """V0(rho) and J'(rho) from the friction law, dJ/drho of the flux law, each with its
    jackknife error, on the densities ``rho`` (for the pictures)."""
    fr, st, fl = closures.friction, closures.stress, closures.flux
    n_jack = len(fr.jackknife)
    out: dict[str, list] = {"V0": [], "V0_err": [], "Jp": [], "Jp_err": [], "dJ": [], "dJ_err": []}
    for r in rho:
        v_range = measured_velocities(closures, r, W, g)

        def fl_i(i, r=r, vr=v_range):
            return uniform_flow(r, _law(fr, i), _law(st, i), W, g, vr)

        flows = {i: fl_i(i) for i in [None, *range(n_jack)]}
        for key, fn in (
            ("V0", lambda i, fs=flows: fs[i].v0),
            ("Jp", lambda i, fs=flows: fs[i].kinetic_speed),
            ("dJ", lambda i, r=r: float(_law(fl, i).d_rho(r))),
        ):
            e = _estimate(fn, n_jack)
            out[key].append(e.value)
            out[f"{key}_err"].append(e.err)
    return {k: np.asarray(v) for k, v in out.items()}


@dataclass(frozen=True)
class ContinuumRun:
    """The continuum run from one DEM run's CG state at the start of its steady record,
    and the DEM over the same span, measured alike (every ``lag_s``)."""

    t0: float
    span: float
    continuum_speed: float  # median pattern speed (cm/s)
    dem_speed: float
    continuum_contrast: float  # std/mean of rho at the end of the span
    dem_contrast: float  # mean over the span
    clipped_fraction: float
    rho: np.ndarray  # continuum snapshots (for the picture)
    dem_rho: np.ndarray
    failure: str = ""  # why the continuum stopped (empty: it ran the span)


def continuum_run(
    ds, closures: Closures, W: float, g: float, skip: float = 0.1, span: float = 2.0,
    lag_s: float = 0.05, stride: int = 2,
) -> ContinuumRun:  # fmt: skip
    """:func:`granwaves.theory.closure_continuum.evolve` from the CG density and velocity
    of the first frame of the steady record (every ``stride``-th grid point), with the
    point's central closures, for ``span`` seconds (at most the rest of the record)."""
    # lazy: granwaves.theory.closure_continuum +2.58 ms at import (bench_imports.py)
    from granwaves.theory.closure_continuum import (
        ClosureFlow,
        ContinuumBlowUp,
        contrast,
        evolve,
        pattern_speed,
    )

    time = ds["time"].values
    i0 = int(np.floor(skip * time.size))
    dt = float(time[1] - time[0])
    span = min(span, float(time[-1] - time[i0]))
    every = max(1, int(round(lag_s / dt)))
    y = ds["y"].values[::stride]
    dy = float(y[1] - y[0])
    length = dy * y.size
    rho0 = ds["density"].values[i0, ::stride]
    v0 = ds["velocity_y"].values[i0, ::stride]
    fr = closures.friction
    flow = ClosureFlow(fr, closures.stress, W, g, fr.rho_range, fr.v_range)
    n_frames = int(round(span / (every * dt))) + 1
    dem = ds["density"].values[i0 : i0 + n_frames * every : every, ::stride]
    try:
        ev = evolve(rho0, v0, length, flow, span, every * dt)
    except ContinuumBlowUp as exc:
        nan = math.nan
        empty = np.empty((0, rho0.size))
        dem_speed = float(np.median(pattern_speed(dem, dy, every * dt)))
        return ContinuumRun(float(time[i0]), span, nan, dem_speed, nan,
                            float(np.mean(contrast(dem))), nan, empty, dem, str(exc))  # fmt: skip
    dem = dem[: ev.time.size]
    settle = max(1, ev.time.size // 10)  # the first tenth: the continuum's own transient
    return ContinuumRun(
        t0=float(time[i0]),
        span=span,
        continuum_speed=float(np.median(pattern_speed(ev.rho[settle:], dy, every * dt))),
        dem_speed=float(np.median(pattern_speed(dem[settle:], dy, every * dt))),
        continuum_contrast=float(contrast(ev.rho)[-1]),
        dem_contrast=float(np.mean(contrast(dem))),
        clipped_fraction=ev.clipped_fraction,
        rho=ev.rho,
        dem_rho=dem,
    )
