"""Issue 21's sections: the static-friction regime map per start (and per tangential law),
the Janssen fit of settled columns, the long mu_wp = 0.6 run.

Regimes are outcomes (:func:`granwaves.analysis.regimes.flow_regime`), validity is
measured (:mod:`granwaves.overlaps`); each map point gives the fraction of its seeds in
each regime with a 68 % Wilson interval (:mod:`granwaves.analysis.binomial`), the largest
recorded overlaps over its seeds and the walls' share of the weight.

Collecting: with ``GRANWAVES_REPORT_COLLECT_ONLY=1`` the full report uses the runs its
sweep directories already hold (a sweep cut short) and says how many there are, instead
of running the missing ones. ``--quick`` runs mu_wp = 0.5 and 1.2 of each start only,
one seed, 1 s of flow; the numpy-engine study (the tangential law) is not in --quick.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from granwaves.analysis.binomial import fraction_with_interval
from granwaves.analysis.janssen import criterion, derived, fit_janssen, janssen_profile
from granwaves.analysis.pipeline import analyze_point
from granwaves.analysis.regimes import REGIMES
from granwaves.engines.settle import SETTLED_CSV, cache_root
from granwaves.model import ScenarioModel
from granwaves.report.common import REPORT_OPTIONS, Context, Section, pm, seedless
from granwaves.report.runs import WorkflowRuns, run_points, workflow_file
from granwaves.rundir import read_manifest
from granwaves.sweep.execute import run_local
from granwaves.sweep.plan import load_plan, swept_keys
from granwaves.sweep.table import write_table

STARTS = ("spaced", "settled", "lattice")
#: the paper's regimes (section "Waves with static friction"): mu_wp <= 0.6 regime 2
#: ("constantly increase their speeds": here free fall), >= 1.0 static, steady between
QUICK_MU = (0.5, 1.2)


def paper_regime(mu: float) -> str:
    if mu <= 0.6:
        return "free fall"
    if mu >= 1.0:
        return "static column"
    return "steady waves"


def _collect_only() -> bool:
    return os.environ.get("GRANWAVES_REPORT_COLLECT_ONLY") == "1"


def workflow(name: str, ctx: Context, engine: str = "lammps", quick_filter=None) -> WorkflowRuns:
    """Run (or, collecting, read) ``workflows/<name>.toml`` for the report."""

    source = workflow_file(name)
    points = load_plan(source)
    if ctx.quick and quick_filter is not None:
        points = [p for p in points if quick_filter(p)]
    if engine == "lammps" and not (_collect_only() and not ctx.quick):
        return run_points(name, source, points, ctx.out, ctx.jobs, ctx.quick)
    directory = ctx.out / "runs" / name
    directory.mkdir(parents=True, exist_ok=True)
    if not _collect_only():
        run_local(directory, points, min(ctx.jobs, len(points)), engine, True, lambda row: None)
    table = write_table(directory, swept_keys(points), points) if not _collect_only() else None
    return WorkflowRuns(name, directory, points, table)


def finished_groups(wf: WorkflowRuns) -> list[tuple[ScenarioModel, list[Path], int]]:
    """(scenario of the lowest seed, finished run dirs, planned seeds) per point."""
    groups: dict[str, list] = {}
    for p in wf.points:
        groups.setdefault(seedless(p), []).append(p)
    out = []
    for pts in groups.values():
        pts = sorted(pts, key=lambda p: p.scenario.particles.seed)
        dirs = []
        for p in pts:
            status = (read_manifest(wf.run_dir(p), strict=True) or {}).get("status")
            if status in ("ok", "failed"):
                dirs.append(wf.run_dir(p))
        out.append((pts[0].scenario, dirs, len(pts)))
    return out


def point_row(scenario: ScenarioModel, dirs: list[Path], planned: int) -> dict | None:
    """One map point: regime counts with intervals, overlaps, wall share, a/g."""
    if not dirs:
        return None
    a = analyze_point(dirs, REPORT_OPTIONS)
    n = len(a.runs) + (len(dirs) - len(a.runs))
    counts = {k: round(v * n) for k, v in a.regime_fractions.items()}
    pair = [r.validity.recorded.get("pair") for r in a.runs if r.validity.recorded]
    sampled = [r.validity.recorded.get("pair_sampled") for r in a.runs if r.validity.recorded]
    wall = [r.validity.recorded.get("wall") for r in a.runs if r.validity.recorded]
    share = [r.regime.get("wall_force_fraction") for r in a.runs]
    accel = [r.regime.get("acceleration_over_g") for r in a.runs]
    t0_share = []
    for d in dirs:
        m = read_manifest(d, strict=True) or {}
        if "settled" in m:
            t0_share.append(m["settled"].get("wall_fraction"))

    def top(xs, bound=True):
        if bound and any(x is None for x in xs):
            return "beyond the bound"  # in at least one seed
        xs = [x for x in xs if x is not None]
        return f"{max(xs):.3f}" if xs else "-"

    def mean(xs):
        xs = [x for x in xs if x is not None]
        return f"{np.mean(xs):.2f}" if xs else "-"

    row = {
        "mu_wp": scenario.wall.mu,
        "seeds": f"{n}/{planned}",
        "regimes (68 % Wilson)": "; ".join(
            f"{k} {fraction_with_interval(counts[k], n)}" for k in REGIMES if counts.get(k)
        ),
        "majority": max(counts, key=counts.get) if counts else None,
        "paper": paper_regime(scenario.wall.mu),
        "max overlap pair (recorded / sampled)": f"{top(pair)} / {top(sampled, False)}",
        "max overlap wall": top(wall, False),
        "wall share of weight (run)": mean(share),
        "wall share at t=0": mean(t0_share) if t0_share else "-",
        "a/g": mean(accel),
        "failed (Lost atoms)": len(dirs) - len(a.runs),
    }
    return row


def _quick_mu(p) -> bool:
    return p.scenario.wall.mu in QUICK_MU


def regime_map(ctx: Context) -> list[Section]:
    """The map mu_wp x start, fractions of seeds per regime, against the paper's regimes."""
    rows, commands, agree_all = [], [], True
    for start in STARTS:
        wf = workflow(f"regime_map_{start}", ctx, quick_filter=_quick_mu)
        commands.append(f"granwaves sweep workflows/regime_map_{start}.toml -j 1")
        for model, dirs, planned in sorted(finished_groups(wf), key=lambda g: g[0].wall.mu):
            row = point_row(model, dirs, planned)
            if row is None:
                rows.append({"start": start, "mu_wp": model.wall.mu, "seeds": f"0/{planned}"})
                continue
            agree_all &= row["majority"] == row["paper"]
            rows.append({"start": start, **row})
    summary = "; ".join(
        f"{r['start']} mu_wp={r['mu_wp']:g}: {r.get('regimes (68 % Wilson)', 'not run')}"
        for r in rows
    )
    return [
        Section(
            "regime_map",
            "Regime map: mu_wp x start (spaced, settled, lattice), fractions of seeds",
            "mu_wp <= 0.6 accelerating (regime 2, here 'free fall'), 0.6 < mu_wp < 1.0 steady "
            "waves, mu_wp >= 1.0 static column(s)",
            summary,
            "agrees" if agree_all and rows else "differs",
            "validity from the recorded overlaps over the mean diameter, the largest over "
            "the seeds in the table (exact every step: the workflows set run.overlap_record "
            "= exact, granwaves.engines.exact_overlaps; a run made without it falls back on "
            "the deck's per-step bound, else the impact-speed inference); a run above "
            "0.25 d or one that lost a disc is invalid; regimes as outcomes with the walls' "
            "share of the weight; intervals are 68 % Wilson intervals over the seeds. Where "
            "the majority is not the paper's regime the row says what occurs instead",
            [],
            " ; ".join(commands),
            rows,
        )
    ]


def tangential_law(ctx: Context) -> list[Section]:
    """The paper's tangential law beside LAMMPS's on the reference DEM, settled start."""
    if ctx.quick:
        return []
    wf = workflow("tangential_law", ctx, engine="numpy")
    rows = []
    key = lambda g: (g[0].wall.mu, g[0].contact.tangential)  # noqa: E731
    for model, dirs, planned in sorted(finished_groups(wf), key=key):
        row = point_row(model, dirs, planned)
        base = {"tangential law": model.contact.tangential}
        rows.append({**base, **(row or {"mu_wp": model.wall.mu, "seeds": f"0/{planned}"})})
    return [
        Section(
            "tangential_law",
            "The paper's tangential law (eq. fshear, total shear displacement) vs LAMMPS's "
            "truncated spring: regime fractions, numpy engine, settled start",
            "not tried in the paper against another law (its own law: total displacement)",
            "; ".join(
                f"{r['tangential law']} mu_wp={r['mu_wp']:g}: {r.get('regimes (68 % Wilson)', '-')}"
                for r in rows
            ),
            "answered",
            "both laws from the same settled starts (each settled with its own law); "
            "20 000 steps (1 s) per run",
            [],
            "granwaves sweep workflows/tangential_law.toml --engine numpy -j 1",
            rows,
        )
    ]


def janssen_section(ctx: Context) -> list[Section]:
    """Janssen fits of the settled columns of the map (mu_wp >= 1.0), per seed."""

    wf = workflow("regime_map_settled", ctx, quick_filter=_quick_mu)
    rows = []
    for model, dirs, _ in sorted(finished_groups(wf), key=lambda g: g[0].wall.mu):
        mu, width, gravity = model.wall.mu, model.geometry.width, model.run.gravity
        fits = []
        for d in dirs:
            m = read_manifest(d, strict=True) or {}
            key = (m.get("settled") or {}).get("cache_key")
            csv = cache_root() / str(key) / SETTLED_CSV
            if not key or not csv.exists():
                continue
            prof = janssen_profile(csv, width, model.particles.density, gravity)
            f = fit_janssen(prof)
            if f.get("P_s") is None:
                continue
            f.update(derived(f, mu, width, gravity))
            f.update(criterion(f["P_s"], mu, f["rho_b"], width, gravity))
            fits.append(f)
        if not fits:
            continue

        ps, lam, k, mu_eff, ratio = (
            _mean_err([f[x] for f in fits])
            for x in ("P_s", "lambda", "K", "mu_eff", "rho_g_W_over_P_s")
        )
        janssen = np.mean([f["rho_b"] for f in fits]) * gravity / (2 * mu)
        static = sum(f["static_by_paper"] for f in fits)
        observed = analyze_point(dirs, REPORT_OPTIONS).regime_fractions.get("static column", 0)
        rows.append(
            {
                "mu_wp": mu,
                "columns": len(fits),
                "P_s (dyn/cm, per wall)": pm(*ps, digits=0),
                "lambda (cm)": pm(*lam, digits=2),
                "K": pm(*k, digits=2),
                "mu_eff = rho_b g W / (2 P_s)": pm(*mu_eff, digits=3),
                "rho g W / P_s": pm(*ratio, digits=3),
                "paper's criterion mu > rho g W / P_s": f"{static}/{len(fits)} static",
                "Janssen P_s = rho_b g W / (2 mu_wp)": f"{janssen:.0f}",
                "observed static": f"{round(observed * len(dirs))}/{len(dirs)}",
            }
        )
    if not rows:
        return []
    return [
        Section(
            "janssen",
            "Janssen's law in the settled columns: wall normal stress against depth",
            "a static column when rho g W < mu P_s (P_s the static pressure on the wall)",
            "; ".join(
                f"mu_wp={r['mu_wp']:g}: P_s {r['P_s (dyn/cm, per wall)']}, lambda "
                f"{r['lambda (cm)']}, K {r['K']}, rho g W/P_s {r['rho g W / P_s']}"
                for r in rows
            ),
            "answered",
            "fit P_s (1 - exp(-z/lambda)) to the side walls' normal force per length per "
            "depth bin (1 cm) of each settled column at t = 0 (before the floor goes); mean "
            "+- error over the seeds. A saturation far above Janssen's rho_b g W / (2 mu_wp) "
            "is stress locked in by the pour (the mobilised friction mu_eff < mu_wp). The "
            "criterion, evaluated with each column's own P_s, is set against the regime the "
            "column then has (observed static)",
            [],
            "granwaves sweep workflows/regime_map_settled.toml -j 1",
            rows,
        )
    ]


def _mean_err(xs: list[float]) -> tuple[float, float | None]:
    """Mean and its error over the seeds (None with one seed)."""
    a = np.array(xs, float)
    return float(a.mean()), (float(a.std(ddof=1) / np.sqrt(len(a))) if len(a) > 1 else None)


def long_mu_06(ctx: Context) -> list[Section]:
    """The long mu_wp = 0.6 runs (300 000 steps): still regime 2 or steady?"""
    if ctx.quick:
        return []
    wf = workflow("mu_wp_06_long", ctx)
    rows = []
    key = lambda g: g[0].particles.init  # noqa: E731
    for model, dirs, planned in sorted(finished_groups(wf), key=key):
        row = point_row(model, dirs, planned)
        rows.append({"start": model.particles.init, **(row or {"seeds": f"0/{planned}"})})
    return [
        Section(
            "mu_wp_06_long",
            "The long mu_wp = 0.6 run (300 000 steps)",
            "mu_wp = 0.6 reaches a steady state at about 100 000 iterations",
            "; ".join(f"{r['start']}: {r.get('regimes (68 % Wilson)', 'not run')}" for r in rows),
            "agrees"
            if rows and all(r.get("majority") == "steady waves" for r in rows)
            else "differs",
            "the regime over the run's second half (granwaves.analysis.regimes)",
            [],
            "granwaves sweep workflows/mu_wp_06_long.toml -j 1",
            rows,
        )
    ]


def friction_map_sections(ctx: Context) -> list[Section]:
    """Every issue-21 section, in order."""
    return [
        *regime_map(ctx),
        *tangential_law(ctx),
        *janssen_section(ctx),
        *long_mu_06(ctx),
    ]
