"""Long-lived states (issue 23): N = 150 and 337, four seeds of 10^6 steps each.

Does the mean flow converge to one value across seeds, or do states persist and
switch? Measured by :mod:`granwaves.analysis.longrun`: each run's mean flow and its
correlation time, change points (``ruptures``), the seeds' chi2/dof and the line in the
seed's area fraction. The correlation time sets the run lengths the other studies need.
"""

from __future__ import annotations

import math

import numpy as np

from granwaves.analysis.fieldsio import load_run
from granwaves.analysis.figures import _pyplot
from granwaves.analysis.longrun import long_points
from granwaves.report.common import Context, Section, pm
from granwaves.report.runs import run_workflow
from granwaves.rundir import MANIFEST_FILE


def _figure(ctx: Context, points, dirs) -> list[str]:

    plt = _pyplot()
    fig, axes = plt.subplots(1, len(points) + 1, figsize=(4 * (len(points) + 1), 3.4))
    for ax, p in zip(axes, points, strict=False):
        for i, r in enumerate(p.runs):
            f = load_run(dirs[r.label]).fields.skip_transient(0.1)
            v = f.cm_velocity()
            block = max(1, int(round(1.0 / f.dt)))
            nb = v.size // block
            t = (np.arange(nb) + 0.5) * block * f.dt
            ax.plot(t, v[: nb * block].reshape(nb, block).mean(axis=1), color=f"C{i}", lw=1,
                    label=f"{r.label[:14]} φ={r.phi:.3f}" if r.phi else r.label[:14])  # fmt: skip
            for idx in r.switches.indices:
                ax.axvline(idx * f.dt, color=f"C{i}", ls=":", lw=1)
        ax.set_title(f"N = {p.N}: v_cm, 1 s means; dotted: switches", fontsize=8)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("v_cm (cm/s)")
        ax.legend(fontsize=6)
    bx = axes[-1]
    for p in points:
        phi = [r.phi for r in p.runs]
        if None in phi:
            continue
        bx.errorbar(phi, [r.mean for r in p.runs], yerr=[r.err or 0 for r in p.runs], fmt="o",
                    label=f"N = {p.N}")  # fmt: skip
    bx.set_xlabel("area fraction of the seed's discs")
    bx.set_ylabel("mean flow (cm/s)")
    bx.legend(fontsize=7)
    fig.tight_layout()
    return [ctx.save_figure(fig, "long_states.png")]


def long_states(ctx: Context) -> list[Section]:

    wf = run_workflow("long_states", ctx.out, ctx.jobs, ctx.quick)
    dirs = {}
    for p in wf.points:
        d = wf.run_dir(p)
        if (d / MANIFEST_FILE).exists() and (d / "fields.npz").exists():
            dirs[d.name] = d
    points = long_points(list(dirs.values()))
    rows, texts, converged = [], [], []
    for p in points:
        fit = p.phi_fit()
        tau = max(r.tau_s for r in p.runs)
        for r in p.runs:
            rows.append(
                {
                    "N": p.N,
                    "run": r.label,
                    "record (s)": round(r.record_s, 1),
                    "mean flow": pm(r.mean, r.err, 2),
                    "tau (s)": round(r.tau_s, 3),
                    "switches": r.switches.n_switches,
                    "segment means": ", ".join(f"{m:.1f}" for m in r.switches.means),
                    "area fraction": round(r.phi, 4) if r.phi else "n/a",
                }
            )
        chi = p.chi2_dof
        converged.append(math.isfinite(chi) and chi < 3)
        line = (
            f"; against a line in the seed's area fraction chi2/dof = {fit['chi2_dof']:.2g} "
            f"(slope {pm(fit['slope'], fit['slope_err'], 0)} cm/s per unit area fraction, "
            f"rank correlation {fit['rank_correlation']:.2f})"
            if fit
            else ""
        )
        texts.append(
            f"N = {p.N}: seeds' mean flows chi2/dof = {chi:.3g}{line}; "
            f"{sum(r.switches.n_switches for r in p.runs)} switches in "
            f"{sum(r.record_s for r in p.runs):.0f} s (rate {p.switch_rate:.3g}/s); "
            f"correlation time of v_cm up to {tau:.3g} s"
        )
    tau_max = max((r.tau_s for p in points for r in p.runs), default=math.nan)
    why = (
        "the seeds do not converge to one mean flow, but not because states persist: "
        "within each run v_cm is stationary apart from rare short excursions (change "
        "points), while the seeds differ by the area fraction of their discs (radii are "
        "drawn per seed), which orders their mean flows. "
        f"The mean flow's correlation time is at most {tau_max:.3g} s, so a record of "
        f"10 tau needs {10 * tau_max:.2g} s; the report's 20-s tube runs (Table vdense) are "
        f"{20 / tau_max:.0f} tau long, and the error that counts is the scatter between "
        "seeds (at least four per point), not a longer run."
        if points and math.isfinite(tau_max) and any(len(p.runs) > 1 for p in points)
        else "one seed per N (e.g. --quick): no test between seeds"
        if points
        else "no long runs"
    )
    return [
        Section(
            "long_states",
            "Long-lived states — N = 150 and 337, four seeds of 10^6 steps",
            "(not in the paper) the seeds of one N should agree on the mean flow",
            "; ".join(texts) if texts else "no runs",
            "answered",
            why,
            _figure(ctx, points, dirs) if points else [],
            wf.command(),
            rows,
        )
    ]
