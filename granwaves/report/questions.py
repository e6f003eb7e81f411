"""Open questions (a) and (c): dynamic waves at larger gamma_n in tubes and open hoppers."""

from __future__ import annotations

import math

from granwaves.contact import damped_contact
from granwaves.report.common import Context, Section, pm, point_groups
from granwaves.report.runs import run_workflow


def _gamma_question(
    ctx: Context, key: str, workflow: str, title: str, paper_says: str, where: str
) -> list[Section]:
    """Does a branch's density contrast grow (a dynamic instability) as gamma_n grows?"""
    wf = run_workflow(workflow, ctx.out, ctx.jobs, ctx.quick)
    rows, figs, growing = [], [], []
    for g in sorted(point_groups(wf), key=lambda g: g.scenario.contact.gamma_n):
        model = g.scenario
        gamma = model.contact.gamma_n
        v = math.sqrt(2 * model.run.gravity * model.geometry.length)
        e = damped_contact(model.contact.kn, gamma, model.particles.mean_mass / 2, v).restitution
        lead = g.analysis.leading_branch
        dyn = [b for b in g.analysis.branches if b.verdict == "dynamic" and not b.weak_only]
        if dyn:
            growing.append(gamma)
        rows.append(
            {
                "gamma_n": gamma,
                "dt": model.run.dt,
                "restitution e": round(e, 3),
                "seeds": len(g.analysis.runs),
                "invalid": g.analysis.n_invalid,
                "leading branch": pm(lead.speed.mean, lead.speed.err) if lead else "none",
                "contrast growth (1/s)": pm(lead.growth.mean, lead.growth.err, 3)
                if lead
                else "n/a",
                "verdict": lead.verdict if lead else "n/a",
                "dynamic branches": len(dyn),
            }
        )
        f = ctx.figure(wf.run_dir(g.point) / "density.png", f"{key}_gamma{gamma:g}.png")
        figs += [f] if f else []
    return [
        Section(
            key,
            title,
            paper_says,
            "; ".join(
                f"gamma_n={r['gamma_n']:g} (e={r['restitution e']}): contrast growth "
                f"{r['contrast growth (1/s)']}, verdict {r['verdict']}"
                for r in rows
            ),
            "answered",
            (
                f"a dynamic (significantly growing) branch at gamma_n = "
                f"{', '.join(f'{g:g}' for g in growing)} in {where}"
            )
            if growing
            else f"no dynamic branch up to gamma_n = 3e4 in {where}",
            figs,
            wf.command(),
            rows,
        )
    ]


def question_a(ctx: Context) -> list[Section]:
    """Tubes at gamma_n up to 3e4: do dynamic waves appear?"""
    return _gamma_question(
        ctx,
        "question_a",
        "question_a_tube_gamma_n",
        "Open question (a): dynamic waves in tubes beyond gamma_n = 3e3?",
        "no dynamic waves up to gamma_n = 3e3 (e ~ 0.1); 'may occur for even larger values'",
        "the tube",
    )


def question_c(ctx: Context) -> list[Section]:
    """Open hoppers at larger gamma_n: a dynamic instability?"""
    return _gamma_question(
        ctx,
        "question_c",
        "question_c_open_hopper_gamma_n",
        "Open question (c): dynamic waves in open hoppers at larger gamma_n?",
        "no instability for gamma_n = 5e2 … 3e3; the periodic hoppers' dynamic waves may be an "
        "artifact of the boundary",
        "the open hopper",
    )
