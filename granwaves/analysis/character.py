"""Kinetic or dynamic? The paper's criteria, measured per wave.

Section "Dynamic and kinetic waves": a kinetic wave (eq. ``eq:kvel``) only carries
existing fluctuations, so its density contrast does not grow, and particles are slow
in dense regions (the tube's Fig. ``fig:mdtube``: density-velocity correlation). A
dynamic wave is an instability (eq. ``eq:wk``, Im omega > 0): its contrast grows, and
in the paper's hoppers it shows no such correlation.

For each wave (isolated by a fan filter in phase velocity when several travel at once):

* ``correlation``: Pearson coefficient of dn and du, u the velocity along the mean
  flow ("speed"; du = vy fluctuation times the sign of the mean vy, each sample's
  centre-of-mass velocity removed as in the paper), with a block error;
* ``growth_rate``: sigma of contrast ~ exp(sigma t), from the coherent variance
  <dn(y, t) dn(y + c dt, t + dt)> per time block (sample noise, independent from one
  sample to the next, drops out), fitted by least squares in log;
* ``verdict``: "kinetic" (anticorrelated, not growing), "dynamic" (growing, not
  anticorrelated) or "undetermined", with the reasons.

Also reported: the regression slope d vy / d n against (c - <vy>) / <n>, the slope that
mass conservation (eq. ``eq:mass``) imposes on *any* steady travelling wave; a kinetic
wave satisfies it, so it checks the measured speed, not the mechanism.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from granwaves.analysis.wavecore import fan_bands, fan_filter
from granwaves.fields import Fields
from granwaves.stats import block_bounds


@dataclass(frozen=True)
class CharacterOptions:
    n_blocks: int = 8
    min_block: int = 32
    corr_threshold: float = 0.1  # |r| below this is "no correlation"
    z_threshold: float = 3.0
    growth_factor: float = 1.5  # contrast must grow by this factor over the record
    lag: int = 4  # samples between the two copies in the coherent variance


@dataclass
class Character:
    """Kinetic/dynamic diagnostics of one wave."""

    speed: float
    correlation: float
    correlation_stderr: float
    correlation_all_waves: float
    regression_slope: float  # d vy / d n of the wave component
    mass_conservation_slope: float  # (c - <vy>) / <n>
    growth_rate: float  # 1/s
    growth_rate_stderr: float
    growth_factor: float  # contrast(end) / contrast(start) from the fit
    contrast_start: float
    contrast_end: float
    verdict: str
    reasons: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)


def _fluctuations(fields: Fields) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """dn, dvy (0 where empty), occupied mask, and the flow sign (-1 for downward flow)."""
    n = fields.density
    occ = (fields.count > 0) & np.isfinite(fields.vy)
    v = np.where(occ, fields.vy, 0.0)
    w = np.where(occ, fields.count, 0.0)
    com = (w * v).sum(axis=1, keepdims=True) / np.maximum(w.sum(axis=1, keepdims=True), 1e-300)
    if fields.translation_invariant:
        dn = n - n.mean(axis=1, keepdims=True)
        dv = np.where(occ, v - com, 0.0)
    else:  # hopper / open: remove the mean profiles too
        dn = n - n.mean(axis=0, keepdims=True)
        prof = (w * v).sum(axis=0, keepdims=True) / np.maximum(w.sum(axis=0, keepdims=True), 1e-300)
        dv = np.where(occ, v - prof, 0.0)
        dv = dv - (w * dv).sum(axis=1, keepdims=True) / np.maximum(
            w.sum(axis=1, keepdims=True), 1e-300
        )
        dv = np.where(occ, dv, 0.0)
    mean_v = fields.mean_vy()
    sign = -1.0 if mean_v < 0 else 1.0
    return dn, dv, occ, sign


def _pearson(a: np.ndarray, b: np.ndarray, m: np.ndarray) -> float:
    a, b = a[m], b[m]
    if a.size < 3:
        return math.nan
    a = a - a.mean()
    b = b - b.mean()
    den = math.sqrt(float((a * a).sum() * (b * b).sum()))
    return float((a * b).sum() / den) if den > 0 else math.nan


def _shift_bins(x: np.ndarray, shift: float, periodic: bool) -> np.ndarray:
    """x(y + shift) for each row, shift in bins (Fourier shift if periodic, else linear)."""
    nb = x.shape[1]
    if periodic:
        k = np.fft.rfftfreq(nb) * 2 * np.pi
        return np.fft.irfft(np.fft.rfft(x, axis=1) * np.exp(1j * k * shift)[None, :], n=nb, axis=1)
    y = np.arange(nb) + shift
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = np.interp(y, np.arange(nb), x[i], left=np.nan, right=np.nan)
    return out


def coherent_variance(
    dn: np.ndarray, speed: float, dt: float, dy: float, periodic: bool, bounds, lag: int
) -> tuple[np.ndarray, np.ndarray]:
    """Per block: centre sample and <dn(y, t) dn(y + c lag dt, t + lag dt)>.

    Sample noise is independent from one sample to the next and drops out; ``lag`` of a
    few samples also clears the short memory the fan filter gives the noise.
    """
    nxt = _shift_bins(dn[lag:], speed * lag * dt / dy, periodic)
    prod = dn[:-lag] * nxt
    centres, values = [], []
    for a, b in bounds:
        seg = prod[a : min(b, prod.shape[0])]
        centres.append(0.5 * (a + b - 1))
        values.append(float(np.nanmean(seg)) if seg.size else math.nan)
    return np.array(centres), np.array(values)


def characterise(
    fields: Fields,
    speeds: list[float],
    opts: CharacterOptions | None = None,
) -> list[Character]:
    """Correlation, contrast growth and verdict for each wave speed in ``speeds``."""
    opts = opts or CharacterOptions()
    dn, dv, occ, sign = _fluctuations(fields)
    du = sign * dv
    dt, dy = fields.dt, fields.dy
    bounds = block_bounds(fields.nt, opts.min_block, opts.n_blocks)
    corr_all = _pearson(dn, du, occ)
    mean_v, mean_n = fields.mean_vy(), fields.mean_density()
    t_record = fields.nt * dt
    bands = fan_bands(speeds) if len(speeds) > 1 else [(-math.inf, math.inf, 1.0)]
    out = []
    for c, band in zip(speeds, bands, strict=True):
        if len(speeds) > 1:
            dn_w = fan_filter(dn, dt, dy, *band)
            du_w = fan_filter(du, dt, dy, *band)
        else:
            dn_w, du_w = dn, du
        r = _pearson(dn_w, du_w, occ)
        rb = [_pearson(dn_w[a:b], du_w[a:b], occ[a:b]) for a, b in bounds]
        rb = [x for x in rb if np.isfinite(x)]
        r_se = float(np.std(rb, ddof=1) / math.sqrt(len(rb))) if len(rb) >= 3 else math.nan
        var_n = float((dn_w[occ] ** 2).mean())
        # d vy / d n: dvy = sign * du
        slope = float((dn_w[occ] * (sign * du_w[occ])).mean()) / var_n if var_n > 0 else math.nan
        centres, var = coherent_variance(dn_w, c, dt, dy, fields.periodic, bounds, opts.lag)
        growth, growth_se, c0, c1 = _growth(centres * dt, var, t_record)
        reasons: list[str] = []
        verdict = _verdict(r, r_se, growth, growth_se, t_record, opts, reasons)
        out.append(
            Character(
                speed=c,
                correlation=r,
                correlation_stderr=r_se,
                correlation_all_waves=corr_all,
                regression_slope=slope,
                mass_conservation_slope=(c - mean_v) / mean_n if mean_n > 0 else math.nan,
                growth_rate=growth,
                growth_rate_stderr=growth_se,
                growth_factor=math.exp(growth * t_record) if np.isfinite(growth) else math.nan,
                contrast_start=c0,
                contrast_end=c1,
                verdict=verdict,
                reasons=reasons,
            )
        )
    return out


def _growth(t: np.ndarray, var: np.ndarray, t_record: float) -> tuple[float, float, float, float]:
    """Fit log variance = a + 2 sigma t over the blocks: sigma, its error, contrasts."""
    ok = np.isfinite(var) & (var > 0)
    if ok.sum() < 3:
        return math.nan, math.nan, math.nan, math.nan
    t, y = t[ok], np.log(var[ok])
    a = np.vstack([np.ones_like(t), t]).T
    coef, res, *_ = np.linalg.lstsq(a, y, rcond=None)
    dof = t.size - 2
    resid = y - a @ coef
    s2 = float(resid @ resid) / dof if dof > 0 else math.nan
    cov = s2 * np.linalg.inv(a.T @ a)
    sigma = 0.5 * float(coef[1])
    se = 0.5 * math.sqrt(float(cov[1, 1])) if np.isfinite(s2) else math.nan
    c_start = math.sqrt(math.exp(coef[0] + coef[1] * 0.0))
    c_end = math.sqrt(math.exp(coef[0] + coef[1] * t_record))
    return sigma, se, c_start, c_end


def _verdict(
    r: float,
    r_se: float,
    growth: float,
    growth_se: float,
    t_record: float,
    opts: CharacterOptions,
    reasons: list[str],
) -> str:
    anti = (
        np.isfinite(r)
        and r <= -opts.corr_threshold
        and (not np.isfinite(r_se) or r / max(r_se, 1e-300) <= -opts.z_threshold)
    )
    grows = (
        np.isfinite(growth)
        and growth > 0
        and np.isfinite(growth_se)
        and growth / max(growth_se, 1e-300) >= opts.z_threshold
        and math.exp(growth * t_record) >= opts.growth_factor
    )
    reasons.append(
        f"density-speed correlation {r:.2f} +- {r_se:.2g}: "
        + ("anticorrelated (slow where dense)" if anti else "no significant anticorrelation")
    )
    reasons.append(
        f"contrast growth rate {growth:.3g} +- {growth_se:.2g} 1/s "
        f"(x{math.exp(growth * t_record) if np.isfinite(growth) else math.nan:.3g} over the "
        "record): " + ("growing" if grows else "not growing")
    )
    if anti and not grows:
        return "kinetic"
    if grows and not anti:
        return "dynamic"
    reasons.append(
        "both criteria met: undetermined" if anti else "neither criterion met: undetermined"
    )
    return "undetermined"
