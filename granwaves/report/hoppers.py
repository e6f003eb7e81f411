"""Hoppers: Fig. mdhop (upward and downward branches), Table vhop (only dynamic waves),
Fig. dhopper (contrast against gamma_n), Fig. mdohop (open hoppers, with friction)."""

from __future__ import annotations

from granwaves.binsfile import read_outflow_file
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
from granwaves.report.runs import run_points, run_workflow, workflow_file
from granwaves.report.wave_rows import shown_waves, wave_row, wave_text
from granwaves.sweep.plan import load_plan


def _contrast(g: PointGroup) -> tuple[float | None, float | None]:
    m = mean_of_runs([(r.density_contrast, None) for r in g.analysis.valid_runs])
    return m.mean, m.err


def _branch_text(b) -> str:
    return (
        f"{b.direction} {pm(b.speed.mean, b.speed.err)} ({b.n_runs}/{b.n_runs_total} seeds, "
        f"growth {pm(b.growth.mean, b.growth.err, 3)}, {b.verdict})"
    )


def _wave(analysis, direction: str, verdict: str | None = None):
    """The physical wave moving ``direction`` seen in most seeds (with ``verdict``)."""
    for w in shown_waves(analysis):
        if w.direction == direction and verdict in (None, w.verdict):
            return w
    return None


def _fig_mdhop(ctx: Context) -> Section:
    wf = run_workflow("fig_mdhop", ctx.out, ctx.jobs, ctx.quick)
    rows, figs = [], []
    up1 = down1 = tube_up = None
    for g in sorted(point_groups(wf), key=lambda g: g.scenario.geometry.half_angle_deg):
        theta = g.scenario.geometry.half_angle_deg
        a = g.analysis
        ref = paper.HOPPER_UPWARD if theta > 0 else paper.HOPPER_TUBE_REFERENCE
        for w in shown_waves(a):  # one row per physical wave (issue 23)
            rows.append({"theta": theta, **wave_row(w, ref if w.direction == "up" else None)})
        if theta == 1.0:
            up1, down1 = _wave(a, "up"), _wave(a, "down")
        if theta == 0.0:
            tube_up = _wave(a, "up")
        for n in ("density.png", "velocity.png"):
            f = ctx.figure(wf.run_dir(g.point) / n, f"mdhop_theta{theta:g}_{n}")
            figs += [f] if f else []
    ok, z = agree(
        up1.speed.mean if up1 else None, up1.speed.err if up1 else None, *paper.HOPPER_UPWARD
    )
    kinetic_up = up1 is not None and up1.verdict == "kinetic"
    dynamic_down = down1 is not None and down1.verdict == "dynamic"
    return Section(
        "fig_mdhop",
        "Fig. mdhop — hoppers theta = 0, 1, 4 deg: upward and downward waves",
        "theta = 1: an upward wave (113 ± 4, correlated with velocity: kinetic) and a downward "
        "one (no correlation, growing: dynamic); tube reference 93 ± 10",
        f"theta = 1: {wave_text(up1) if up1 else 'no upward wave'}; "
        f"{wave_text(down1) if down1 else 'no downward wave'}; tube (theta = 0): "
        f"{wave_text(tube_up) if tube_up else 'no upward wave'}",
        "agrees" if ok and kinetic_up and dynamic_down else "differs",
        f"upward speed z = {z:.1f} against the paper; upward wave "
        f"{up1.verdict if up1 else 'missing'}, downward wave "
        f"{down1.verdict if down1 else 'missing'} (the paper: kinetic and dynamic); one row "
        "per physical wave, its speed the tracking speed where tracked; the kinetic test "
        "uses the hoppers' own steady-state bins (no homogeneous states in a hopper)",
        figs,
        wf.command(),
        rows,
    )


def _table_vhop(ctx: Context) -> Section:
    wf = run_workflow("table_vhop", ctx.out, ctx.jobs, ctx.quick)
    rows, n_agree, n_dynamic = [], 0, 0
    for g in sorted(point_groups(wf), key=lambda g: g.scenario.geometry.half_angle_deg):
        theta = g.scenario.geometry.half_angle_deg
        vp, ep = paper.TABLE_VHOP[theta]
        dyn = _wave(g.analysis, "down", "dynamic")
        down = _wave(g.analysis, "down")
        if dyn is not None:
            n_dynamic += 1
            ok, z = agree(dyn.speed.mean, dyn.speed.err, vp, ep)
            n_agree += ok
            ours, verdict = pm(dyn.speed.mean, dyn.speed.err), "agrees" if ok else "differs"
        else:
            ours, z, verdict = "no dynamic wave found", float("nan"), "no dynamic wave"
        shown = down or dyn
        rows.append(
            {
                "theta": theta,
                "paper": pm(vp, ep),
                "ours (dynamic downward wave)": ours,
                "strongest downward wave": wave_text(down) if down else "none",
                **(
                    {k: v for k, v in wave_row(shown).items() if k not in ("wave", "speed")}
                    if shown
                    else {}
                ),
                "v_cm": pm(g.analysis.mean_flow.mean, g.analysis.mean_flow.err),
                "z": round(z, 1) if z == z else "n/a",
                "verdict (vs paper)": verdict,
            }
        )
    return Section(
        "table_vhop",
        "Table vhop — downward dynamic wave speed against theta",
        "-49 ± 3, -40 ± 5, -26 ± 4, -21 ± 5, -18 ± 4 for theta = 1, 2, 4, 6, 8: the magnitude "
        "falls as theta grows",
        ", ".join(f"{r['theta']:g}°: {r['ours (dynamic downward wave)']}" for r in rows),
        "agrees" if n_agree == len(rows) else "differs",
        f"a dynamic (growing) downward wave at {n_dynamic} of {len(rows)} angles, "
        f"{n_agree} agreeing with the paper; the other downward waves do not grow "
        "and are not the paper's dynamic waves (one row per physical wave, tracking "
        "speed beside Fourier and xcorr)",
        [],
        wf.command(),
        rows,
    )


def _fig_dhopper(ctx: Context) -> Section:
    wf = run_workflow("fig_dhopper", ctx.out, ctx.jobs, ctx.quick)
    rows, figs = [], []
    for g in sorted(point_groups(wf), key=lambda g: g.scenario.contact.gamma_n):
        gamma = g.scenario.contact.gamma_n
        c, ce = _contrast(g)
        lead = g.analysis.leading_branch
        rows.append(
            {
                "gamma_n": gamma,
                "seeds": len(g.analysis.runs),
                "density contrast": pm(c, ce, 3),
                "leading branch": _branch_text(lead) if lead else "none",
                "_c": (c, ce),
            }
        )
        f = ctx.figure(wf.run_dir(g.point) / "density.png", f"dhopper_gamma{gamma:g}.png")
        figs += [f] if f else []
    larger = all(
        a["_c"][0] is not None
        and b["_c"][0] is not None
        and b["_c"][0] - a["_c"][0] > 2.0 * ((a["_c"][1] or 0) ** 2 + (b["_c"][1] or 0) ** 2) ** 0.5
        for a, b in zip(rows[:-1], rows[1:], strict=True)
    )
    for r in rows:
        r.pop("_c")
    return Section(
        "fig_dhopper",
        "Fig. dhopper — theta = 1 deg hopper at gamma_n = 1e3, 2e3",
        "waves form earlier and their density contrast is larger for larger gamma_n",
        ", ".join(f"gamma_n={r['gamma_n']:g}: contrast {r['density contrast']}" for r in rows),
        "agrees" if larger else "differs",
        "the contrast grows with gamma_n beyond the scatter between seeds"
        if larger
        else "the contrast does not grow with gamma_n beyond the scatter between seeds",
        figs,
        wf.command(),
        rows,
    )


def _discharged(wf, g) -> str:
    """How far each seed's hopper emptied by the end; "clogged": the outflow stopped (no
    disc left in the last fifth of the run) with >= 1 % of the discs still inside (an
    arch over the opening)."""

    out, clogged = [], 0
    for p in g.points:
        path = wf.run_dir(p) / "outflow.dat"
        if path.exists():
            n_out = read_outflow_file(path)["n_out"]
            out.append(float(n_out[-1]) / p.scenario.particles.count)
            stopped = n_out[-1] == n_out[int(0.8 * (len(n_out) - 1))]
            clogged += bool(stopped and out[-1] < 0.99)
    shown = ", ".join(f"{100 * f:.0f} %" for f in out)
    return f"{shown} out (clogged {clogged}/{len(out)})" if out else "n/a"


def _fig_mdohop(ctx: Context) -> Section:
    source = workflow_file("fig_mdohop")
    points = load_plan(source)
    if ctx.quick:  # the 5-degree hopper's settling (2640 discs, ~35 s) is not in --quick
        points = [p for p in points if p.scenario.geometry.half_angle_deg == 1.0]
    wf = run_points("fig_mdohop", source, points, ctx.out, ctx.jobs, ctx.quick)
    rows, figs = [], []
    for g in point_groups(wf):
        theta, mu = g.scenario.geometry.half_angle_deg, g.scenario.contact.mu
        c, ce = _contrast(g)
        up = g.analysis.branch("up")
        rows.append(
            {
                "theta": theta,
                "mu": mu,
                "start": g.scenario.particles.init,  # the frictional hoppers: settled
                "seeds": len(g.analysis.runs),
                "discharged": _discharged(wf, g),
                "density contrast": pm(c, ce, 3),
                "upward branch": _branch_text(up) if up else "none",
                "_c": c,
                "_kinetic_up": up is not None and up.verdict == "kinetic",
            }
        )
        for n in ("density.png", "velocity.png"):
            f = ctx.figure(wf.run_dir(g.point) / n, f"mdohop_theta{theta:g}_mu{mu:g}_{n}")
            figs += [f] if f else []
    no_fric = [r for r in rows if r["mu"] == 0]
    fric = [r for r in rows if r["mu"] > 0]
    raises = bool(no_fric and fric) and all(
        f["_c"] is not None and n["_c"] is not None and f["_c"] > n["_c"]
        for f in fric
        for n in no_fric
    )
    kinetic = bool(fric) and all(r["_kinetic_up"] for r in fric)
    for r in rows:
        r.pop("_c"), r.pop("_kinetic_up")
    return Section(
        "fig_mdohop",
        "Fig. mdohop — open hoppers with and without static friction",
        "without friction hardly any density fluctuation; with mu = 0.5 upward kinetic waves",
        "; ".join(
            f"theta={r['theta']:g}, mu={r['mu']:g} ({r['start']}): {r['discharged']}, "
            f"contrast {r['density contrast']}, "
            f"up {r['upward branch']}"
            for r in rows
        ),
        "agrees" if raises and kinetic else "differs",
        (
            "friction raises the density contrast"
            if raises
            else "friction does not raise the contrast"
        )
        + "; "
        + (
            "upward kinetic branches with friction"
            if kinetic
            else "no upward kinetic branch in every frictional hopper"
        ),
        figs,
        wf.command(),
        rows,
    )


def hopper_sections(ctx: Context) -> list[Section]:
    return [_fig_mdhop(ctx), _table_vhop(ctx), _fig_dhopper(ctx), _fig_mdohop(ctx)]
