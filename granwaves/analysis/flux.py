"""The flux-density curve j(n) of the paper's section "Waves without static friction".

Per bin i and sample t the flux is ``j_i = v_i n_i``. Only bins in a steady state are
kept: the total force on the bin, wall friction plus gravity, must be below ``r``
times gravity, ``|wall_fy - m g| < r m g`` (the paper uses r = 1). ``j`` is averaged
over time for each density n (pooled over runs, as the paper pools N = 150, 225, 280,
337); error bars come from a block bootstrap over time (blocks of the flux residual's
autocorrelation time, all bins together), which also gives the band of a weighted
polynomial fit and the error of its slope dj/dn, the kinetic wave speed of eq.
``eq:kvel`` (U = dj/dn for small fluctuations).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.stats import autocorrelation_time


@dataclass(frozen=True)
class FluxOptions:
    """Settings of the flux-density analysis."""

    r: float = 1.0  # steady state: |wall + gravity| < r * gravity; math.inf keeps all bins
    force_window: int | None = None  # samples; None: the particles' residence time in a bin
    min_samples: int = 20  # a density group needs this many (sample, bin) pairs
    n_boot: int = 400
    max_degree: int = 4
    degree: int | None = None  # None: chosen by AICc among 1..max_degree
    seed: int = 12345
    n_groups: int = 30  # density groups when the bin areas differ (hoppers)


@dataclass
class FluxSamples:
    """Steady-state (density, flux) pairs of one run, with their sample index."""

    n: np.ndarray
    j: np.ndarray
    t: np.ndarray  # sample index (for the block bootstrap)
    nt: int
    kept_fraction: float
    filter_applied: bool
    mean_density: float
    label: str
    area_key: tuple[float, ...] = ()
    force_window: int = 1


def running_mean(a: np.ndarray, window: int) -> np.ndarray:
    """Centred running mean along time (axis 0); the window shrinks at the ends."""
    if window <= 1:
        return a
    half = window // 2
    c = np.cumsum(np.pad(a, ((1, 0), (0, 0))), axis=0)
    idx = np.arange(a.shape[0])
    lo = np.clip(idx - half, 0, a.shape[0])
    hi = np.clip(idx + half + 1, 0, a.shape[0])
    return (c[hi] - c[lo]) / (hi - lo)[:, None]


def residence_window(fields: Fields) -> int:
    """Samples a particle spends in a bin, dy / (|<vy>| dt), clipped to [3, 51]."""
    v = abs(fields.mean_vy())
    if not np.isfinite(v) or v == 0 or fields.nt < 2:
        return 3
    samples = fields.dy / (v * fields.dt)
    if not np.isfinite(samples):  # e.g. one sample: no sampling interval
        return 3
    return int(np.clip(round(samples), 3, 51))


def steady_mask(fields: Fields, r: float, window: int = 1) -> np.ndarray | None:
    """Bins in a steady state, ``|wall_fy - mass g| < r mass g`` (None: no force data).

    Both forces are first averaged over ``window`` samples: wall contacts are
    impulsive, and a bin without a wall contact at the sampled step has a total force
    of exactly ``m g``, on the threshold itself when r = 1. The mask is then eroded by
    the same window.
    """
    if not fields.has_forces or not fields.gravity:  # gravity 0: no weight to compare with
        return None
    weight = running_mean(fields.mass * fields.gravity, window)  # type: ignore[operator]
    wall = running_mean(fields.wall_fy, window)  # type: ignore[arg-type]
    ok = (weight > 0) & (np.abs(wall - weight) < r * weight)
    if window > 1:
        # erode: a sample counts only if its whole window is steady, so the edges of
        # an unsteady episode, half-averaged with steady neighbours, do not leak in
        ok = running_mean(ok.astype(float), window) > 1.0 - 1e-9
    return ok & (fields.count > 0)


def flux_samples(fields: Fields, opts: FluxOptions, label: str = "") -> FluxSamples:
    """The (n_i, j_i = v_i n_i) pairs of occupied bins that pass the steady-state filter."""
    n = fields.density
    j = fields.vy * n
    ok = (fields.count > 0) & np.isfinite(j)
    window = opts.force_window if opts.force_window is not None else residence_window(fields)
    mask = None if math.isinf(opts.r) else steady_mask(fields, opts.r, window)
    if mask is not None:
        ok &= mask
    t = np.broadcast_to(np.arange(fields.nt)[:, None], n.shape)
    occupied = max(1, int((fields.count > 0).sum()))
    return FluxSamples(
        n=n[ok],
        j=j[ok],
        t=t[ok],
        nt=fields.nt,
        kept_fraction=float(ok.sum()) / occupied,
        filter_applied=mask is not None,
        mean_density=fields.mean_density(),
        label=label or fields.source,
        area_key=tuple(np.round(fields.area, 9)),
        force_window=window,
    )


def density_groups(samples: Sequence[FluxSamples], n_groups: int) -> np.ndarray:
    """Edges of the density groups: one per integer count if all bins have one area."""
    keys = {s.area_key for s in samples}
    areas = {a for k in keys for a in k}
    allv = np.concatenate([s.n for s in samples])
    if len(areas) == 1:
        a = areas.pop()
        counts = np.rint(allv * a)
        return (np.arange(counts.min(), counts.max() + 2) - 0.5) / a
    lo, hi = np.percentile(allv, [0.5, 99.5])
    return np.linspace(lo, hi, n_groups + 1)


@dataclass
class PolyFit:
    """Weighted polynomial fit of J(n) with its bootstrap replicates."""

    degree: int
    coef: np.ndarray  # numpy.polynomial order (low to high), in x = n - centre
    centre: float
    boot_coef: np.ndarray  # (n_boot, degree + 1)
    chi2_dof: float
    aicc: dict[int, float]

    def value(self, n: np.ndarray | float) -> np.ndarray:
        return np.polynomial.polynomial.polyval(np.asarray(n) - self.centre, self.coef)

    def slope(self, n: np.ndarray | float) -> np.ndarray:
        d = np.polynomial.polynomial.polyder(self.coef)
        return np.polynomial.polynomial.polyval(np.asarray(n) - self.centre, d)

    def boot_values(self, n: np.ndarray) -> np.ndarray:
        x = np.asarray(n, dtype=float) - self.centre
        powers = x[None, :] ** np.arange(self.degree + 1)[:, None]
        return self.boot_coef @ powers

    def boot_slopes(self, n: np.ndarray) -> np.ndarray:
        x = np.asarray(n, dtype=float) - self.centre
        p = np.arange(1, self.degree + 1)
        powers = p[:, None] * x[None, :] ** (p - 1)[:, None]
        return self.boot_coef[:, 1:] @ powers

    @property
    def scale(self) -> float:
        """Error inflation sqrt(chi2/dof) when the fit is worse than the error bars."""
        return max(1.0, math.sqrt(self.chi2_dof)) if np.isfinite(self.chi2_dof) else 1.0


def _wls(x: np.ndarray, y: np.ndarray, w: np.ndarray, degree: int) -> np.ndarray:
    """Weighted least squares polynomial coefficients (low to high order)."""
    a = x[:, None] ** np.arange(degree + 1)[None, :]
    sw = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(a * sw[:, None], y * sw, rcond=None)
    return coef


def fit_polynomial(
    n: np.ndarray,
    j: np.ndarray,
    err: np.ndarray,
    boot_j: np.ndarray,
    centre: float,
    opts: FluxOptions,
) -> PolyFit:
    """Fit J(n) by weighted polynomials; choose the degree by AICc unless fixed."""
    x = n - centre
    w = 1.0 / err**2
    aicc: dict[int, float] = {}
    npts = n.size
    degrees = [opts.degree] if opts.degree else range(1, opts.max_degree + 1)
    for d in degrees:
        k = d + 1
        if npts - k - 1 <= 0:
            continue
        coef = _wls(x, j, w, d)
        chi2 = float((w * (j - np.polynomial.polynomial.polyval(x, coef)) ** 2).sum())
        aicc[d] = chi2 + 2 * k + 2 * k * (k + 1) / (npts - k - 1)
    if not aicc:
        raise InputError(
            f"not enough data for a flux-density fit: {npts} density groups with at least "
            f"{opts.min_samples} steady samples each"
        )
    degree = min(aicc, key=aicc.get)  # type: ignore[arg-type]
    coef = _wls(x, j, w, degree)
    chi2 = float((w * (j - np.polynomial.polynomial.polyval(x, coef)) ** 2).sum())
    dof = npts - degree - 1
    a = x[:, None] ** np.arange(degree + 1)[None, :]
    sw = np.sqrt(w)
    pinv = np.linalg.pinv(a * sw[:, None])
    boot_coef = (boot_j * sw[None, :]) @ pinv.T  # same weights, replicate data
    return PolyFit(degree, coef, centre, boot_coef, chi2 / dof if dof > 0 else math.nan, aicc)


@dataclass
class FluxDensityCurve:
    """Time-averaged flux per density group, its fit, and the slope at given densities."""

    n: np.ndarray  # group mean density
    j: np.ndarray  # group mean flux
    err: np.ndarray  # block-bootstrap standard error
    count: np.ndarray  # (sample, bin) pairs per group
    per_run: list[dict]  # each run's own curve (n, j, err, count)
    fit: PolyFit | None
    block_length: int
    filter_applied: bool
    kept_fraction: list[float]
    notes: list[str] = field(default_factory=list)
    boot: np.ndarray | None = None  # (n_boot, groups) bootstrap replicates of j

    def slope_at(self, n0: float) -> tuple[float, float]:
        """dj/dn at ``n0`` (the kinetic wave speed, eq. ``eq:kvel``) and its error."""
        if self.fit is None:
            return math.nan, math.nan
        s = float(self.fit.slope(n0))
        boot = self.fit.boot_slopes(np.array([n0]))[:, 0]
        return s, float(np.std(boot, ddof=1) * self.fit.scale)

    def slopes_by_degree(self, n0: float, max_degree: int = 4) -> dict[int, list[float]]:
        """dj/dn at ``n0`` and its bootstrap error for each polynomial degree (model check)."""
        if self.fit is None or self.boot is None:
            return {}
        out: dict[int, list[float]] = {}
        x = self.n - self.fit.centre
        sw = 1.0 / self.err
        for d in range(1, max_degree + 1):
            if self.n.size - d - 1 <= 0:
                break
            a = x[:, None] ** np.arange(d + 1)[None, :]
            pinv = np.linalg.pinv(a * sw[:, None])
            coef = pinv @ (self.j * sw)
            boot = (self.boot * sw[None, :]) @ pinv.T
            p = np.arange(1, d + 1)
            dpow = p * (n0 - self.fit.centre) ** (p - 1)
            out[d] = [float(coef[1:] @ dpow), float(np.std(boot[:, 1:] @ dpow, ddof=1))]
        return out

    def band(self, grid: np.ndarray, level: float = 0.6827) -> tuple[np.ndarray, np.ndarray]:
        """Pointwise bootstrap band of the fitted curve (``level`` central interval)."""
        assert self.fit is not None
        vals = self.fit.boot_values(grid)
        centre = self.fit.value(grid)
        lo, hi = np.percentile(vals, [50 * (1 - level), 50 * (1 + level)], axis=0)
        s = self.fit.scale
        return centre - s * (centre - lo), centre + s * (hi - centre)

    def slope_band(self, grid: np.ndarray, level: float = 0.6827):
        assert self.fit is not None
        vals = self.fit.boot_slopes(grid)
        centre = self.fit.slope(grid)
        lo, hi = np.percentile(vals, [50 * (1 - level), 50 * (1 + level)], axis=0)
        s = self.fit.scale
        return centre - s * (centre - lo), centre + s * (hi - centre)


def _group_sums(s: FluxSamples, edges: np.ndarray, block: int):
    """Per (time block, density group) sums of j, n and counts for one run."""
    g = np.digitize(s.n, edges) - 1
    ok = (g >= 0) & (g < edges.size - 1)
    nblk = max(1, s.nt // block)
    b = np.minimum(s.t[ok] // block, nblk - 1)
    idx = b * (edges.size - 1) + g[ok]
    size = nblk * (edges.size - 1)
    shape = (nblk, edges.size - 1)
    cnt = np.bincount(idx, minlength=size).reshape(shape).astype(float)
    sj = np.bincount(idx, weights=s.j[ok], minlength=size).reshape(shape)
    sn = np.bincount(idx, weights=s.n[ok], minlength=size).reshape(shape)
    return cnt, sj, sn


def _residual_block_length(samples: Sequence[FluxSamples], edges: np.ndarray) -> int:
    """Block length: twice the autocorrelation time of the per-sample mean flux residual."""
    taus = []
    for s in samples:
        g = np.clip(np.digitize(s.n, edges) - 1, 0, edges.size - 2)
        cnt = np.bincount(g, minlength=edges.size - 1)
        mean = np.bincount(g, weights=s.j, minlength=edges.size - 1) / np.maximum(cnt, 1)
        res = s.j - mean[g]
        per_t = np.bincount(s.t, weights=res, minlength=s.nt)
        n_t = np.bincount(s.t, minlength=s.nt)
        series = np.where(n_t > 0, per_t / np.maximum(n_t, 1), np.nan)
        taus.append(autocorrelation_time(series))
    tau = max(taus) if taus else 0.5
    shortest = min(s.nt for s in samples)
    return int(np.clip(math.ceil(2 * tau) + 1, 1, max(1, shortest // 10)))


def flux_density_curve(
    samples: Sequence[FluxSamples], opts: FluxOptions | None = None
) -> FluxDensityCurve:
    """Pool runs into one flux-density curve with block-bootstrap errors and a fit."""
    opts = opts or FluxOptions()
    samples = [s for s in samples if s.n.size > 0]
    if not samples:
        raise InputError(
            "not enough data for a flux-density curve: no occupied bin passed the "
            f"steady-state filter (r = {opts.r:g})"
        )
    edges = density_groups(samples, opts.n_groups)
    block = _residual_block_length(samples, edges)
    sums = [_group_sums(s, edges, block) for s in samples]
    cnt = sum(c.sum(axis=0) for c, _, _ in sums)
    sj = sum(j.sum(axis=0) for _, j, _ in sums)
    sn = sum(n.sum(axis=0) for _, _, n in sums)
    # bootstrap: resample time blocks with replacement within each run
    rng = np.random.default_rng(opts.seed)
    b_cnt = np.zeros((opts.n_boot, edges.size - 1))
    b_sj = np.zeros_like(b_cnt)
    for c, j, _ in sums:
        nblk = c.shape[0]
        picks = rng.integers(0, nblk, size=(opts.n_boot, nblk))
        mult = np.zeros((opts.n_boot, nblk))
        np.add.at(mult, (np.arange(opts.n_boot)[:, None], picks), 1.0)
        b_cnt += mult @ c
        b_sj += mult @ j
    with np.errstate(invalid="ignore", divide="ignore"):
        jm = sj / cnt
        nm = sn / cnt
        boot = b_sj / b_cnt
    good = (cnt >= opts.min_samples) & np.isfinite(jm)
    boot_good = boot[:, good]
    boot_ok = np.all(np.isfinite(boot_good), axis=0)
    err = np.full(cnt.shape, np.nan)
    err[good] = np.where(boot_ok, np.nanstd(boot_good, axis=0, ddof=1), np.nan)
    keep = good & np.isfinite(err) & (err > 0)
    notes = []
    if not all(s.filter_applied for s in samples):
        notes.append(
            "no wall-force data (wall_fy, mass, gravity) or gravity = 0: "
            "steady-state filter not applied"
        )
    per_run = []
    for s, (c, j, n) in zip(samples, sums, strict=True):
        c1, j1, n1 = c.sum(axis=0), j.sum(axis=0), n.sum(axis=0)
        sel = c1 >= opts.min_samples
        per_run.append(
            {
                "label": s.label,
                "n": (n1[sel] / c1[sel]).tolist(),
                "j": (j1[sel] / c1[sel]).tolist(),
                "count": c1[sel].astype(int).tolist(),
                "mean_density": s.mean_density,
            }
        )
    fit = None
    if keep.sum() >= 3:
        centre = float(np.average(nm[keep], weights=cnt[keep]))
        try:
            fit = fit_polynomial(nm[keep], jm[keep], err[keep], boot[:, keep], centre, opts)
        except InputError as exc:
            notes.append(str(exc))
    else:
        notes.append(
            f"not enough density groups with {opts.min_samples}+ steady samples for a fit "
            f"({int(keep.sum())})"
        )
    if fit is not None and fit.chi2_dof > 2:
        notes.append(
            f"fit chi2/dof = {fit.chi2_dof:.2g}: errors of the fit inflated by "
            f"sqrt(chi2/dof) = {fit.scale:.2g}"
        )
    return FluxDensityCurve(
        n=nm[keep],
        j=jm[keep],
        err=err[keep],
        count=cnt[keep].astype(int),
        per_run=per_run,
        fit=fit,
        block_length=block,
        filter_applied=all(s.filter_applied for s in samples),
        kept_fraction=[s.kept_fraction for s in samples],
        notes=notes,
        boot=boot[:, keep],
    )
