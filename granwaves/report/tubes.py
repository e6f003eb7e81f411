"""The frictionless tube: Fig. mdtube, Table vdense (per wave branch), Fig. fdtube (per-N
curves and their consistency test), Fig. dtube (larger gamma_n)."""

from __future__ import annotations

import math

from granwaves.analysis.equilibrium import fundamental_diagram
from granwaves.analysis.figures import plot_curves
from granwaves.analysis.options import AnalysisOptions
from granwaves.analysis.pipeline import analyze_point, pooling_consistency, set_waves
from granwaves.report import paper
from granwaves.report.common import (
    Context,
    PointGroup,
    Section,
    agree,
    mean_of_runs,
    pm,
    point_groups,
)
from granwaves.report.fdtube_states import homogeneous_figure, homogeneous_rows
from granwaves.report.runs import WorkflowRuns, run_workflow
from granwaves.report.wave_rows import shown_waves, wave_row, wave_sentence, wave_text
from granwaves.rundir import MANIFEST_FILE


def tube_sections(ctx: Context) -> list[Section]:

    wf = run_workflow("table_vdense", ctx.out, ctx.jobs, ctx.quick)
    groups = sorted(point_groups(wf), key=lambda g: g.scenario.particles.count)
    # the fronts of every N are tested on the homogeneous states of all N (issue 23)
    eq = fundamental_diagram([r for g in groups for r in g.analysis.runs])
    for g in groups:
        set_waves(g.analysis, eq)
    return [
        _fig_mdtube(ctx, wf, groups),
        _table_vdense(wf, groups),
        _fig_fdtube(ctx, wf, groups, eq),
    ]


def shown(group: PointGroup) -> list:
    """Branches found in at least half of the point's valid runs (at least one run)."""
    a = group.analysis
    need = max(1, math.ceil(0.5 * len(a.valid_runs)))
    return [b for b in a.branches if b.n_runs >= need]


def _fig_mdtube(ctx: Context, wf: WorkflowRuns, groups: list[PointGroup]) -> Section:
    g = next(g for g in groups if g.scenario.particles.count == 225)
    lead = g.analysis.leading_branch
    figs = [
        ctx.figure(wf.run_dir(g.point) / n, f"mdtube_{n}") for n in ("density.png", "velocity.png")
    ]
    kinetic = lead is not None and lead.verdict == "kinetic"
    ours = (
        f"leading branch {lead.direction} {pm(lead.speed.mean, lead.speed.err)} cm/s in "
        f"{lead.n_runs}/{lead.n_runs_total} seeds, verdict {lead.verdict}; density–speed "
        f"correlation {pm(lead.correlation.mean, lead.correlation.err, 2)} (supporting)"
        if lead
        else "no wave found"
    )
    return Section(
        "fig_mdtube",
        "Fig. mdtube — density and velocity fields of the N = 225 tube",
        "regions of high density form and travel at almost constant velocity; particles are "
        "slower in dense regions",
        ours,
        "agrees" if kinetic else "differs",
        "the leading branch moves at the tangent or chord slope of its own j(n) and does "
        "not grow (kinetic)"
        if kinetic
        else f"the leading branch's verdict is {lead.verdict if lead else 'none'}: "
        + ("; ".join(lead.reasons) if lead else ""),
        [f for f in figs if f],
        wf.command(),
    )


def _table_vdense(wf: WorkflowRuns, groups: list[PointGroup]) -> Section:

    rows, matched, sentences = [], {}, []
    for g in groups:
        n_part = g.scenario.particles.count
        n_mean, v_paper, e_paper = paper.TABLE_VDENSE[n_part]
        a = g.analysis
        waves = shown_waves(a)
        for w in waves:
            row = {"N": n_part, "<n>": n_mean, **wave_row(w, (v_paper, e_paper))}
            ok, _ = agree(w.speed.mean, w.speed.err, v_paper, e_paper)
            matched[n_part] = matched.get(n_part, False) or ok
            rows.append(row)
        if a.n_invalid:
            rows.append({"N": n_part, "wave": f"{a.n_invalid} invalid runs excluded"})
        flow = (a.mean_flow.mean, a.mean_flow.err)
        sentences.append(wave_sentence(f"N = {n_part}", waves, flow))
        if patterns := shown_waves(a, patterns=True):
            sentences.append(
                f"N = {n_part}, spectral patterns without tracked regions (not waves): "
                + ", ".join(pm(w.speed.mean, w.speed.err) for w in patterns)
                + " cm/s."
            )
    n_match = sum(matched.values())
    return Section(
        "table_vdense",
        "Table vdense — wave speed against the mean density, one row per physical wave",
        "-41 ± 2, 5 ± 9, 12 ± 11, 113 ± 4 cm/s for N = 150, 225, 280, 337: negative at low "
        "density, rising through zero to large positive values",
        f"{n_match} of {len(groups)} densities have a wave that agrees with the paper; "
        + "; ".join(
            f"N={g.scenario.particles.count}: "
            + ", ".join(wave_text(w) for w in shown_waves(g.analysis))
            for g in groups
        ),
        "agrees" if n_match == len(groups) else "differs",
        "each row is one physical wave (the Fourier branches that are phase velocities of "
        "one pattern merged, analysis/physical_waves.py) followed through the seeds (errors "
        "between seeds; waves in at least half the seeds); its speed is the tracking "
        "speed of its dense or dilute regions (the paper's method), tracked in the up- or "
        "down-going component of the density where the tube is periodic "
        "(analysis/components.py: crossing patterns pull the regions of their sum), every "
        "method beside it; a spectral pattern without tracked regions is not a wave; the "
        "verdict tests the tracked fronts against J(n) of the homogeneous states of all N "
        "(Fig. fdtube). " + " ".join(sentences),
        [],
        wf.command(),
        rows,
    )


def _fig_fdtube(ctx: Context, wf: WorkflowRuns, groups: list[PointGroup], eq=None) -> Section:

    dirs = [wf.run_dir(p) for g in groups for p in g.points]
    dirs = [d for d in dirs if (d / MANIFEST_FILE).exists()]
    pooled = analyze_point(dirs, AnalysisOptions())
    per_n = [g.analysis.flux_density.pooled for g in groups]
    labels = [f"N = {g.scenario.particles.count}" for g in groups]
    test = (
        pooling_consistency(pooled.flux_density.pooled, per_n, labels)
        if pooled.flux_density.pooled is not None
        else {"chi2_dof": None}
    )
    chi2 = test["chi2_dof"]
    one = chi2 is not None and chi2 < 3.0
    path = ctx.out / "figures" / "fdtube_flux_density.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = plot_curves(
        list(zip(labels, per_n, strict=True)), pooled.flux_density.pooled, one, chi2, path
    )
    rows = []
    signs = []
    for g, label in zip(groups, labels, strict=True):
        own = [(r.flux_slope, r.flux_slope_err) for r in g.analysis.valid_runs]

        s = mean_of_runs(own)
        c = g.analysis.flux_density.pooled
        ps = c.slope_at(g.analysis.runs[0].mean_density) if c is not None else (None, None)
        signs.append(s.mean)
        rows.append(
            {
                "N": label,
                "<n>": round(g.analysis.runs[0].mean_density, 2),
                "dj/dn at <n>, own curves (mean over seeds)": pm(s.mean, s.err),
                "dj/dn at <n>, this N's seeds pooled": pm(*ps),
                "chi2/dof against the all-N curve": round(
                    test.get("per_run_chi2_dof", {}).get(label, math.nan), 1
                ),
            }
        )
    parabolic = (
        len(signs) > 1
        and signs[0] is not None
        and signs[-1] is not None
        and signs[0] < 0 < signs[-1]
    )
    states_rows = homogeneous_rows(eq, pooled.flux_density.pooled, groups)
    states_fig = homogeneous_figure(ctx, eq, pooled.flux_density.pooled)
    verdict = "agrees" if one and parabolic else "differs"
    why = (
        f"{'one curve' if one else 'not one curve'}: the N's curves against the pooled one give "
        f"chi2/dof = {chi2:.3g}"
        if chi2 is not None
        else "no pooled curve"
    )
    why += "; each N's own slope " + (
        "changes sign from low to high density" if parabolic else "does not change sign"
    )
    return Section(
        "fig_fdtube",
        "Fig. fdtube — flux–density curves of N = 150 … 337",
        "a well defined, parabolic (traffic-like) flux–density curve shared by all N, slope "
        "negative at low density and positive at high density",
        f"{len(groups)} curves (seeds of each N pooled), consistency chi2/dof = "
        + (f"{chi2:.3g}" if chi2 is not None else "n/a")
        + "; own slopes "
        + ", ".join(f"{r['N']}: {r['dj/dn at <n>, own curves (mean over seeds)']}" for r in rows)
        + (
            f"; J(n) of the homogeneous states (each N's <n> against <n> v_cm, between "
            f"seeds): {eq.to_json()['model']}, chi2/dof {eq.chi2_dof:.3g}"
            if eq is not None
            else "; no J(n) from homogeneous states (fewer than three densities)"
        ),
        verdict,
        why,
        ([str(fig.relative_to(ctx.out))] if fig else []) + states_fig,
        f"granwaves analyze {wf.directory}/runs/* -o fdtube",
        rows + states_rows,
    )


def fig_dtube(ctx: Context) -> list[Section]:
    wf = run_workflow("fig_dtube", ctx.out, ctx.jobs, ctx.quick)
    rows, figs, dynamic = [], [], []
    for g in sorted(point_groups(wf), key=lambda g: g.scenario.contact.gamma_n):
        gamma = g.scenario.contact.gamma_n
        dyn = [b for b in g.analysis.branches if b.verdict == "dynamic" and not b.weak_only]
        dynamic.append(bool(dyn))
        lead = g.analysis.leading_branch
        rows.append(
            {
                "gamma_n": gamma,
                "dt": g.scenario.run.dt,
                "seeds": len(g.analysis.runs),
                "leading branch": pm(lead.speed.mean, lead.speed.err) if lead else "none",
                "growth rate (1/s)": pm(lead.growth.mean, lead.growth.err, 3) if lead else "n/a",
                "verdict": lead.verdict if lead else "n/a",
                "dynamic branches": len(dyn),
            }
        )
        f = ctx.figure(wf.run_dir(g.point) / "density.png", f"dtube_gamma{gamma:g}.png")
        figs += [f] if f else []
    none = not any(dynamic)
    return [
        Section(
            "fig_dtube",
            "Fig. dtube — larger gamma_n, no dynamic instability",
            "no sign of dynamic waves for gamma_n = 1e3, 2e3, 3e3",
            "; ".join(
                f"gamma_n={r['gamma_n']:g}: growth {r['growth rate (1/s)']}, {r['verdict']}"
                for r in rows
            ),
            "agrees" if none else "differs",
            "no branch whose contrast grows significantly (errors between seeds)"
            if none
            else "a growing (dynamic) branch at some gamma_n (see table)",
            figs,
            wf.command(),
            rows,
        )
    ]
