"""Shared pieces of the wave analysis: options, fluctuations, blocks, fan filter, and
the record of one wave measured by one method (:class:`Wave`).

Used by :mod:`.xcorr` (space-time correlation), :mod:`.spectral` (2-D Fourier) and
:mod:`.waves` (both, with block statistics), and by :mod:`.character`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from granwaves.analysis import direction_of
from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.stats import autocorrelation_time


class NotEnoughData(InputError):
    """The record is too short (or has too few bins) for a wave speed with an error."""


@dataclass(frozen=True)
class WaveOptions:
    """Tuning of the wave analysis (defaults suit the paper's tube)."""

    n_blocks: int = 8
    min_block: int = 32  # samples per block
    max_bins_per_sample: float = 1.0  # aliasing guard
    max_lag: int = 128  # samples, longest lag of the full-record correlation
    upsample: int = 16  # sub-bin interpolation factor of the correlation
    fourier_pad: int = 4  # zero-padding factor in time (sub-bin frequencies)
    secondary_fraction: float = 0.05  # weaker waves kept if >= this fraction of the dominant
    min_support: float = 0.5  # fraction of blocks in which a wave must be found
    ridge_support: float = 0.5  # fraction of lags on which a correlation ridge is a local max
    fourier_snr: float = 12.0  # full-record spectral peak threshold (x noise floor)
    single_method_fraction: float = 0.25  # a wave seen by one method only must be this strong


@dataclass
class Candidate:
    """A wave found on the whole record by one method, before the block statistics."""

    speed: float
    strength: float
    support: float = 1.0
    width: float = math.nan  # half width of the peak in speed


def density_fluctuations(fields: Fields) -> tuple[np.ndarray, str]:
    """Density fluctuations dn(t, y) used by both methods, and the detrending applied.

    A periodic tube is translation invariant: only the spatial mean of each sample is
    removed (a slow wave must not be subtracted with a time-mean profile). Otherwise
    (hopper, open boundary) each bin's mean and linear trend in time (an open tube
    drains) are removed and each bin is scaled by its standard deviation, so narrow,
    noisy bins do not dominate.
    """
    n = fields.density
    if fields.translation_invariant:
        return n - n.mean(axis=1, keepdims=True), "spatial mean"
    t = np.linspace(-1.0, 1.0, n.shape[0])[:, None]
    x = n - n.mean(axis=0, keepdims=True)
    if n.shape[0] > 2:
        x = x - t * (t * x).sum(axis=0, keepdims=True) / (t * t).sum()
    sd = x.std(axis=0, keepdims=True)
    x = np.where(sd > 0, x / np.where(sd > 0, sd, 1.0), 0.0)
    return x, "bin mean and linear trend, standardised"


def pattern_tau(x: np.ndarray, modes: int = 3) -> float:
    """Lifetime (samples) of the density pattern: the integrated autocorrelation time of
    the amplitudes |dn_k(t)| of the ``modes`` strongest spatial Fourier modes (k > 0),
    weighted by their power. Clusters that live long keep their amplitude long; the
    phase (the pattern moving) does not enter. The log amplitudes are detrended
    linearly first: a growing (or decaying) contrast is a trend, not a correlation."""

    if x.shape[1] < 2:
        return 0.5
    amp = np.abs(np.fft.rfft(x, axis=1)[:, 1:])
    power = (amp**2).mean(axis=0)
    if not np.any(power > 0):
        return 0.5
    top = np.argsort(power)[::-1][:modes]
    t = np.arange(amp.shape[0], dtype=float)
    taus = []
    for k in top:
        y = np.log(amp[:, k] + 1e-12 * amp[:, k].max() + 1e-300)
        if y.size > 2:
            y = y - np.polyval(np.polyfit(t, y, 1), t)
        taus.append(autocorrelation_time(y))
    return float(np.average(taus, weights=power[top]))


def merge_blocks(estimates: list[float], group: int) -> list[float]:
    """Means of ``group`` consecutive block estimates (NaN-aware): longer blocks."""
    if group <= 1:
        return list(estimates)
    out = []
    for i in range(0, len(estimates) - group + 1, group):
        seg = [e for e in estimates[i : i + group] if np.isfinite(e)]
        out.append(float(np.mean(seg)) if seg else math.nan)
    return out


def parabolic_peak(y0: float, y1: float, y2: float) -> tuple[float, float]:
    """Offset (in grid steps, within [-0.5, 0.5]) and height of the parabola's vertex."""
    den = y0 - 2.0 * y1 + y2
    if den >= 0 or not np.isfinite(den):
        return 0.0, y1
    off = float(np.clip(0.5 * (y0 - y2) / den, -0.5, 0.5))
    return off, y1 - 0.25 * (y0 - y2) * off


def local_maxima(y: np.ndarray) -> np.ndarray:
    """Indices of strict interior local maxima of a 1-D array (NaN never a maximum)."""
    if y.size < 3:
        return np.array([], dtype=int)
    mid = y[1:-1]
    ok = (mid > y[:-2]) & (mid >= y[2:]) & np.isfinite(mid)
    return np.nonzero(ok)[0] + 1


def fan_filter(
    x: np.ndarray, dt: float, dy: float, lo: float, hi: float, taper: float
) -> np.ndarray:
    """Keep the part of dn whose phase velocity -omega/k lies in (lo, hi) (cm/s).

    Used to isolate one wave when several travel at once; the edges are smoothed over
    +-``taper`` cm/s and the record is zero-padded to twice its length (no wrap in time).
    """
    nt, nb = x.shape
    f = np.fft.fft2(x, s=(2 * nt, nb))
    omega = 2 * np.pi * np.fft.fftfreq(2 * nt, d=dt)[:, None]
    k = 2 * np.pi * np.fft.fftfreq(nb, d=dy)[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(k != 0, -omega / np.where(k != 0, k, 1.0), np.nan)

    def step(z: np.ndarray) -> np.ndarray:
        return 0.5 * (1.0 + np.tanh(z))

    w = np.ones_like(c)
    if np.isfinite(lo):
        w = w * step((c - lo) / taper)
    if np.isfinite(hi):
        w = w * step((hi - c) / taper)
    w = np.where(np.isfinite(c), w, 0.0)
    return np.fft.ifft2(f * w).real[:nt]


def fan_bands(speeds: list[float]) -> list[tuple[float, float, float]]:
    """(lo, hi, taper) for each wave: midpoints to its neighbours in speed."""
    order = sorted(speeds)
    out = []
    for c in speeds:
        i = order.index(c)
        lo = 0.5 * (order[i - 1] + c) if i > 0 else -math.inf
        hi = 0.5 * (order[i + 1] + c) if i < len(order) - 1 else math.inf
        gaps = [abs(c - d) for d in order if d != c]
        out.append((lo, hi, 0.05 * min(gaps) if gaps else 1.0))
    return out


def block_windows(speeds: list[float], base: float) -> list[float]:
    """Search half-window for each wave: ``base``, but at most half the gap to the next."""
    out = []
    for i, c in enumerate(speeds):
        gaps = [abs(c - d) for j, d in enumerate(speeds) if j != i]
        out.append(min([base] + [0.5 * g for g in gaps]))
    return out


@dataclass
class Wave:
    """One wave measured by one method."""

    method: str
    speed: float | None  # cm/s, lab frame; None if aliased
    stderr: float | None
    full_record_speed: float
    strength: float  # xcorr: normalised correlation on the ridge; fourier: power fraction
    support: float  # fraction of blocks in which it was found
    n_blocks: int
    block_speeds: list[float]
    bins_per_sample: float
    aliased: bool = False
    note: str = ""

    @property
    def direction(self) -> str:
        # the reported speed's sign (the block mean), not the full-record fit's: a slow
        # wave's two can differ in sign, and "up" must mean speed > 0 everywhere

        return direction_of(self.speed if self.speed is not None else self.full_record_speed)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["direction"] = self.direction
        return d
