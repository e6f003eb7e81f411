"""The paper-exact contact law: radius classes against the single mapping at the mean radius."""

from __future__ import annotations

from granwaves.report.common import Context, Section, agree, pm, point_groups
from granwaves.report.runs import run_workflow
from granwaves.rundir import MANIFEST_FILE, read_manifest

#: radius classes of the paper-exact run: largest normal-force error 3.8 % on the paper's
#: radii (seed 1; up to 4.1 % over 16 seeds), against 32 % (up to 36 %) for the single
#: mapping at the mean radius; 2 % would need 16 classes (granwaves.contact)
EXACT_CLASSES = 8


def paper_exact_contact(ctx: Context) -> list[Section]:
    """The paper's tube with the single mapping at the mean radius (run.radius_classes = 0)
    and with the paper's kn delta^1.5 by radius classes (K = EXACT_CLASSES): mean flow
    velocity and leading wave branch of each, over seed replicas (errors between seeds)."""
    wf = run_workflow("paper_exact_contact", ctx.out, ctx.jobs, ctx.quick)
    rows, stats = [], {}
    for g in sorted(point_groups(wf), key=lambda g: g.scenario.run.radius_classes):
        k = g.scenario.run.radius_classes
        errors = [
            read_manifest(wf.run_dir(p), strict=True)["contact_classes"]
            for p in g.points
            if (wf.run_dir(p) / MANIFEST_FILE).exists()
        ]
        pair = max(e["largest_pair_error"] for e in errors)
        wall = max(e["largest_wall_error"] for e in errors)
        u = g.analysis.mean_flow
        lead = g.analysis.leading_branch
        c, ce = (lead.speed.mean, lead.speed.err) if lead else (None, None)
        stats[k] = (u.mean, u.err, c, ce, pair, wall)
        rows.append(
            {
                "radius_classes": k,
                "mapping": "mean radius" if k == 0 else "radius classes",
                "replicas": len(g.analysis.runs),
                "largest pair force error": f"{100 * pair:.1f} %",
                "largest wall force error": f"{100 * wall:.1f} %",
                "mean flow velocity (cm/s)": pm(u.mean, u.err),
                "leading wave branch (cm/s)": pm(c, ce)
                + (f" ({lead.direction}, {lead.n_runs}/{lead.n_runs_total})" if lead else ""),
            }
        )
    u0, ue0, c0, ce0, p0, w0 = stats[0]
    u8, ue8, c8, ce8, p8, w8 = stats[EXACT_CLASSES]

    def change(a, ea, b, eb, what: str) -> str:
        if a is None or b is None:
            return f"the {what} is not measured in both"
        same, z = agree(b, eb, a, ea)
        d, e = b - a, ((ea or 0.0) ** 2 + (eb or 0.0) ** 2) ** 0.5
        word = "within the statistical error" if same else "a significant change"
        return f"the {what} changes by {d:+.1f} ± {e:.1f} cm/s (z = {z:.1f}, {word})"

    significant = any(
        a is not None and b is not None and not agree(b, eb, a, ea)[0]
        for a, ea, b, eb in ((u0, ue0, u8, ue8), (c0, ce0, c8, ce8))
    )
    verdict = (
        f"with the paper's kn delta^1.5 to {100 * max(p8, w8):.1f} % (K = {EXACT_CLASSES}) instead "
        f"of {100 * max(p0, w0):.0f} % (one k_N at the mean radius), "
        + change(u0, ue0, u8, ue8, "mean flow velocity")
        + " and "
        + change(c0, ce0, c8, ce8, "leading wave branch")
        + (
            ": the mapping at the mean radius shifts the tube's flow; use radius classes "
            "for quantitative comparisons"
            if significant
            else ": the mean-radius mapping does not change the tube's results measurably"
        )
    )
    return [
        Section(
            "paper_exact_contact",
            "Paper-exact contact law — the tube with radius classes against the mean mapping",
            "normal force kn delta^1.5 for every contact, whatever the radii (no sqrt(R_eff)); "
            "granwaves maps k_N at the mean radius unless run.radius_classes > 0",
            "; ".join(
                f"K = {r['radius_classes']}: flow {r['mean flow velocity (cm/s)']} cm/s, wave "
                f"{r['leading wave branch (cm/s)']} cm/s, force error up to "
                f"{r['largest pair force error']} (pairs) / {r['largest wall force error']} (walls)"
                for r in rows
            ),
            "answered",
            verdict,
            [],
            wf.command(),
            rows,
        )
    ]
