"""Theory: Fig. dvsk, kinetic and dynamic waves of the paper's 1-d equations (eq. ``eq:wk``)."""

from __future__ import annotations

from granwaves.report import paper
from granwaves.report.common import Context, Section
from granwaves.theory.continuum import ContinuumSetup, run_and_measure
from granwaves.theory.figures import plot_space_time


def fig_dvsk(ctx: Context) -> list[Section]:

    rows, figs, ok = [], [], True
    for (mu, nu), want in paper.FIG_DVSK.items():
        run, m = run_and_measure(ContinuumSetup(mu=mu, nu=nu))
        name = f"dvsk_mu{mu:+g}_nu{nu:+g}.png"
        path = ctx.out / "figures" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        plot_space_time(run.x, run.t, run.rho, path, f"mu = {mu:g}, nu = {nu:g}")
        figs.append(str(path.relative_to(ctx.out)))
        speed = m.wave_speed if want["growth"] > 0 else m.pulse_speed
        good = abs(speed - want["speed"]) < 0.05 and abs(m.growth_rate - want["growth"]) < 0.05
        ok &= good
        rows.append(
            {
                "mu": mu,
                "nu": nu,
                "paper speed": want["speed"],
                "our speed": round(speed, 4),
                "paper growth": want["growth"],
                "our growth": round(m.growth_rate, 4),
                "kinetic speed": m.kinetic_speed,
                "pulse speed": round(m.pulse_speed, 4),
            }
        )
    return [
        Section(
            "fig_dvsk",
            "Fig. dvsk — kinetic vs dynamic waves of the 1-d equations",
            "mu=2, nu=-1: the pulse survives and travels at 2 (omega = 2k, -2i); mu=-2, nu=-1: "
            "a dynamic wave grows at rate 2 and travels at 2, the kinetic speed is 0",
            "; ".join(
                f"mu={r['mu']:g}: speed {r['our speed']}, growth {r['our growth']}" for r in rows
            ),
            "agrees" if ok else "differs",
            "speeds and growth rates within 0.05 of eq. wk" if ok else "off by more than 0.05",
            figs,
            "granwaves theory continuum --mu 2 --nu -1 --plot dvsk.png",
            rows,
        )
    ]
