"""Tubes with static friction: Fig. mdstube, the mu_wp regimes (fractions of seeds),
open question (b) (the L = 45 tube). Invalid runs (meaningless contact overlaps) and
failed runs ("Lost atoms") are counted, never analysed as physics."""

from __future__ import annotations

from granwaves.analysis.branches import build_branches
from granwaves.report import paper
from granwaves.report.common import (
    Context,
    PointGroup,
    Section,
    agree,
    fraction_text,
    pm,
    point_groups,
)
from granwaves.report.runs import run_workflow


def steady_branches(g: PointGroup) -> list:
    """Branches of the point's steady, valid runs only (no steady wave in the others)."""
    runs = [r for r in g.analysis.valid_runs if r.regime.get("regime") == "steady waves"]
    if not runs:
        return []
    record = sum(r.record_s for r in runs) / len(runs)
    return [b for b in build_branches(runs, record) if not b.weak_only]


def static_friction(ctx: Context) -> list[Section]:
    wf = run_workflow("fig_mdstube", ctx.out, ctx.jobs, ctx.quick)
    rows, figs, verdicts = [], [], []
    for g in sorted(point_groups(wf), key=lambda g: g.scenario.geometry.length):
        length = g.scenario.geometry.length
        n = len(g.analysis.runs) + g.n_failed
        branches = steady_branches(g)
        lead = branches[0] if branches else None
        want = paper.STATIC_TUBE_SPEED.get(length)
        v, e = (lead.speed.mean, lead.speed.err) if lead else (None, None)
        if want is not None:
            # "about -25": no error given; take 30 % of the value as the paper's
            ok, _ = agree(v, e, want[0], want[1] if want[1] else abs(want[0]) * 0.3)
        else:  # L = 45: "travels upwards with larger fluctuations"
            ok = v is not None and v > 0
        verdicts.append(ok)
        rows.append(
            {
                "L": length,
                "N": g.scenario.particles.count,
                "regimes": fraction_text(g.analysis.regime_fractions, n),
                "paper": pm(*want) if want else "upwards",
                "leading branch of the steady seeds": pm(v, e),
                "verdict": "agrees" if ok else "differs",
            }
        )
        f = ctx.figure(wf.run_dir(g.point) / "density.png", f"mdstube_L{length:g}.png")
        figs += [f] if f else []
    return [
        Section(
            "fig_mdstube",
            "Fig. mdstube — static friction (mu_pp = 0.5, mu_wp = 0.9), L = 15, 30, 45",
            "L = 15: a dense region travels at -86 ± 13; L = 30: about -25; L = 45: upwards",
            "; ".join(
                f"L={r['L']:g}: {r['leading branch of the steady seeds']} ({r['regimes']})"
                for r in rows
            ),
            "agrees" if all(verdicts) else "differs",
            "wave speeds from the steady seeds only; accelerating, static, invalid and failed "
            "seeds have no steady wave to compare",
            figs,
            wf.command(),
            rows,
        )
    ]


def _majority(fractions: dict[str, float]) -> str | None:
    return max(fractions, key=fractions.get) if fractions else None  # type: ignore[arg-type]


def mu_wp_regimes(ctx: Context) -> list[Section]:
    # the spaced start of the regime map (mu_wp_regimes.toml's settings, 8 seeds): its
    # runs serve both sections
    wf = run_workflow("regime_map_spaced", ctx.out, ctx.jobs, ctx.quick)
    rows, ok = [], True
    for g in sorted(point_groups(wf), key=lambda g: (g.scenario.wall.mu, g.scenario.run.steps)):
        mu = g.scenario.wall.mu
        n = len(g.analysis.runs) + g.n_failed
        fr = g.analysis.regime_fractions
        accel = [
            r.regime.get("acceleration_over_g")
            for r in g.analysis.runs
            if r.regime.get("acceleration_over_g") is not None
        ]
        invalid_accel = sum(
            1 for r in g.analysis.runs if r.regime.get("regime_if_valid") == "accelerating"
        )
        if mu <= paper.MU_WP_ACCELERATING_UP_TO:
            expected = "free fall"  # regime 2, "constantly increase their speeds" (issue 21)
        elif mu >= paper.MU_WP_STATIC_FROM:
            expected = "static column"
        else:
            expected = "steady waves"
        major = _majority(fr)
        if major == "accelerating" and expected == "free fall":
            major = "accelerating (not free)"
        ok &= major == expected
        rows.append(
            {
                "mu_wp": mu,
                "steps": g.scenario.run.steps,
                "seeds": n,
                "steady": f"{round(fr.get('steady waves', 0) * n)}/{n}",
                "free fall": f"{round(fr.get('free fall', 0) * n)}/{n}",
                "accelerating": f"{round(fr.get('accelerating', 0) * n)}/{n}",
                "intermittent": f"{round(fr.get('intermittent', 0) * n)}/{n}",
                "static": f"{round(fr.get('static column', 0) * n)}/{n}",
                "undetermined": f"{round(fr.get('undetermined', 0) * n)}/{n}",
                "invalid or failed": f"{round(fr.get('invalid', 0) * n)}/{n}",
                "of which accelerating when invalid": invalid_accel,
                "failed (Lost atoms)": g.n_failed,
                "a/g (analysed seeds)": ", ".join(f"{a:.2f}" for a in accel),
                "paper": expected,
            }
        )
    return [
        Section(
            "mu_wp",
            "Regimes of the static-friction tube against mu_wp (fractions of seeds)",
            "mu_wp <= 0.6 accelerating ('constantly increase their speeds': free fall), "
            "mu_wp >= 1.0 static column(s), steady waves between",
            "; ".join(
                f"mu_wp={r['mu_wp']:g}"
                + (f" ({r['steps']} steps)" if r["steps"] != 50000 else "")
                + f": free fall {r['free fall']}, steady {r['steady']}, accel. "
                f"{r['accelerating']}, intermittent {r['intermittent']}, static {r['static']}, "
                f"invalid/failed {r['invalid or failed']}"
                for r in rows
            ),
            "agrees" if ok else "differs",
            "the paper's regime is the majority of seeds at every mu_wp"
            if ok
            else "at some mu_wp the majority of seeds is not in the paper's regime: the regime "
            "of a frictional tube is a random outcome (see the fractions); steady only when "
            "dv_cm/dt is zero within 3 errors; invalid when contacts overlap > 0.25 d",
            [],
            wf.command(),
            rows,
        )
    ]


def question_b(ctx: Context) -> list[Section]:
    """The L = 45 static-friction tube: seeds at L = 15, 30, 45, steady ones' branches."""
    # the runs of Fig. mdstube (question_b_static_length.toml holds the same points
    # without the dump): one set of runs for both sections
    wf = run_workflow("fig_mdstube", ctx.out, ctx.jobs, ctx.quick)
    rows = []
    for g in sorted(point_groups(wf), key=lambda g: g.scenario.geometry.length):
        n = len(g.analysis.runs) + g.n_failed
        branches = steady_branches(g)
        rows.append(
            {
                "L": g.scenario.geometry.length,
                "seeds": n,
                "regimes": fraction_text(g.analysis.regime_fractions, n),
                "branches of the steady seeds": ", ".join(
                    f"{b.direction} {pm(b.speed.mean, b.speed.err)} ({b.n_runs} seeds, {b.verdict})"
                    for b in branches
                )
                or "none",
            }
        )
    l45 = next((r for r in rows if r["L"] == 45), None)
    return [
        Section(
            "question_b",
            "Open question (b): does the L = 45 static-friction dense region drift up?",
            "L = 15 and 30: downward; L = 45: upward, larger fluctuations, 'can not be explained'",
            "; ".join(
                f"L={r['L']:g}: {r['branches of the steady seeds']} ({r['regimes']})" for r in rows
            ),
            "answered",
            f"L = 45 over {l45['seeds']} seeds: regimes {l45['regimes']}; steady seeds' "
            f"branches: {l45['branches of the steady seeds']}"
            if l45
            else "no L = 45 runs",
            [],
            wf.command(),
            rows,
        )
    ]
