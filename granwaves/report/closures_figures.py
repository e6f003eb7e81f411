"""Pictures of the measured closures with their bands and of the predicted against the
measured wave speeds (issue 26, item 6; the study is :mod:`granwaves.report.closures`).

Bands are the fits' jackknife standard errors; points are cell means with their
errors between replicates (seeds).
"""

from __future__ import annotations

import numpy as np

from granwaves.analysis.figures import _pyplot
from granwaves.report.common import Context

G = 981.0


def _band(ax, x, closure, v, color, label=None):
    value, err = closure.band(x, v)
    ax.plot(x, value, color=color, lw=1.2, label=label)
    ax.fill_between(x, value - err, value + err, color=color, alpha=0.25, lw=0)


def closure_figure(ctx: Context, made, name: str, label: str) -> str:
    """Five panels: f/(rho g W) against V at four densities (the middle point), the
    marginal f/(rho g W), P(rho), Z(rho) = P/(rho T) and J(rho) of every point."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 5, figsize=(22, 4.2))
    mid = made[len(made) // 2]
    g0, c0, _ = mid
    W = g0.scenario.geometry.width
    ax = axes[0]
    mean, err, _ = c0.cell_table("f")
    full = np.where(np.isfinite(mean).sum(axis=1) >= 6)[0]
    for n, i in enumerate(full[:: max(1, len(full) // 4)][:4]):
        rho = c0.rho_centres[i]
        ok = np.isfinite(mean[i])
        weight = rho * G * W
        v = c0.v_centres[ok]
        ax.errorbar(v, mean[i, ok] / weight, yerr=err[i, ok] / weight, fmt="o", ms=3,
                    color=f"C{n}", label=f"rho = {rho:.3f} g/cm²")  # fmt: skip
        vv = np.linspace(v.min(), v.max(), 60)
        value, e = c0.friction.band(np.full_like(vv, rho), vv)
        ax.plot(vv, value / weight, color=f"C{n}", lw=1)
        ax.fill_between(vv, (value - e) / weight, (value + e) / weight, color=f"C{n}", alpha=0.2)
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xlabel("V (cm/s)")
    ax.set_ylabel("f / (rho g W)")
    ax.set_title(f"wall friction f(rho, V), {label} = {_value(g0, label)}", fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=6)
    for n, (g, c, v) in enumerate(made):
        color = f"C{n}"
        tag = f"{label} = {_value(g, label)}"
        r = c.rho_centres
        for ax, name_, closure, scale in (
            (axes[1], "f", None, lambda rr: rr * G * W),
            (axes[2], "sigma", c.pressure, None),
            (axes[4], "j", c.flux, None),
        ):
            m, e, _ = c.cell_table(name_, marginal=True)
            s = scale(r) if scale else 1.0
            ax.errorbar(r, m / s, yerr=e / s, fmt="o", ms=2.5, color=color, label=tag)
            if closure is not None:
                _band(ax, np.linspace(*closure.rho_range, 80), closure, 0.0, color)
        z = c.compressibility
        n_tot = c.total.count.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = c.total.sums["sigma"].sum(axis=1) / c.total.sums["rhoT"].sum(axis=1)
        ratio[n_tot < c.min_count] = np.nan
        axes[3].plot(r, ratio, "o", ms=2.5, color=color)
        _band(axes[3], np.linspace(*z.rho_range, 80), z, 0.0, color, tag)
        for ax in axes[1:]:
            ax.axvline(v["rho0"], color=color, lw=0.6, ls="--")
    axes[1].axhline(1.0, color="k", lw=0.8, ls=":")
    titles = (
        "f / (rho g W), all V (1: balanced)",
        "axial stress P(rho) (dyn/cm)",
        "Z = P / (rho T)",
        "flux J(rho) = <rho V> (g/(cm s))",
    )
    for ax, t in zip(axes[1:], titles, strict=True):
        ax.set_xlabel("rho (g/cm²); dashed: each point's mean")
        ax.set_title(t, fontsize=9)
        ax.legend(fontsize=6)
    fig.tight_layout()
    return ctx.save_figure(fig, name)


def _value(g, label: str):
    sc = g.scenario
    return sc.particles.count if label == "N" else f"{sc.contact.gamma_n:g}"


def speed_figure(ctx: Context, made, name: str, label: str, x_of) -> str:
    """Predicted kinetic-wave speeds (dJ/drho, J' from f) against the DEM's waves."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for g, _, v in made:
        x = float(x_of(g))
        p = v["prediction"]
        ax.errorbar(x - 0.01 * x, p.flux_slope.value, yerr=p.flux_slope.err, fmt="s", color="C0",
                    label="theory: dJ/drho of the measured J")  # fmt: skip
        if np.isfinite(p.kinetic_speed.value):
            ax.errorbar(x, p.kinetic_speed.value, yerr=p.kinetic_speed.err, fmt="^", color="C2",
                        label="theory: J' from f(rho, V)")  # fmt: skip
        speeds = [c.continuum_speed for c in v["continuum"] if c.clipped_fraction <= 0.5]
        speeds = [x for x in speeds if np.isfinite(x)]
        if speeds:
            err = np.std(speeds, ddof=1) / np.sqrt(len(speeds)) if len(speeds) > 1 else 0.0
            ax.errorbar(x + 0.02 * x, np.mean(speeds), yerr=err, fmt="D", color="C1",
                        label="continuum with the measured closures")  # fmt: skip
        for w in v["waves"]:
            ax.errorbar(x + 0.01 * x, w.speed.mean, yerr=w.speed.err, fmt="o", color="C3",
                        label="DEM waves (tracked)")  # fmt: skip
    handles, labels = ax.get_legend_handles_labels()
    seen = dict(zip(labels, handles, strict=True))
    ax.legend(seen.values(), seen.keys(), fontsize=7)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel(label)
    ax.set_ylabel("wave speed (cm/s, up > 0)")
    ax.set_title("kinetic-wave speed: theory with measured closures vs DEM", fontsize=9)
    fig.tight_layout()
    return ctx.save_figure(fig, name)


def spacetime_figure(ctx: Context, made, name: str, label: str) -> str:
    """Space-time density of the DEM (CG) and of the continuum run from its state, for
    the first seed of each point: the same span, the same colour scale."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, len(made), figsize=(3.4 * len(made), 6.4), squeeze=False)
    for col, (g, _, v) in enumerate(made):
        if not v["continuum"]:
            continue
        run = v["continuum"][0]
        if run.rho.size == 0:
            axes[1, col].set_title(f"continuum: {run.failure}"[:60], fontsize=7)
        vmax = float(np.nanpercentile(run.dem_rho, 99))
        for row, (data, what) in enumerate(((run.dem_rho, "DEM (CG)"), (run.rho, "continuum"))):
            if data.size == 0:
                continue
            ax = axes[row, col]
            extent = (0.0, ax_length(g), run.t0 + run.span, run.t0)
            ax.imshow(data, aspect="auto", extent=extent, vmin=0, vmax=vmax, cmap="viridis")
            ax.set_title(f"{label} = {_value(g, label)}: {what}", fontsize=8)
            ax.set_xlabel("y (cm)")
            ax.set_ylabel("t (s)")
    fig.tight_layout()
    return ctx.save_figure(fig, name)


def ax_length(g) -> float:
    return float(g.scenario.geometry.length)
