"""Measured closures of the tube's 1-D theory from coarse-grained fields (issue 26, item 4).

From the steady part of each run (the record after the first ``skip`` of it, and only
the (time, y) points that pass the paper's r filter of :mod:`granwaves.analysis.flux`,
|f - M g| < r M g with both averaged over a residence window), the CG samples are
summed in cells of (rho, V) (fixed edges, so that runs can be summed apart):

* the wall friction per unit length f(rho, V) = ``wall_fy_line`` (both walls, up);
* the axial stress sigma(rho, V) = ``kinetic_stress_yy`` + ``contact_stress_yy`` (the
  pressure of eq. ``eq:motion``'s momentum balance) and its marginal P(rho);
* the equation of state's temperature dependence, Z(rho) = P / (rho T);
* the flux-density relation J(rho) = <rho V> (``momentum_y``).

Each is fitted by weighted least squares (weights: the samples per cell) to a
polynomial (:class:`granwaves.theory.laws.PolynomialSurface`), of its logarithm for the
positive f, sigma, P and Z (:class:`~granwaves.theory.laws.LogPolynomialSurface`: they
rise steeply towards jamming, and a polynomial of the value overshoots); the band is the
delete-one jackknife over the replicates: the seeds (the error that counts), or, when a
point has a single seed, contiguous time blocks of its run (said so in
``replicate_kind``). Everything derived from the closures (the uniform flow, J', the
growth rate) gets its error the same way, by recomputing it with each jackknife law.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from granwaves.analysis.flux import running_mean
from granwaves.errors import InputError
from granwaves.theory.laws import LogPolynomialSurface, MeasuredClosure, PolynomialSurface

#: what is summed per cell (besides the count)
SUMMED = ("f", "sigma", "rhoT", "j", "f2", "sigma2", "j2")


@dataclass(frozen=True)
class ClosureOptions:
    """Settings of the closure measurement (cgs units)."""

    skip: float = 0.1  # leading fraction of the record left out (the analysis' skip)
    r: float = 1.0  # the paper's steady-state filter; inf keeps every point
    bin_height: float = 1.0  # cm: the residence window is bin_height / (|<V>| dt)
    rho_edges: tuple[float, ...] = tuple(np.round(np.arange(0.0, 1.0001, 0.025), 6))
    v_edges: tuple[float, ...] = tuple(np.arange(-250.0, 100.1, 5.0))
    min_count: int = 200  # a cell enters the fits with at least this many samples
    degree: int = 3  # total degree of f(rho, V) and sigma(rho, V)
    degree_1d: int = 4  # degree of P(rho), J(rho), Z(rho)
    blocks: int = 8  # time blocks of a single run (its replicates)


@dataclass
class CellSums:
    """Per (rho, V) cell: the sample count and the sums of :data:`SUMMED`."""

    count: np.ndarray
    sums: dict[str, np.ndarray]

    def __add__(self, other: CellSums) -> CellSums:
        return CellSums(
            self.count + other.count, {k: v + other.sums[k] for k, v in self.sums.items()}
        )

    def __sub__(self, other: CellSums) -> CellSums:
        return CellSums(
            self.count - other.count, {k: v - other.sums[k] for k, v in self.sums.items()}
        )


def steady_samples(ds, opts: ClosureOptions = ClosureOptions()) -> dict[str, np.ndarray]:
    """The steady CG samples of one run's Dataset (:mod:`granwaves.coarse.dataset`) as flat
    arrays rho, V, f, sigma, rhoT, j and t (the frame index, for time blocks)."""
    if int(ds.attrs.get("cg_contact_stress", 0)) != 1:
        raise InputError(
            f"{ds.attrs.get('cg_source', 'the dataset')}: no contact stress in the fields; "
            "closures need run.dump_stress = true"
        )
    g = float(ds.attrs.get("gravity_cm_s2", 981.0))
    nt = ds.sizes["time"]
    first = int(np.floor(opts.skip * nt))
    sl = slice(first, nt)
    rho = ds["density"].values[sl]
    v = ds["velocity_y"].values[sl]
    mass = ds["mass_line"].values[sl]
    f = ds["wall_fy_line"].values[sl]
    sigma = ds["kinetic_stress_yy"].values[sl] + ds["contact_stress_yy"].values[sl]
    rho_t = rho * ds["temperature"].values[sl]
    j = ds["momentum_y"].values[sl]
    ok = np.isfinite(rho) & np.isfinite(v) & np.isfinite(f) & np.isfinite(sigma) & (mass > 0)
    if np.isfinite(opts.r):
        time = ds["time"].values
        dt = float(time[1] - time[0]) if nt > 1 else 1.0
        mean_v = abs(float(np.nansum(mass * np.nan_to_num(v)) / np.nansum(mass)))
        window = int(np.clip(round(opts.bin_height / max(mean_v * dt, 1e-12)), 3, 51))
        weight = running_mean(mass * g, window)
        wall = running_mean(np.nan_to_num(f), window)
        steady = (weight > 0) & (np.abs(wall - weight) < opts.r * weight)
        steady = running_mean(steady.astype(float), window) > 1.0 - 1e-9
        ok &= steady
    t = np.broadcast_to(np.arange(first, nt)[:, None], rho.shape)
    return {
        "rho": rho[ok],
        "V": v[ok],
        "f": f[ok],
        "sigma": sigma[ok],
        "rhoT": rho_t[ok],
        "j": j[ok],
        "t": t[ok],
    }


def cell_sums(samples: dict[str, np.ndarray], opts: ClosureOptions = ClosureOptions()) -> CellSums:
    """The samples summed in the (rho, V) cells of ``opts``."""
    re_, ve = np.asarray(opts.rho_edges), np.asarray(opts.v_edges)
    nr, nv = re_.size - 1, ve.size - 1
    i = np.searchsorted(re_, samples["rho"], side="right") - 1
    j = np.searchsorted(ve, samples["V"], side="right") - 1
    inside = (i >= 0) & (i < nr) & (j >= 0) & (j < nv)
    cell = (i * nv + j)[inside]

    def hist(weights=None):
        w = None if weights is None else weights[inside]
        return np.bincount(cell, weights=w, minlength=nr * nv).reshape(nr, nv).astype(float)

    values = {
        "f": samples["f"],
        "sigma": samples["sigma"],
        "rhoT": samples["rhoT"],
        "j": samples["j"],
    }
    sums = {k: hist(x) for k, x in values.items()}
    for k in ("f", "sigma", "j"):
        sums[f"{k}2"] = hist(values[k] ** 2)
    return CellSums(hist(), sums)


def block_replicates(
    samples: dict[str, np.ndarray], opts: ClosureOptions = ClosureOptions()
) -> list[CellSums]:
    """A single run's replicates: its record cut into ``opts.blocks`` contiguous time
    blocks (each much longer than the flow's correlation time at 20 s / 8)."""
    t = samples["t"]
    if t.size == 0:
        return []
    cuts = np.linspace(t.min(), t.max() + 1, opts.blocks + 1)
    out = []
    for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
        keep = (t >= lo) & (t < hi)
        out.append(cell_sums({k: x[keep] for k, x in samples.items()}, opts))
    return out


# --------------------------------------------------------------------------- fits


def _powers(degree: int, with_v: bool) -> tuple[tuple[int, int], ...]:
    if not with_v:
        return tuple((i, 0) for i in range(degree + 1))
    return tuple((i, j) for i in range(degree + 1) for j in range(degree + 1 - i))


@dataclass(frozen=True)
class _Scale:
    rho_c: float
    rho_s: float
    v_c: float
    v_s: float


def _fit(
    rho: np.ndarray,
    v: np.ndarray,
    y: np.ndarray,
    w: np.ndarray,
    powers: tuple[tuple[int, int], ...],
    s: _Scale,
) -> PolynomialSurface:
    a, b = (rho - s.rho_c) / s.rho_s, (v - s.v_c) / s.v_s
    x = np.stack([a**i * b**j for i, j in powers], axis=1)
    sw = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(x * sw[:, None], y * sw, rcond=None)
    return PolynomialSurface(powers, tuple(float(c) for c in coef), s.rho_c, s.rho_s, s.v_c, s.v_s)


@dataclass
class Closures:
    """The measured closures of one point, with the cell tables they were fitted to."""

    friction: MeasuredClosure  # f(rho, V), dyn/cm
    stress: MeasuredClosure  # sigma(rho, V), dyn/cm
    pressure: MeasuredClosure  # P(rho) = sigma marginal over V
    flux: MeasuredClosure  # J(rho) = <rho V>, g/(cm s)
    compressibility: MeasuredClosure  # Z(rho) = P / (rho T)
    replicate_kind: str
    n_replicates: int
    rho_centres: np.ndarray
    v_centres: np.ndarray
    total: CellSums
    replicates: list[CellSums] = field(repr=False)
    min_count: int = 200

    def cell_table(self, name: str, marginal: bool = False):
        """(mean, standard error between replicates, count) per cell of ``name`` ("f",
        "sigma", "j"; ``marginal``: per rho cell, over all V); NaN below min_count."""
        return cell_table(self.total, self.replicates, name, marginal, self.min_count)


def cell_table(
    total: CellSums, replicates: Sequence[CellSums], name: str, marginal: bool, min_count: int
):
    """Cell means and their between-replicate standard errors (module docstring)."""

    def reduce(c: CellSums):
        n, s = c.count, c.sums[name]
        return (n.sum(axis=1), s.sum(axis=1)) if marginal else (n, s)

    n_tot, s_tot = reduce(total)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n_tot >= min_count, s_tot / n_tot, np.nan)
        per = np.array([np.where(n > 0, s / n, np.nan) for n, s in map(reduce, replicates)])
    m = np.sum(np.isfinite(per), axis=0)
    filled = np.where(np.isfinite(per), per, 0.0)
    centre = filled.sum(axis=0) / np.maximum(m, 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        var = np.where(np.isfinite(per), (per - centre) ** 2, 0.0).sum(axis=0) / (m - 1)
        err = np.where(m >= 2, np.sqrt(var / np.maximum(m, 1)), np.nan)
    return mean, err, n_tot


def _cells(sums: CellSums, name: str, marginal: bool, opts: ClosureOptions, centres):
    rho_c, v_c = centres
    n = sums.count.sum(axis=1) if marginal else sums.count
    s = sums.sums[name].sum(axis=1) if marginal else sums.sums[name]
    keep = n >= max(1, opts.min_count // (1 if marginal else 1))
    if marginal:
        return rho_c[keep], np.zeros(int(keep.sum())), s[keep] / n[keep], n[keep]
    rr, vv = np.meshgrid(rho_c, v_c, indexing="ij")
    return rr[keep], vv[keep], s[keep] / n[keep], n[keep]


def _closure(total, replicates, name, marginal, opts, centres, kind, ratio_of=None, log=True):
    degree = opts.degree_1d if marginal else opts.degree
    powers = _powers(degree, not marginal)
    rho, v, _, n = _cells(total, name, marginal, opts, centres)
    if rho.size < len(powers):
        raise InputError(
            f"{rho.size} (rho, V) cells hold >= {opts.min_count} steady samples: too few to "
            f"fit a closure of {len(powers)} coefficients (longer runs or more seeds)"
        )
    s = _Scale(
        float(rho.mean()), float(np.ptp(rho) / 2 or 1), float(v.mean()), float(np.ptp(v) / 2 or 1)
    )

    def fit(sums: CellSums):
        r, vv, y, w = _cells(sums, name, marginal, opts, centres)
        if ratio_of is not None:  # Z = sum sigma / sum rhoT per cell
            _, _, den, _ = _cells(sums, ratio_of, marginal, opts, centres)
            y = y / den
        if not log:
            return _fit(r, vv, y, w, powers, s)
        pos = y > 0  # the log of a positive closure (cells of a non-positive mean: none)
        return LogPolynomialSurface(_fit(r[pos], vv[pos], np.log(y[pos]), w[pos], powers, s))

    law = fit(total)
    jack = tuple(fit(total - rep) for rep in replicates) if len(replicates) > 1 else ()
    v_range = (float(v.min()), float(v.max())) if not marginal else (0.0, 0.0)
    return MeasuredClosure(law, jack, (float(rho.min()), float(rho.max())), v_range, kind)


def measure_closures(
    replicates: Sequence[CellSums], kind: str = "seeds", opts: ClosureOptions = ClosureOptions()
) -> Closures:
    """The closures fitted to the summed replicates, each with its jackknife band."""
    if not replicates:
        raise InputError("no runs with coarse-grained fields to measure closures from")
    total = replicates[0]
    for rep in replicates[1:]:
        total = total + rep
    re_, ve = np.asarray(opts.rho_edges), np.asarray(opts.v_edges)
    centres = (0.5 * (re_[1:] + re_[:-1]), 0.5 * (ve[1:] + ve[:-1]))
    reps = list(replicates)
    args = (total, reps)
    return Closures(
        friction=_closure(*args, "f", False, opts, centres, kind),
        stress=_closure(*args, "sigma", False, opts, centres, kind),
        pressure=_closure(*args, "sigma", True, opts, centres, kind),
        flux=_closure(*args, "j", True, opts, centres, kind, log=False),
        compressibility=_closure(*args, "sigma", True, opts, centres, kind, ratio_of="rhoT"),
        replicate_kind=kind,
        n_replicates=len(reps),
        rho_centres=centres[0],
        v_centres=centres[1],
        total=total,
        replicates=reps,
        min_count=opts.min_count,
    )


@dataclass(frozen=True)
class CellComparison:
    """Two points' cell means of one field on their shared (rho, V) cells."""

    n_cells: int
    chi2_dof: float
    fraction_within_2sigma: float  # ~0.95 if both points follow one law


def compare_cells(a: Closures, b: Closures, name: str = "f") -> CellComparison:
    """Is the closure local (the same function of (rho, V) at two points)? z per shared
    cell with both errors between replicates."""
    ma, ea, _ = a.cell_table(name)
    mb, eb, _ = b.cell_table(name)
    ok = np.isfinite(ma) & np.isfinite(mb) & np.isfinite(ea) & np.isfinite(eb) & (ea + eb > 0)
    if not ok.any():
        return CellComparison(0, float("nan"), float("nan"))
    z = (ma[ok] - mb[ok]) / np.hypot(ea[ok], eb[ok])
    return CellComparison(int(ok.sum()), float(np.mean(z**2)), float(np.mean(np.abs(z) < 2)))
