"""Long-lived states: does the mean flow converge across seeds, or do states persist?

For each long run (``workflows/long_states.toml``: N = 150 and 337, 10^6 steps):

* the centre-of-mass velocity v_cm(t), its mean with the block error and its
  integrated autocorrelation time tau (:mod:`granwaves.stats`);
* **switches**: change points of the mean of v_cm found by ``ruptures`` (PELT, least
  squares cost) on block means of 5 tau (nearly independent), with the penalty
  3 sigma_b^2 ln(n) (a BIC with a margin) (sigma_b = sqrt(2 tau var / block), the variance taken
  inside the blocks, so the shifts themselves do not enter); a switch counts only if
  the two segments' means differ by more than four combined errors. The switching rate
  is switches per second of record;
* the run's **area fraction** phi = sum(pi r^2) / (L W), from its ``particles.data``:
  the radii are drawn per seed (polydisperse, radius_sd), so two seeds at the same N are
  two slightly different materials.

Per N: chi2/dof of the seeds' means against their mean (1 if they agree within their own
errors), and of the seeds against a straight line v(phi) (1 if the seed-to-seed scatter
is the quenched difference in packing fraction and nothing else).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granwaves.analysis.fieldsio import load_run
from granwaves.stats import autocorrelation_time, block_mean, consistency_chi2

#: a switch must shift the mean by this many combined errors of the two segments
SWITCH_SIGMA = 4.0
#: the change-point search runs on block means of this many tau (nearly independent)
BLOCK_TAUS = 5.0


@dataclass
class ChangePoints:
    """Change points of the mean of a series (sample indices) and the segments' means."""

    indices: list[int]
    means: list[float]
    errs: list[float]
    block: int  # samples per block of the search

    @property
    def n_switches(self) -> int:
        return len(self.indices)


def change_points(x: np.ndarray, tau: float) -> ChangePoints:
    """Significant shifts of the mean of ``x`` (module docstring)."""
    # lazy: ruptures +993 ms at import (bench_imports.py)
    import ruptures

    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    block = max(1, int(math.ceil(BLOCK_TAUS * tau)))
    nb = x.size // block
    if nb < 8:
        return ChangePoints([], [float(x.mean())] if x.size else [], [], block)
    blocks = x[: nb * block].reshape(nb, block)
    b = blocks.mean(axis=1)
    # the error of one block's mean, sqrt(2 tau var / block), with the variance inside
    # the blocks (median over blocks: a shift between blocks does not enter)
    sigma = math.sqrt(2.0 * tau * float(np.median(blocks.var(axis=1))) / block)
    sigma = max(sigma, 1e-12)
    bkps = (
        ruptures.Pelt(model="l2", min_size=3, jump=1)
        .fit(b[:, None])
        .predict(pen=3.0 * sigma**2 * math.log(nb))
    )
    edges = [0, *bkps]
    segs = [(edges[i], edges[i + 1]) for i in range(len(edges) - 1)]
    merged = [segs[0]]
    for s in segs[1:]:  # drop shifts that are not significant: join the segments
        a0, a1 = merged[-1]
        ma, mb = b[a0:a1].mean(), b[s[0] : s[1]].mean()
        ea, eb = sigma / math.sqrt(a1 - a0), sigma / math.sqrt(s[1] - s[0])
        if abs(ma - mb) > SWITCH_SIGMA * math.hypot(ea, eb):
            merged.append(s)
        else:
            merged[-1] = (a0, s[1])
    return ChangePoints(
        [s[0] * block for s in merged[1:]],
        [float(b[s[0] : s[1]].mean()) for s in merged],
        [sigma / math.sqrt(s[1] - s[0]) for s in merged],
        block,
    )


def area_fraction(run_dir: Path, length: float, width: float) -> float | None:
    """sum(pi r^2) / (L W) of the discs in ``particles.data`` (LAMMPS atom_style sphere:
    ``id type diameter density x y z``), or None when it is missing."""
    path = Path(run_dir) / "particles.data"
    if not path.exists():
        return None
    text = path.read_text(encoding="utf-8")
    if "Atoms" not in text:
        return None
    body = text.split("Atoms", 1)[1].split("\n", 1)[1]
    diam = []
    for line in body.splitlines():
        parts = line.split("#")[0].split()
        if not parts:
            if diam:
                break
            continue
        if not parts[0].lstrip("-").isdigit():
            break
        diam.append(float(parts[2]))
    d = np.asarray(diam)
    return float(np.sum(np.pi * (d / 2) ** 2) / (length * width)) if d.size else None


@dataclass
class LongRun:
    label: str
    N: int
    record_s: float
    mean: float
    err: float | None
    tau_s: float
    switches: ChangePoints
    phi: float | None

    def to_json(self) -> dict:
        return {
            "run": self.label,
            "N": self.N,
            "record_s": self.record_s,
            "mean_flow": self.mean,
            "mean_flow_err": self.err,
            "tau_s": self.tau_s,
            "switches": self.switches.n_switches,
            "switch_times_s": [i * self.record_s / max(1, self._n) for i in self.switches.indices],
            "segment_means": self.switches.means,
            "area_fraction": self.phi,
        }

    _n: int = 1


@dataclass
class LongPoint:
    """The seeds of one N."""

    N: int
    runs: list[LongRun] = field(default_factory=list)

    @property
    def chi2_dof(self) -> float:
        chi2, dof = consistency_chi2([r.mean for r in self.runs], [r.err for r in self.runs])
        return chi2 / dof if dof else math.nan

    def phi_fit(self) -> dict | None:
        """v = a + b phi through the seeds (weighted), its slope and residual chi2/dof."""
        ok = [r for r in self.runs if r.phi is not None and r.err]
        if len(ok) < 3:
            return None
        phi = np.array([r.phi for r in ok])
        v = np.array([r.mean for r in ok])
        w = 1.0 / np.array([r.err for r in ok]) ** 2
        a = np.stack([np.ones_like(phi), phi], axis=1)
        cov = np.linalg.inv(a.T @ (a * w[:, None]))
        coef = cov @ (a.T @ (w * v))
        chi2 = float((w * (v - a @ coef) ** 2).sum())
        dof = len(ok) - 2
        spread = float(np.ptp(phi))
        return {
            "slope": float(coef[1]),
            "slope_err": float(math.sqrt(cov[1, 1] * max(1.0, chi2 / dof))),
            "chi2_dof": chi2 / dof,
            "phi_range": [float(phi.min()), float(phi.max())],
            "explained_spread": float(abs(coef[1]) * spread),
            "rank_correlation": float(_spearman(phi, v)),
        }

    @property
    def switch_rate(self) -> float:
        total = sum(r.record_s for r in self.runs)
        return sum(r.switches.n_switches for r in self.runs) / total if total else math.nan

    def to_json(self) -> dict:
        return {
            "N": self.N,
            "runs": [r.to_json() for r in self.runs],
            "chi2_dof": self.chi2_dof,
            "switch_rate_per_s": self.switch_rate,
            "tau_s_max": max(r.tau_s for r in self.runs),
            "phi_fit": self.phi_fit(),
        }


def _spearman(x: np.ndarray, y: np.ndarray) -> float:
    # lazy: scipy.stats +812 ms at import (bench_imports.py)
    from scipy.stats import spearmanr

    return float(spearmanr(x, y).statistic)


def analyze_long_run(run_dir: Path, skip: float = 0.1) -> LongRun:
    """One long run: mean flow, tau, change points, area fraction (module docstring)."""

    run = load_run(run_dir)
    f = run.fields.skip_transient(skip)
    v = f.cm_velocity()
    est = block_mean(v)
    tau = autocorrelation_time(v)
    cps = change_points(v, tau)
    width = float(f.area.sum() / f.length)
    out = LongRun(
        run.name,
        int(run.particle_count),
        f.nt * f.dt,
        est.mean,
        est.err,
        tau * f.dt,
        cps,
        area_fraction(run.path, f.length, width),
    )
    out._n = f.nt
    return out


def long_points(run_dirs: list[Path]) -> list[LongPoint]:
    """The long runs grouped by N."""
    by_n: dict[int, LongPoint] = {}
    for d in run_dirs:
        r = analyze_long_run(Path(d))
        by_n.setdefault(r.N, LongPoint(r.N)).runs.append(r)
    return [by_n[n] for n in sorted(by_n)]
