"""The frictionless tube: Fig. mdtube, Table vdense (per wave branch), Fig. fdtube (per-N
curves and their consistency test), Fig. dtube (larger gamma_n)."""

from __future__ import annotations

import math

from granwaves.analysis.pipeline import AnalysisOptions, analyze_point, pooling_consistency
from granwaves.report import paper
from granwaves.report.common import Context, PointGroup, Section, agree, pm, point_groups
from granwaves.report.runs import WorkflowRuns, run_workflow


def tube_sections(ctx: Context) -> list[Section]:
    wf = run_workflow("table_vdense", ctx.out, ctx.jobs, ctx.quick)
    groups = sorted(point_groups(wf), key=lambda g: g.spec["particles"]["count"])
    return [_fig_mdtube(ctx, wf, groups), _table_vdense(wf, groups), _fig_fdtube(ctx, wf, groups)]


def shown(group: PointGroup) -> list:
    """Branches found in at least half of the point's valid runs (at least one run)."""
    a = group.analysis
    need = max(1, math.ceil(0.5 * len(a.valid_runs)))
    return [b for b in a.branches if b.n_runs >= need]


def _fig_mdtube(ctx: Context, wf: WorkflowRuns, groups: list[PointGroup]) -> Section:
    g = next(g for g in groups if g.spec["particles"]["count"] == 225)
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
    rows, matched = [], {}
    for g in groups:
        n_part = g.spec["particles"]["count"]
        n_mean, v_paper, e_paper = paper.TABLE_VDENSE[n_part]
        a = g.analysis
        for b in shown(g):
            ok, z = agree(b.speed.mean, b.speed.err, v_paper, e_paper)
            matched[n_part] = matched.get(n_part, False) or (ok and not b.weak_only)
            rows.append(
                {
                    "N": n_part,
                    "<n>": n_mean,
                    "paper": pm(v_paper, e_paper),
                    "branch": b.direction + (" (weak)" if b.weak_only else ""),
                    "speed (between seeds)": pm(b.speed.mean, b.speed.err),
                    "seeds": f"{b.n_runs}/{b.n_runs_total}",
                    "chi2/dof": "n/a" if b.speed.chi2_dof is None else f"{b.speed.chi2_dof:.2g}",
                    "tangent dj/dn": pm(b.vs_tangent.reference, b.vs_tangent.reference_err),
                    "chord Δj/Δn": pm(b.vs_chord.reference, b.vs_chord.reference_err),
                    "v_cm": pm(b.vs_flow.reference, b.vs_flow.reference_err),
                    "verdict": b.verdict,
                    "z vs paper": round(z, 1) if math.isfinite(z) else "n/a",
                }
            )
        if a.n_invalid:
            rows.append({"N": n_part, "branch": f"{a.n_invalid} invalid runs excluded"})
    n_match = sum(matched.values())
    return Section(
        "table_vdense",
        "Table vdense — wave speed against the mean density, per wave branch",
        "-41 ± 2, 5 ± 9, 12 ± 11, 113 ± 4 cm/s for N = 150, 225, 280, 337: negative at low "
        "density, rising through zero to large positive values",
        f"{n_match} of {len(groups)} densities have a branch that agrees with the paper; "
        + "; ".join(
            f"N={g.spec['particles']['count']}: "
            + ", ".join(
                f"{b.direction} {pm(b.speed.mean, b.speed.err)} ({b.n_runs}/{b.n_runs_total}, "
                f"{b.verdict})"
                for b in shown(g)
                if not b.weak_only
            )
            for g in groups
        ),
        "agrees" if n_match == len(groups) else "differs",
        "each row is one wave followed through the seeds (errors between seeds; branches in "
        "at least half the seeds); the paper's speeds are compared with every branch (z)",
        [],
        wf.command(),
        rows,
    )


def _fig_fdtube(ctx: Context, wf: WorkflowRuns, groups: list[PointGroup]) -> Section:
    from granwaves.analysis.figures import plot_curves

    dirs = [wf.run_dir(p) for g in groups for p in g.points]
    dirs = [d for d in dirs if (d / "manifest.json").exists()]
    pooled = analyze_point(dirs, AnalysisOptions())
    per_n = [g.analysis.flux_density.pooled for g in groups]
    labels = [f"N = {g.spec['particles']['count']}" for g in groups]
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
        from granwaves.report.common import mean_of_runs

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
        + ", ".join(f"{r['N']}: {r['dj/dn at <n>, own curves (mean over seeds)']}" for r in rows),
        verdict,
        why,
        [str(fig.relative_to(ctx.out))] if fig else [],
        f"granwaves analyze {wf.directory}/runs/* -o fdtube",
        rows,
    )


def fig_dtube(ctx: Context) -> list[Section]:
    wf = run_workflow("fig_dtube", ctx.out, ctx.jobs, ctx.quick)
    rows, figs, dynamic = [], [], []
    for g in sorted(point_groups(wf), key=lambda g: g.spec["contact"]["gamma_n"]):
        gamma = g.spec["contact"]["gamma_n"]
        dyn = [b for b in g.analysis.branches if b.verdict == "dynamic" and not b.weak_only]
        dynamic.append(bool(dyn))
        lead = g.analysis.leading_branch
        rows.append(
            {
                "gamma_n": gamma,
                "dt": g.spec["run"]["dt"],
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
