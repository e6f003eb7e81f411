"""Figures of the analysis (matplotlib, Agg): flux-density curve and wave speeds.

* ``flux_density.png``: the paper's Fig. ``fig:fdtube``, one curve per run (time-averaged
  j per density, block-bootstrap error bars, fit with its 68 % band) and the pooled fit
  marked "one curve" or "NOT one curve" by the consistency test; beside it each run's
  slope dj/dn (bands) against the wave branches' speeds (eq. ``eq:kvel``).
* ``waves.png``: the space-time correlation with each wave's ridge, and the speed of
  each wave per time block (the block statistics behind its error bar).

The space-time diagrams ``density.png`` / ``velocity.png`` are the run's own
(:mod:`granwaves.plot`); they are not redrawn here.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from granwaves.analysis.wave_methods import per_run_methods
from granwaves.analysis.wavecore import density_fluctuations
from granwaves.analysis.xcorr import correlation_map
from granwaves.rundir import atomic_write_bytes


def _pyplot():
    # lazy: matplotlib +102 ms at import (bench_imports.py)
    import matplotlib

    matplotlib.use("Agg")
    # lazy: matplotlib.pyplot +357 ms at import (bench_imports.py)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    _pyplot().close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def draw_flux_density(analysis, ax) -> None:
    """Each run's flux-density curve (group means, fit and 68 % band) and the pooled fit."""
    fd = analysis.flux_density
    for i, (label, curve) in enumerate(zip(fd.labels, fd.own, strict=True)):
        if curve is None or curve.n.size == 0:
            continue
        colour = f"C{i % 10}"
        ax.errorbar(curve.n, curve.j, yerr=curve.err, fmt="o", ms=2.5, color=colour, capsize=1.5)
        if curve.fit is not None:
            grid = np.linspace(curve.n.min(), curve.n.max(), 100)
            lo, hi = curve.band(grid)
            ax.plot(grid, curve.fit.value(grid), color=colour, lw=1, label=label)
            ax.fill_between(grid, lo, hi, color=colour, alpha=0.2, lw=0)
    pooled = fd.pooled
    if pooled is not None and pooled.fit is not None and len(fd.labels) > 1:
        grid = np.linspace(pooled.n.min(), pooled.n.max(), 200)
        word = {True: "one curve", False: "NOT one curve", None: "untested"}[fd.one_curve]
        chi = (fd.pooling or {}).get("chi2_dof")
        ax.plot(
            grid,
            pooled.fit.value(grid),
            "k--",
            lw=1.2,
            label=f"pooled fit ({word}, chi2/dof = {chi:.3g})" if chi else "pooled fit",
        )
    ax.set_xlabel("density n (count / bin area)")
    ax.set_ylabel("flux j = n v (lab frame, up > 0)")
    ax.set_title("flux-density curves per run (Fig. fdtube)")
    ax.legend(fontsize=6)


def draw_speeds(analysis, bx) -> None:
    """Each branch's speed at its runs' mean density against the runs' tangent dj/dn."""
    for i, r in enumerate(analysis.runs):
        c = r.curve
        if c is None or c.fit is None:
            continue
        grid = np.linspace(c.n.min(), c.n.max(), 100)
        slo, shi = c.slope_band(grid)
        bx.fill_between(grid, slo, shi, color=f"C{i % 10}", alpha=0.15, lw=0)
    by_label = {r.label: r for r in analysis.runs}
    for k, b in enumerate(analysis.branches):
        if b.weak_only:
            continue
        n0 = np.mean([by_label[x].mean_density for x in b.runs])
        bx.errorbar(
            [n0],
            [b.speed.mean],
            yerr=[b.speed.err or 0],
            fmt="s^ovD"[k % 5],
            color="k",
            capsize=3,
            label=f"{b.direction} branch {b.speed.mean:.3g} ({b.n_runs} runs, {b.verdict})",
        )
    bx.axhline(0, color="0.6", lw=0.8)
    bx.set_xlabel("density n")
    bx.set_ylabel("speed (cm/s)")
    bx.set_title("branch speeds vs dj/dn of each run (bands)")
    bx.legend(fontsize=6)


def plot_flux_density(analysis, path: str | Path | None = None, ax=None):
    """On ``ax``: the per-run curves (returns ax). Without: both panels, written to path."""
    if ax is not None:
        draw_flux_density(analysis, ax)
        return ax
    if all(c is None or c.n.size == 0 for c in analysis.flux_density.own):
        return None
    plt = _pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.2))
    draw_flux_density(analysis, ax)
    draw_speeds(analysis, bx)
    fig.tight_layout()
    if path is None:
        return fig
    return _save(fig, Path(path))


def draw_correlation(run, ax) -> None:
    """Space-time correlation of the run's density with each wave's ridge."""

    fields = run.fields
    x, _ = density_fluctuations(fields)
    max_lag = int(min(128, fields.nt // 2))
    cmap = correlation_map(x, fields.periodic, max_lag, 4)
    shifts = cmap.shifts * fields.dy
    lag_t = np.arange(max_lag + 1) * fields.dt
    ax.pcolormesh(shifts, lag_t, cmap.rho, cmap="RdBu_r", vmin=-1, vmax=1, shading="auto")
    for i, t in enumerate([t for t in run.tests if not t.weak]):
        s = t.speed * lag_t
        if fields.periodic:
            s = np.mod(s, fields.length)
            s = np.where(np.abs(np.diff(s, prepend=s[0])) > 0.5 * fields.length, np.nan, s)
        ax.plot(s, lag_t, "k--" if i == 0 else "k:", lw=1.2, label=f"{t.speed:.3g} cm/s")
    ax.set_xlim(shifts.min(), shifts.max())
    ax.set_xlabel("shift s (cm)")
    ax.set_ylabel("lag (s)")
    ax.set_title(f"space-time correlation of the density ({run.label})")
    ax.legend(fontsize=7, loc="upper right")


def plot_waves(run, path: str | Path | None = None, ax=None):
    """On ``ax``: the correlation map with ridges. Without: also the per-block speeds."""
    res = run.waves
    if res is None:
        return None
    if ax is not None:
        draw_correlation(run, ax)
        return ax
    plt = _pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.2))
    draw_correlation(run, ax)
    for i, w in enumerate(res.waves):
        for j, method in enumerate(per_run_methods()):
            m, d = method.name, w.get(method.name)
            if not d or d["speed"] is None:
                continue
            speeds = np.asarray(d["block_speeds"], dtype=float)
            t = np.arange(speeds.size)
            label = f"wave {i + 1} {m}: {d['speed']:.3g} ± {d['stderr'] or np.nan:.2g}"
            mfc = "none" if j else None
            bx.plot(t + 0.1 * j, speeds, method.marker, color=f"C{i}", mfc=mfc, label=label)
            bx.axhline(d["speed"], color=f"C{i}", ls="-" if j == 0 else ":", lw=0.8)
    bx.set_xlabel("time block")
    bx.set_ylabel("speed (cm/s)")
    bx.set_title("wave speed per block")
    bx.legend(fontsize=7)
    fig.tight_layout()
    if path is None:
        return fig
    return _save(fig, Path(path))


def plot_curves(curves, pooled, one_curve: bool | None, chi2_dof, path: str | Path):
    """Several labelled flux-density curves with 68 % bands and the pooled fit (Fig. fdtube)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for i, (label, curve) in enumerate(curves):
        if curve is None or curve.n.size == 0:
            continue
        colour = f"C{i % 10}"
        ax.errorbar(curve.n, curve.j, yerr=curve.err, fmt="o", ms=2.5, color=colour, capsize=1.5)
        if curve.fit is not None:
            grid = np.linspace(curve.n.min(), curve.n.max(), 100)
            lo, hi = curve.band(grid)
            ax.plot(grid, curve.fit.value(grid), color=colour, lw=1.2, label=label)
            ax.fill_between(grid, lo, hi, color=colour, alpha=0.25, lw=0)
    if pooled is not None and pooled.fit is not None:
        grid = np.linspace(pooled.n.min(), pooled.n.max(), 200)
        word = {True: "one curve", False: "NOT one curve", None: "untested"}[one_curve]
        chi = f", chi2/dof = {chi2_dof:.3g}" if chi2_dof is not None else ""
        ax.plot(grid, pooled.fit.value(grid), "k--", lw=1, label=f"pooled ({word}{chi})")
    ax.set_xlabel("density n (count / bin area)")
    ax.set_ylabel("flux j = n v (lab frame, up > 0)")
    ax.set_title("flux-density curves (Fig. fdtube)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, Path(path))
