"""The equilibrium flux-density relation J(n), measured independently of the waves, and
the kinetic test of a tracked front against it.

Why a second J(n): the chord of a run's *own* bins between the two states of a pattern
that moves rigidly at c is c by mass conservation alone (j - c n is constant across
any travelling pattern), so a speed that "matches the chord" of the bins only restates
continuity (:mod:`.kinetic`). The kinetic-wave hypothesis (paper eq. ``eq:kvel``,
Lighthill-Whitham) is stronger: the states on either side of a front lie on the
*equilibrium* J(n) of homogeneous flow, and the front moves at that curve's chord
``[J(n2) - J(n1)] / (n2 - n1)`` (a jam, the Rankine-Hugoniot speed) or, for a smooth
disturbance, at a characteristic speed J'(n) of a density n between them.

Two measurements of J(n) (Fig. ``fig:fdtube``):

* :func:`fundamental_diagram`: the **homogeneous states**, one point per particle
  number N: the runs' mean density <n> = N / (L W) against their mean flux
  <n> v_cm, the mean over seeds with the error between seeds; fitted by
  J(n) = n (a + b n) (weighted least squares through the origin: no flux without
  grains; a cubic term too when five or more densities allow it and AICc prefers
  it), its errors scaled by sqrt(chi2/dof) when the points scatter more than their
  errors. Needs runs at three or more densities; this J(n) is independent of any
  one run's waves, so a speed can fail to match it.
* :func:`from_bins`: the **steady-state-filtered bins** (the paper's r filter,
  :mod:`.flux`), pooled over the runs given. Reported beside the first; when it is
  the only one available the verdict notes that it cannot tell a rigid pattern from a
  kinetic wave.

:func:`judge_front` gives the verdict of one front (or a population of tracks):
*dynamic* if its contrast grows, *advected* if it moves with the mean flow, *kinetic*
if its speed matches the chord of J between its inside and outside densities or a
tangent J'(n) for n between them (within errors), else *undetermined*.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from granwaves.analysis.kinetic import ADVECTED, DYNAMIC, KINETIC, UNDETERMINED, grows
from granwaves.stats import AGREE_SIGMA, mean_over_runs

HOMOGENEOUS = "homogeneous states"
BINS = "steady-state bins"


@dataclass
class Equilibrium:
    """J(n) as a polynomial through the origin, with its covariance (or replicates)."""

    source: str  # HOMOGENEOUS or BINS
    powers: np.ndarray  # J = sum coef_i n^powers_i
    coef: np.ndarray
    cov: np.ndarray | None  # covariance of coef (homogeneous states)
    n: np.ndarray = field(default_factory=lambda: np.zeros(0))  # the points fitted
    j: np.ndarray = field(default_factory=lambda: np.zeros(0))
    err: np.ndarray = field(default_factory=lambda: np.zeros(0))
    chi2_dof: float = math.nan
    curve: object | None = None  # BINS: the FluxDensityCurve
    labels: list[str] = field(default_factory=list)

    @property
    def n_range(self) -> tuple[float, float]:
        return (float(self.n.min()), float(self.n.max())) if self.n.size else (math.nan,) * 2

    def _design(self, n: np.ndarray, deriv: bool) -> np.ndarray:
        n = np.asarray(n, dtype=float)[..., None]
        p = self.powers
        return p * n ** (p - 1) if deriv else n**p

    def _with_err(self, rows: np.ndarray) -> tuple[float, float]:
        if self.curve is not None:  # bins: the curve's bootstrap replicates
            return float(rows[0]), float(rows[1])
        v = float(rows @ self.coef)
        e = float(np.sqrt(max(rows @ self.cov @ rows, 0.0))) if self.cov is not None else math.nan
        return v, e

    def value(self, n: float) -> tuple[float, float]:
        """J(n) and its error."""
        if self.curve is not None:
            fit = self.curve.fit
            boot = fit.boot_values(np.array([n]))[:, 0]
            return float(fit.value(n)), float(np.std(boot, ddof=1) * fit.scale)
        return self._with_err(self._design(np.array(n), False))

    def slope(self, n: float) -> tuple[float, float]:
        """J'(n), the characteristic (kinetic) speed at density n, and its error."""
        if self.curve is not None:
            return self.curve.slope_at(float(n))
        return self._with_err(self._design(np.array(n), True))

    def chord(self, n1: float, n2: float) -> tuple[float, float]:
        """[J(n2) - J(n1)] / (n2 - n1) and its error (J'(n) when n1 = n2)."""
        if abs(n2 - n1) < 1e-9 * max(1.0, abs(n1)):
            return self.slope(n1)
        if self.curve is not None:
            fit = self.curve.fit
            b = fit.boot_values(np.array([n1, n2]))
            s = (b[:, 1] - b[:, 0]) / (n2 - n1)
            v = float((fit.value(n2) - fit.value(n1)) / (n2 - n1))
            return v, float(np.std(s, ddof=1) * fit.scale)
        rows = (self._design(np.array(n2), False) - self._design(np.array(n1), False)) / (n2 - n1)
        return self._with_err(rows)

    def to_json(self) -> dict:
        terms = zip(self.coef, self.powers, strict=True)
        out = {
            "source": self.source,
            "model": " + ".join(f"{c:.4g} n^{p:g}" for c, p in terms)
            if self.curve is None
            else f"polynomial of degree {self.curve.fit.degree} (the binned curve)",
            "chi2_dof": self.chi2_dof,
            "points": [
                {"n": float(a), "j": float(b), "err": float(c)}
                for a, b, c in zip(self.n, self.j, self.err, strict=True)
            ],
        }
        if self.labels:
            out["labels"] = list(self.labels)
        return out


def _wls(x: np.ndarray, y: np.ndarray, e: np.ndarray, powers: np.ndarray):
    a = x[:, None] ** powers[None, :]
    w = 1.0 / e**2
    aw = a * w[:, None]
    cov = np.linalg.inv(a.T @ aw)
    coef = cov @ (aw.T @ y)
    chi2 = float((w * (y - a @ coef) ** 2).sum())
    return coef, cov, chi2


def fit_equilibrium(
    n: Sequence[float], j: Sequence[float], err: Sequence[float], labels: Sequence[str] = ()
) -> Equilibrium | None:
    """J(n) = n (a + b n [+ c n^2]) through points (n, j +- err); None below 3 points."""
    n, j, e = (np.asarray(v, dtype=float) for v in (n, j, err))
    ok = np.isfinite(n) & np.isfinite(j) & np.isfinite(e) & (e > 0)
    n, j, e = n[ok], j[ok], e[ok]
    if np.unique(np.round(n, 6)).size < 3:
        return None
    best = None
    for powers in (np.array([1.0, 2.0]), np.array([1.0, 2.0, 3.0])):
        k = powers.size
        if n.size - k - 1 <= 0 and k > 2:
            continue
        coef, cov, chi2 = _wls(n, j, e, powers)
        dof = n.size - k
        aicc = chi2 + 2 * k + (2 * k * (k + 1) / (n.size - k - 1) if n.size - k - 1 > 0 else 0.0)
        if best is None or aicc < best[0] - 2.0:  # a cubic needs real support
            best = (aicc, powers, coef, cov, chi2, dof)
    _, powers, coef, cov, chi2, dof = best  # type: ignore[misc]
    chi2_dof = chi2 / dof if dof > 0 else math.nan
    if math.isfinite(chi2_dof) and chi2_dof > 1:
        cov = cov * chi2_dof
    return Equilibrium(HOMOGENEOUS, powers, coef, cov, n, j, e, chi2_dof, None, list(labels))


def fundamental_diagram(runs: Sequence) -> Equilibrium | None:
    """J(n) from the homogeneous states of valid runs (RunAnalysis) at several N: per N
    the mean over seeds of <n> and <n> v_cm, with the error between seeds (the run's
    block error if one seed)."""

    by_n: dict[float, list] = {}
    for r in runs:
        if not r.valid or r.mean_flow.mean is None or not math.isfinite(r.mean_flow.mean):
            continue
        by_n.setdefault(round(r.mean_density, 6), []).append(r)
    pts = []
    for nbar, group in sorted(by_n.items()):
        flux = mean_over_runs(
            [nbar * r.mean_flow.mean for r in group],
            [nbar * r.mean_flow.err if r.mean_flow.err is not None else None for r in group],
        )
        if flux.mean is not None and flux.err is not None:
            pts.append((nbar, flux.mean, flux.err, f"N = {group[0].N:g} ({len(group)} runs)"))
    if len(pts) < 3:
        return None
    n, j, e, lab = zip(*pts, strict=True)
    return fit_equilibrium(n, j, e, lab)


def from_bins(curve) -> Equilibrium | None:
    """J(n) of the steady-state-filtered bins (a FluxDensityCurve with a fit)."""
    if curve is None or curve.fit is None:
        return None
    return Equilibrium(
        BINS, np.zeros(0), np.zeros(0), None, curve.n, curve.j, curve.err,
        float(curve.fit.chi2_dof), curve,
    )  # fmt: skip


@dataclass
class FrontTest:
    """The kinetic test of one front or one population of tracks."""

    verdict: str
    speed: float
    speed_err: float
    n_inside: float
    n_outside: float
    chord: tuple[float, float]  # J's chord between the two densities, error
    tangents: tuple[tuple[float, float], tuple[float, float]]  # J' at n_outside, n_inside
    mean_flow: tuple[float, float]
    growth: tuple[float, float]
    source: str | None
    reasons: list[str]
    horizon_s: float = math.nan  # time over which the growth was measured

    def to_json(self) -> dict:
        return {
            "verdict": self.verdict,
            "speed": self.speed,
            "speed_err": self.speed_err,
            "n_inside": self.n_inside,
            "n_outside": self.n_outside,
            "chord": list(self.chord),
            "tangent_outside": list(self.tangents[0]),
            "tangent_inside": list(self.tangents[1]),
            "mean_flow": list(self.mean_flow),
            "growth_rate": list(self.growth),
            "growth_horizon_s": self.horizon_s,
            "equilibrium": self.source,
            "reasons": self.reasons,
        }


def _agree(a: float, ea: float, b: float, eb: float) -> bool:
    e = math.hypot(ea if math.isfinite(ea) else 0.0, eb if math.isfinite(eb) else 0.0)
    return bool(math.isfinite(a) and math.isfinite(b) and abs(a - b) <= AGREE_SIGMA * max(e, 1e-12))


def judge_front(
    speed: float,
    speed_err: float,
    n_inside: float,
    n_outside: float,
    growth: float,
    growth_err: float,
    horizon_s: float,
    mean_flow: tuple[float, float],
    eq: Equilibrium | None,
) -> FrontTest:
    """Verdict of one front (module docstring): dynamic, advected, kinetic, undetermined."""
    nan2 = (math.nan, math.nan)
    chord, tangents = nan2, (nan2, nan2)
    reasons: list[str] = []
    if eq is not None and math.isfinite(n_inside) and math.isfinite(n_outside):
        chord = eq.chord(n_outside, n_inside)
        tangents = (eq.slope(n_outside), eq.slope(n_inside))
    growing = grows(growth, growth_err, horizon_s)
    reasons.append(
        f"contrast growth {growth:.3g} +- {growth_err:.2g} 1/s over {horizon_s:.3g} s: "
        + ("grows" if growing else "no growth")
    )
    v, ve = (math.nan if x is None else x for x in mean_flow)
    reasons.append(f"speed {speed:.4g} +- {speed_err:.2g}; mean flow {v:.4g} +- {ve:.2g} cm/s")
    verdict = UNDETERMINED
    if growing:
        verdict = DYNAMIC
    elif _agree(speed, speed_err, v, ve):
        verdict = ADVECTED
    elif eq is None:
        reasons.append("no equilibrium J(n): needs homogeneous states at >= 3 densities")
    else:
        (t1, e1), (t2, e2) = tangents
        reasons.append(
            f"J ({eq.source}) between n = {n_outside:.3g} and {n_inside:.3g}: chord "
            f"{chord[0]:.4g} +- {chord[1]:.2g}, J' {t1:.4g} +- {e1:.2g} .. {t2:.4g} +- {e2:.2g}"
        )
        lo, hi = min(t1, t2), max(t1, t2)
        e_lo = e1 if t1 <= t2 else e2
        e_hi = e2 if t1 <= t2 else e1
        within = (
            math.isfinite(lo)
            and speed + AGREE_SIGMA * math.hypot(speed_err, e_lo) >= lo
            and speed - AGREE_SIGMA * math.hypot(speed_err, e_hi) <= hi
        )
        if _agree(speed, speed_err, *chord) or within:
            verdict = KINETIC
            reasons.append("matches J's chord or a tangent J'(n) between the two densities")
            if eq.source == BINS:
                reasons.append(
                    "J(n) from the same runs' bins: a rigid pattern satisfies it by continuity"
                )
        else:
            reasons.append("the speed is outside J's chord and tangents: not kinetic")
    return FrontTest(
        verdict, speed, speed_err, n_inside, n_outside, chord, tangents, mean_flow,
        (growth, growth_err), None if eq is None else eq.source, reasons, horizon_s,
    )  # fmt: skip


def population_growth(pop) -> tuple[float, float, float]:
    """Growth rate of a population's contrast over the record: the log of every track
    sample's excess density (peak above <n>) against time, pooled over its tracks and
    fitted by a line. Error: jackknife over tracks (the tracks are the independent
    units; samples of one track are correlated), or with fewer than three tracks the
    fit's own error with lag-1 inflation. Returns (rate, error, time span covered)."""
    # lazy: granwaves.analysis.tracking +45 ms at import (bench_imports.py)
    from granwaves.analysis.tracking import line_fit

    ts = [tr.path[:, 0] for tr in pop.tracks]
    zs = [np.log(tr.path[:, 2]) for tr in pop.tracks]
    t, z = np.concatenate(ts), np.concatenate(zs)
    if t.size < 5 or np.ptp(t) <= 0:
        return math.nan, math.nan, 0.0
    slope, err, _ = line_fit(t, z)
    k = len(ts)
    if k >= 3:
        loo = []
        for i in range(k):
            tt = np.concatenate(ts[:i] + ts[i + 1 :])
            if np.ptp(tt) > 0:
                loo.append(line_fit(tt, np.concatenate(zs[:i] + zs[i + 1 :]))[0])
        if len(loo) >= 3:
            a = np.asarray(loo)
            err = max(err, math.sqrt((len(a) - 1) / len(a) * float(((a - a.mean()) ** 2).sum())))
    return float(slope), float(err), float(np.ptp(t))


def judge_population(pop, mean_flow: tuple[float, float], eq: Equilibrium | None) -> FrontTest:
    """:func:`judge_front` on a tracking population: lifetime x contrast weighted means of
    its tracks' densities, the growth of its contrast over the record
    (:func:`population_growth`)."""
    tr = pop.tracks
    w = np.array([t.weight for t in tr])
    w = w / w.sum()
    n_in = float(np.sum(w * np.array([t.n_in for t in tr])))
    n_out = float(np.sum(w * np.array([0.5 * (t.n_below + t.n_above) for t in tr])))
    growth, growth_err, horizon = population_growth(pop)
    return judge_front(
        pop.speed, pop.speed_err, n_in, n_out, growth, growth_err, horizon, mean_flow, eq
    )
