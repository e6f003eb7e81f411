"""Fig. fdtube, second panel: the equilibrium J(n) from the homogeneous states.

One point per N: the runs' mean density <n> = N / L against their mean flux <n> v_cm
(mean over seeds, error between seeds), the fit J(n) = n (a + b n [+ c n^2]) of
:func:`granwaves.analysis.equilibrium.fundamental_diagram` with its 68 % band, beside
the steady-state-filtered bins' curve pooled over all N (the paper's Fig. fdtube). The
kinetic test of the tracked fronts (Table vdense) uses the first.
"""

from __future__ import annotations

import numpy as np

from granwaves.analysis.figures import _pyplot
from granwaves.report.common import Context, pm


def homogeneous_rows(eq, bins_curve, groups) -> list[dict]:
    """Rows: each N's homogeneous state beside the fit and the bins' curve at <n>."""
    if eq is None:
        return [{"N": "homogeneous states", "note": "fewer than three densities: no J(n)"}]
    rows = []
    for label, n, j, e in zip(eq.labels, eq.n, eq.j, eq.err, strict=True):
        fit, fe = eq.value(float(n))
        row = {
            "N": f"homogeneous state, {label}",
            "<n>": round(float(n), 2),
            "<n> v_cm (between seeds)": pm(float(j), float(e)),
            "J(n) fit": pm(fit, fe),
            "J'(n) fit": pm(*eq.slope(float(n))),
        }
        if bins_curve is not None and bins_curve.fit is not None:
            row["bins' j(n)"] = pm(float(bins_curve.fit.value(float(n))), None)
        rows.append(row)
    rows.append({"N": "J(n) fit", "note": f"{eq.to_json()['model']}, chi2/dof {eq.chi2_dof:.3g}"})
    return rows


def homogeneous_figure(ctx: Context, eq, bins_curve) -> list[str]:
    """``figures/fdtube_homogeneous.png`` (relative path in a list; [] without J(n))."""
    if eq is None:
        return []

    plt = _pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 3.6))
    lo, hi = 0.0, float(max(eq.n.max(), 30.0))
    grid = np.linspace(lo, hi, 200)
    vals = np.array([eq.value(float(x)) for x in grid])
    slopes = np.array([eq.slope(float(x)) for x in grid])
    ax.errorbar(eq.n, eq.j, yerr=eq.err, fmt="o", color="k", label="homogeneous states")
    ax.plot(grid, vals[:, 0], "k-", lw=1, label="J(n) fit")
    ax.fill_between(grid, vals[:, 0] - vals[:, 1], vals[:, 0] + vals[:, 1], color="k", alpha=0.15)
    if bins_curve is not None and bins_curve.fit is not None:
        g = np.linspace(bins_curve.n.min(), bins_curve.n.max(), 200)
        ax.plot(g, bins_curve.fit.value(g), "C0--", lw=1, label="steady-state bins (all N)")
        bx.plot(g, bins_curve.fit.slope(g), "C0--", lw=1, label="bins' dj/dn")
    ax.set_xlabel("n (per cm²)")
    ax.set_ylabel("j (per cm·s)")
    ax.legend(fontsize=7)
    bx.plot(grid, slopes[:, 0], "k-", lw=1, label="J'(n), homogeneous states")
    bx.fill_between(
        grid, slopes[:, 0] - slopes[:, 1], slopes[:, 0] + slopes[:, 1], color="k", alpha=0.15
    )
    bx.axhline(0, color="0.7", lw=0.5)
    bx.set_xlabel("n (per cm²)")
    bx.set_ylabel("kinetic speed (cm/s)")
    bx.legend(fontsize=7)
    fig.tight_layout()
    return [ctx.save_figure(fig, "fdtube_homogeneous.png")]
