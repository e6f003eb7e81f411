"""Beverloo's law (issue 25): the discharge rate of the open 2-d wedge and the 3-d cone
against the opening, W = C rho_b sqrt(g) (D0 - k d)^n with n = 3/2 (2-d) and 5/2 (3-d).

Each run's rate is :func:`granwaves.analysis.beverloo.discharge_rate` of its outflow
(``fields.npz`` ``outflow``); the fits (:func:`~granwaves.analysis.beverloo.fit_beverloo`)
use the scatter between seeds. The verdict is the free fit's exponent against Beverloo's
(|z| < 2 agrees); the fit at Beverloo's exponent gives k and C. The window's choice is
shown beside it (a discharge that has not reached its steady rate shows up as a
window-dependent exponent). Not in ``--quick``: its 35 settled discharges take about
20 slot-minutes (workflows/beverloo_wedge.toml, workflows/beverloo_cone.toml).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granwaves.analysis.beverloo import (
    EXPONENT,
    WINDOW,
    BeverlooFit,
    DischargeRate,
    beverloo_constant,
    bulk_density,
    discharge_rate,
    fit_beverloo,
)
from granwaves.analysis.figures import _pyplot
from granwaves.fields import Fields
from granwaves.report.common import Context, Section
from granwaves.report.runs import run_workflow

#: the windows shown beside the chosen one (fractions of the particles out)
OTHER_WINDOWS = ((0.2, 0.6), (0.3, 0.7))
STUDY = {2: ("beverloo_wedge", "2-d wedge (discs)"), 3: ("beverloo_cone", "3-d cone (spheres)")}


@dataclass
class Discharge:
    """One run: its opening, its fields and its rate in the chosen window."""

    opening: float
    seed: int
    fields: Fields
    count: int
    rate: DischargeRate

    @property
    def time(self) -> np.ndarray:
        return self.fields.time

    @property
    def outflow(self) -> np.ndarray:
        """The particles out at each sample (fields.npz ``outflow``)."""
        return self.fields.extra["outflow"]


def _discharges(wf) -> list[Discharge]:
    out = []
    for p in wf.points:
        path = wf.run_dir(p) / "fields.npz"
        if not path.exists():
            continue
        f = Fields.load(path)
        n = p.scenario.particles.count
        rate = discharge_rate(f.time, f.extra["outflow"], n)
        out.append(Discharge(p.scenario.geometry.width, p.scenario.particles.seed, f, n, rate))
    return out


def _fit(runs: list[Discharge], d: float, window, exponent=None) -> BeverlooFit:
    rates = [discharge_rate(r.time, r.outflow, r.count, window) for r in runs]
    use = [(r.opening, w.rate) for r, w in zip(runs, rates, strict=True) if w.usable]
    ops, w = np.array(use).T
    return fit_beverloo(ops, w, d, exponent)


def _figure(ctx: Context, made: dict) -> str:
    """Outflow against time (lowest seed per opening) and the rates against D0 - k d."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    for row, (dim, (runs, fixed, d)) in enumerate(sorted(made.items())):
        ax_t, ax_w = axes[row]
        for op in sorted({r.opening for r in runs}):
            r = min((r for r in runs if r.opening == op), key=lambda r: r.seed)
            ax_t.plot(r.time, r.outflow / r.count, label=f"D0/d = {op / d:g}")
            if r.rate.usable:
                ax_t.axvspan(r.rate.t0, r.rate.t1, alpha=0.06, color="k")
        ax_t.set(xlabel="t (s)", ylabel="fraction out", title=f"{STUDY[dim][1]}: outflow")
        ax_t.legend(fontsize=8)
        ok = [r for r in runs if r.rate.usable]
        x = np.array([r.opening - fixed.k * d for r in ok]) / d
        ax_w.loglog(x, [r.rate.rate for r in ok], "o", alpha=0.6, label="runs")
        xs = np.linspace(x.min() * 0.9, x.max() * 1.1, 50)
        curve = fixed.prefactor() * (xs * d) ** fixed.exponent
        ax_w.loglog(xs, curve, "-", label=f"n = {fixed.exponent:g}, k = {fixed.k:.2f}")
        ax_w.set(xlabel="(D0 - k d) / d", ylabel="W (particles/s)", title="discharge rate")
        ax_w.legend(fontsize=8)
    fig.tight_layout()
    return ctx.save_figure(fig, "beverloo.png")


def beverloo(ctx: Context) -> list[Section]:
    """The 2-d wedge's and the 3-d cone's discharge rates over five openings (5-10 d)."""
    if ctx.quick:  # 35 settled discharges, about 20 slot-minutes: not in --quick
        return []
    rows, made, texts, verdicts, shorts = [], {}, [], [], []
    commands = []
    for dim, (name, label) in STUDY.items():
        wf = run_workflow(name, ctx.out, ctx.jobs, ctx.quick)
        commands.append(wf.command())
        runs = _discharges(wf)
        if not runs:
            continue
        p = wf.points[0].scenario.particles
        d = 2.0 * p.radius_mean
        free = _fit(runs, d, WINDOW)
        fixed = _fit(runs, d, WINDOW, EXPONENT[dim])
        made[dim] = (runs, fixed, d)
        f0 = runs[0].fields
        mean_mass = float(f0.mass[0].sum() / f0.count[0].sum())
        rho_b = float(np.median([bulk_density(r.fields.mass[0], r.fields.area) for r in runs]))
        c = beverloo_constant(fixed, mean_mass, rho_b, wf.points[0].scenario.run.gravity)
        z = free.z_exponent(EXPONENT[dim])
        verdicts.append(abs(z) < 2)
        others = "; ".join(
            f"{lo:g}-{hi:g}: n = {f.exponent:.2f} ± {f.exponent_err:.2f}"
            for lo, hi in OTHER_WINDOWS
            for f in [_fit(runs, d, (lo, hi))]
        )
        ok = [r for r in runs if r.rate.usable]
        ops = sorted({r.opening for r in ok})
        means = [np.mean([r.rate.rate for r in ok if r.opening == op]) for op in ops]
        raw = float(np.polyfit(np.log(ops), np.log(means), 1)[0])  # W ~ D0^n, k = 0
        unusable = sum(not r.rate.usable for r in runs)
        unsteady = sum(r.rate.usable and not r.rate.steady for r in runs)
        texts.append(
            f"{label}: n = {free.exponent:.2f} ± {free.exponent_err:.2f} (k = {free.k:.2f} ± "
            f"{free.k_err:.2f}, chi2 = {free.chi2:.1f}/{free.dof}; Beverloo {EXPONENT[dim]:g}, "
            f"z = {z:.1f}); at n = {EXPONENT[dim]:g}: k = {fixed.k:.2f} ± {fixed.k_err:.2f}, "
            f"C = {c:.2f} (rho_b = {rho_b:.3g}), chi2 = {fixed.chi2:.1f}/{fixed.dof}; "
            f"{free.runs} runs ({unusable} clogged or unmeasured, {unsteady} unsteady), seed "
            f"scatter {100 * free.scatter:.1f} %; other windows (fraction out) {others}; "
            f"a power of D0 alone (k = 0): n = {raw:.2f}"
        )
        shorts.append(
            f"{label} n = {free.exponent:.2f} ± {free.exponent_err:.2f} against "
            f"{EXPONENT[dim]:g} (z = {z:.1f}), at Beverloo's n chi2 = {fixed.chi2:.1f}/{fixed.dof}"
        )
        for op in sorted({r.opening for r in runs}):
            at = [r.rate for r in runs if r.opening == op and r.rate.usable]
            w = np.array([r.rate for r in at])
            err = w.std(ddof=1) / math.sqrt(len(w)) if len(w) > 1 else math.nan
            rows.append(
                {
                    "hopper": label,
                    "D0/d": round(op / d, 3),
                    "seeds": len(at),
                    "W (particles/s)": f"{w.mean():.0f} ± {err:.0f}" if len(w) else "n/a",
                    "W (g/s)": f"{w.mean() * mean_mass:.3g}" if len(w) else "n/a",
                    "steady": f"{sum(r.steady for r in at)}/{len(at)}",
                }
            )
    if not made:
        return []
    figs = [_figure(ctx, made)]
    verdict = "agrees" if all(verdicts) else "differs"
    why = (
        "; ".join(shorts)
        + " (errors: the seeds' scatter). The rate is the outflow's slope while 10-50 % "
        "of the particles have left, fixed before the runs; the exponent moves with that "
        "window (shown): a window-dependent n means the discharges are not steady long "
        "enough at the large openings (their start-up after the floor goes is a few "
        "sqrt(D0/g), and they empty soon after), and over a factor 2 in D0 the exponent "
        "and k trade off. A steady window needs longer discharges (more particles)."
    )
    return [
        Section(
            "beverloo",
            "Beverloo's law — discharge of the open wedge (2-d) and cone (3-d)",
            "W = C rho_b sqrt(g) (D0 - k d)^n: n = 3/2 for a 2-d hopper, 5/2 for a 3-d one, "
            "C ~ 0.58, k ~ 1.5 (Beverloo, Leniger & van de Velde 1961; the paper's hoppers "
            "are 2-d)",
            " | ".join(texts),
            verdict,
            why,
            figs,
            " && ".join(commands),
            rows,
        )
    ]
