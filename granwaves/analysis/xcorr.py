"""Method 1, ``xcorr``: the space-time correlation of the density and its ridges.

``C(s, tau) = <dn(y, t) dn(y + s, t + tau)>`` by FFTs (periodic wrap in s for periodic
runs, band-limited sub-bin interpolation), normalised by its lag-0 variance; the slant
stack ``R(c) = mean_tau C(c tau, tau)`` peaks at every wave speed c, found one after
another by removing each found wave (fan filter), and refined per time block by
tracking the ridge (peak shift against lag).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granwaves.analysis.wavecore import (
    Candidate,
    WaveOptions,
    fan_filter,
    local_maxima,
    parabolic_peak,
)


@dataclass
class CorrelationMap:
    """Normalised space-time correlation rho[tau, j] at shifts ``s = j / upsample`` bins."""

    rho: np.ndarray  # (n_lags + 1, n_shift)
    shifts: np.ndarray  # bins; periodic: [0, nb); open: [-(nb-1), nb-1]
    periodic: bool
    nb: int
    upsample: int
    variance: float


def correlation_map(x: np.ndarray, periodic: bool, max_lag: int, upsample: int) -> CorrelationMap:
    """C(s, tau) / C(0, 0) for tau = 0..max_lag via FFTs (linear in time, periodic in s)."""
    nt, nb = x.shape
    max_lag = int(min(max_lag, nt - 1))
    norm = (nt - np.arange(max_lag + 1))[:, None].astype(float)
    if periodic:
        f = np.fft.rfft(x, axis=1)  # (nt, nk)
        g = np.fft.fft(f, n=2 * nt, axis=0)
        ck = np.fft.ifft(np.conj(g) * g, axis=0)[: max_lag + 1] / norm  # sum_t conj(F_t) F_t+tau
        if nb % 2 == 0:
            ck[:, -1] *= 0.5  # the Nyquist term is shared by +k and -k
        m = upsample * nb
        c = np.fft.irfft(ck, n=m, axis=1) * (m / nb**2)
        shifts = np.arange(m) / upsample
    else:
        # linear correlation in s (zero padding), normalised by the overlap nb - |s|
        f = np.fft.fft(x, n=2 * nb, axis=1)
        g = np.fft.fft(f, n=2 * nt, axis=0)
        cs = np.fft.ifft(np.fft.ifft(np.conj(g) * g, axis=0)[: max_lag + 1], axis=1).real
        lag_s = np.r_[np.arange(nb), np.arange(-nb + 1, 0)]
        cs = cs[:, np.r_[0:nb, nb + 1 : 2 * nb]]
        order = np.argsort(lag_s)
        lag_s = lag_s[order]
        cs = cs[:, order] / norm / (nb - np.abs(lag_s))[None, :]
        # an open tube shows a feature over at most half its length: beyond that the
        # overlap is a few bins and the correlation mostly noise
        near = np.abs(lag_s) <= nb // 2 + 1
        lag_s, cs = lag_s[near], cs[:, near]
        # lazy: scipy.interpolate +355 ms at import (bench_imports.py)
        from scipy.interpolate import CubicSpline

        shifts = np.arange(lag_s[0] * upsample, lag_s[-1] * upsample + 1) / upsample
        c = CubicSpline(lag_s, cs, axis=1)(shifts)
    var = float(c[0, 0] if periodic else c[0, np.argmin(np.abs(shifts))])
    rho = c / var if var > 0 else np.zeros_like(c)
    return CorrelationMap(rho, shifts, periodic, nb, upsample, var)


def _ridge_positions(cmap: CorrelationMap, speeds: np.ndarray, lags: np.ndarray, scale: float):
    """Shift (bins) of the line s = c tau for each speed and lag; scale = dt / dy."""
    return speeds[:, None] * lags[None, :] * scale


def slant_stack(
    cmap: CorrelationMap, speeds: np.ndarray, lags: np.ndarray, scale: float
) -> np.ndarray:
    """R(c) = mean over ``lags`` of rho(c tau dt / dy, tau), linear interpolation in s."""
    pos = _ridge_positions(cmap, speeds, lags, scale)
    u = cmap.upsample
    if cmap.periodic:
        m = cmap.rho.shape[1]
        fidx = np.mod(pos * u, m)
        i0 = np.floor(fidx).astype(int) % m
        w = fidx - np.floor(fidx)
        i1 = (i0 + 1) % m
        rows = np.broadcast_to(lags[None, :], i0.shape)
        vals = (1 - w) * cmap.rho[rows, i0] + w * cmap.rho[rows, i1]
        return vals.mean(axis=1)
    fidx = (pos - cmap.shifts[0]) * u
    m = cmap.rho.shape[1]
    # an open tube shows a feature over at most half its length: each speed uses the
    # lags up to tau_c, where it has moved nb / 2 bins, skipping the first quarter
    tau_c = np.minimum(lags[-1], 0.5 * cmap.nb / np.maximum(np.abs(speeds) * scale, 1e-12))
    inside = (lags[None, :] <= tau_c[:, None]) & (lags[None, :] >= 0.25 * tau_c[:, None])
    inside &= (fidx >= 0) & (fidx <= m - 1)
    fidx = np.clip(fidx, 0, m - 1 - 1e-9)
    i0 = np.floor(fidx).astype(int)
    w = fidx - i0
    rows = np.broadcast_to(lags[None, :], i0.shape)
    vals = (1 - w) * cmap.rho[rows, i0] + w * cmap.rho[rows, np.minimum(i0 + 1, m - 1)]
    vals = np.where(inside, vals, np.nan)
    n_ok = inside.sum(axis=1)
    with np.errstate(invalid="ignore"):
        out = np.nansum(vals, axis=1) / np.where(n_ok > 0, n_ok, 1)
    return np.where(n_ok >= 3, out, np.nan)


def _ridge_support(cmap: CorrelationMap, speed: float, lags: np.ndarray, scale: float) -> float:
    """Fraction of lags where rho(., tau) has a local maximum within 0.75 bin of c tau."""
    pos = speed * lags * scale
    if not cmap.periodic:
        seen = np.abs(pos) <= 0.5 * cmap.nb
        lags, pos = lags[seen], pos[seen]
    if lags.size == 0:
        return 0.0
    rho = cmap.rho[lags]
    if cmap.periodic:
        left, right = np.roll(rho, 1, axis=1), np.roll(rho, -1, axis=1)
    else:
        left = np.pad(rho, ((0, 0), (1, 0)), constant_values=np.inf)[:, :-1]
        right = np.pad(rho, ((0, 0), (0, 1)), constant_values=np.inf)[:, 1:]
    is_max = (rho > left) & (rho >= right)
    u, m = cmap.upsample, rho.shape[1]
    half = int(0.75 * u)
    centre = np.rint((pos - cmap.shifts[0]) * u).astype(int)
    idx = centre[:, None] + np.arange(-half, half + 1)[None, :]
    idx = idx % m if cmap.periodic else np.clip(idx, 0, m - 1)
    hits = is_max[np.arange(lags.size)[:, None], idx].any(axis=1)
    return float(hits.mean())


def _lag_window(max_lag: int, periodic: bool = True) -> np.ndarray:
    """Lags used in the slant stack: skip the shortest, where all ridges overlap.

    Open tubes get all lags; :func:`slant_stack` picks a window per speed.
    """
    return np.arange(max(1, max_lag // 4) if periodic else 1, max_lag + 1)


def _refine_peak(cmap, lags, scale, c0: float, step: float) -> tuple[float, float]:
    """Maximise R(c) near c0 on a grid of step/10, then parabolic interpolation."""
    grid = c0 + step * np.linspace(-1.5, 1.5, 31)
    r = slant_stack(cmap, grid, lags, scale)
    if not np.any(np.isfinite(r)):
        return c0, math.nan
    i = int(np.nanargmax(r))
    if 0 < i < grid.size - 1 and np.all(np.isfinite(r[i - 1 : i + 2])):
        off, h = parabolic_peak(r[i - 1], r[i], r[i + 1])
        return float(grid[i] + off * (grid[1] - grid[0])), float(h)
    return float(grid[i]), float(r[i])


def _strongest_ridge(
    cmap: CorrelationMap,
    lags: np.ndarray,
    scale: float,
    c_lim: float,
    step: float,
    exclude: list[tuple[float, float]],
) -> Candidate | None:
    """The highest significant peak of the slant stack outside the ``exclude`` bands.

    The grid has ``step`` up to 4 bins per sample and 2 ``step`` beyond (only too-fast,
    flagged waves live there).
    """
    c_fine = min(c_lim, 4.0 / scale)
    fine = np.arange(-c_fine, c_fine + step, step)
    coarse = np.arange(c_fine + 2 * step, c_lim + 2 * step, 2 * step)
    speeds = np.concatenate([-coarse[::-1], fine, coarse])
    r = slant_stack(cmap, speeds, lags, scale)
    base, noise = _background(r)
    threshold = base + max(5.0 * noise, 0.01)
    peaks = local_maxima(np.where(np.isfinite(r), r, -np.inf))
    for i in peaks[np.argsort(r[peaks])[::-1]]:
        if r[i] < threshold:
            return None
        if any(lo <= speeds[i] <= hi for lo, hi in exclude):
            continue
        c, h = _refine_peak(cmap, lags, scale, float(speeds[i]), 2 * step)
        return Candidate(c, h, _ridge_support(cmap, c, lags, scale), _peak_half_width(speeds, r, i))
    return None


def xcorr_detect(
    x: np.ndarray, dt: float, dy: float, periodic: bool, opts: WaveOptions, max_waves: int = 4
) -> tuple[list[Candidate], CorrelationMap, np.ndarray]:
    """All significant ridges of the full-record correlation, strongest first.

    Detection by successive removal ("CLEAN" in phase velocity): after each ridge is
    found, the part of dn travelling within a few peak widths of its speed is removed
    (:func:`fan_filter`) and the next ridge is sought in what is left, so the images
    of a strong wave and the crossings of two ridges are not mistaken for waves.
    """
    nt, nb = x.shape
    max_lag = int(min(opts.max_lag, nt // 2))
    lags = _lag_window(max_lag, periodic)
    scale = dt / dy
    c_lim = 0.5 * nb * dy / dt  # half the tube per sample: beyond that, the wrap is ambiguous
    step = 0.5 * dy / (max_lag * dt)
    resolution = 2 * np.pi / (nt * dt) / (2 * np.pi / (nb * dy))  # 1 frequency bin at k1
    cmap0 = correlation_map(x, periodic, max_lag, opts.upsample)
    residual, cmap = x, cmap0
    found: list[Candidate] = []
    exclude: list[tuple[float, float]] = []
    for _ in range(max_waves):
        cand = _strongest_ridge(cmap, lags, scale, c_lim, step, exclude)
        if cand is None:
            break
        cand.strength *= cmap.variance / cmap0.variance  # relative to the whole record
        if found and (
            cand.strength < opts.secondary_fraction * found[0].strength
            or cand.support < opts.ridge_support
            or any(_sampling_ghost(cand.speed, f.speed, dt, dy, nb) for f in found)
        ):
            break
        found.append(cand)
        half = max(3.0 * cand.width, 3.0 * resolution)
        exclude.append((cand.speed - 1.5 * half, cand.speed + 1.5 * half))
        residual = residual - fan_filter(
            residual, dt, dy, cand.speed - half, cand.speed + half, 0.1 * half
        )
        cmap = correlation_map(residual, periodic, max_lag, opts.upsample)
        if cmap.variance <= 0:
            break
    return found, cmap0, lags


def _background(r: np.ndarray) -> tuple[float, float]:
    """Median and robust standard deviation (1.4826 MAD) of a slant stack R(c)."""
    r = r[np.isfinite(r)]
    if r.size == 0:
        return 0.0, math.inf
    med = float(np.median(r))
    return med, float(1.4826 * np.median(np.abs(r - med)))


def _sampling_ghost(c: float, c_true: float, dt: float, dy: float, nb: int) -> bool:
    """True if the line s = c tau meets the ridge of ``c_true`` on every q-th lag (q <= 4).

    In a periodic tube of nb bins, speeds differing by nb dy / (q dt) x integer coincide
    every q samples: these are images of the sampling, not waves.
    """
    for q in range(1, 5):
        d = (c - c_true) * q * dt / dy
        wraps = round(d / nb)
        if wraps != 0 and abs(d - nb * wraps) < 1.0:
            return True
    return False


def _peak_half_width(x: np.ndarray, y: np.ndarray, i: int) -> float:
    """Half width at half maximum of the peak of y at index i (in units of x)."""
    half = 0.5 * y[i]
    lo = i
    while lo > 0 and np.isfinite(y[lo - 1]) and y[lo - 1] > half:
        lo -= 1
    hi = i
    while hi < y.size - 1 and np.isfinite(y[hi + 1]) and y[hi + 1] > half:
        hi += 1
    return max(0.5 * float(x[hi] - x[lo]), float(x[1] - x[0]))


def xcorr_block_speed(
    x: np.ndarray, dt: float, dy: float, periodic: bool, c0: float, window: float, opts
) -> float:
    """Speed of the ridge nearest ``c0`` (within +-window) in one block; NaN if absent."""
    nt, nb = x.shape
    max_lag = int(min(opts.max_lag, nt // 2))
    if max_lag < 4:
        return math.nan
    cmap = correlation_map(x, periodic, max_lag, opts.upsample)
    lags = _lag_window(max_lag, periodic)
    scale = dt / dy
    grid = c0 + window * np.linspace(-1.0, 1.0, 81)
    r = slant_stack(cmap, grid, lags, scale)
    if not np.any(np.isfinite(r)):
        return math.nan
    i = int(np.nanargmax(r))
    if i == 0 or i == grid.size - 1 or not np.all(np.isfinite(r[i - 1 : i + 2])):
        return math.nan  # no interior maximum: the ridge is not there in this block
    c_lim = 0.5 * nb * dy / dt
    base, noise = _background(slant_stack(cmap, np.linspace(-c_lim, c_lim, 401), lags, scale))
    if r[i] < base + 3.0 * noise:
        return math.nan
    c, _ = _refine_peak(cmap, lags, scale, float(grid[i]), 2 * (grid[1] - grid[0]))
    return _ridge_fit(cmap, c, _lag_window(max_lag, True), scale)


def _ridge_fit(cmap: CorrelationMap, c0: float, lags: np.ndarray, scale: float) -> float:
    """Refine a speed by tracking the ridge: the peak shift s*(tau) of rho(., tau)
    within 1 bin of ``c0 tau`` (parabolic sub-grid), fitted by s* = c tau (through 0).

    Unlike the slant stack this does not average different sets of lags for different
    speeds (an open tube shows a fast wave over fewer lags). NaN if the ridge is lost
    on more than half the lags.
    """
    u, m = cmap.upsample, cmap.rho.shape[1]
    pred = c0 * lags * scale
    if not cmap.periodic:
        seen = np.abs(pred) <= 0.5 * cmap.nb - 1.0
        lags, pred = lags[seen], pred[seen]
    if lags.size < 4:
        return math.nan
    offsets = np.arange(-u, u + 1)  # +-1 bin
    base = np.rint((pred - cmap.shifts[0]) * u).astype(int)
    idx = base[:, None] + offsets[None, :]
    if cmap.periodic:
        idx %= m
    else:
        idx = np.clip(idx, 0, m - 1)
    rows = cmap.rho[lags[:, None], idx]
    j = np.argmax(rows, axis=1)
    ok = (j > 0) & (j < offsets.size - 1)
    if ok.sum() < max(4, lags.size // 2):
        return math.nan
    r = np.arange(lags.size)[ok]
    jj = j[ok]
    y0, y1, y2 = rows[r, jj - 1], rows[r, jj], rows[r, jj + 1]
    den = y0 - 2 * y1 + y2
    off = np.where(den < 0, 0.5 * (y0 - y2) / np.where(den < 0, den, -1.0), 0.0)
    shift = (base[ok] + offsets[jj] + np.clip(off, -0.5, 0.5)) / u + cmap.shifts[0]
    tau = lags[ok].astype(float)
    return float((tau * shift).sum() / (tau * tau).sum() / scale)
