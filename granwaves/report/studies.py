"""One function per figure or table of the paper: run what it needs, compare, judge.

Each study returns :class:`Section` objects: the paper's number or claim, ours,
a one-line verdict ("agrees" / "differs" with the reason) and the figures. Two
numbers agree when they differ by less than two combined standard errors; a
density contrast grows when its growth rate is three standard errors above zero.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granwaves.report import paper
from granwaves.report.runs import WorkflowRuns, run_sweep_text, run_workflow, workflow_file
from granwaves.rundir import FIELDS_FILE, MANIFEST_FILE

AGREE_SIGMA = 2.0
#: a contrast "grows" when its growth rate exceeds this many standard errors (one-sided,
#: several gamma_n at once: 2 sigma would flag one run in twenty by chance)
GROWTH_SIGMA = 3.0


@dataclass
class Context:
    out: Path
    jobs: int
    quick: bool

    def figure(self, src: Path, name: str) -> str | None:
        """Copy a figure into OUT/figures and return its path relative to OUT."""
        if not src.exists():
            return None
        dest = self.out / "figures" / name
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(src, dest)
        return str(dest.relative_to(self.out))


@dataclass
class Section:
    key: str
    title: str
    paper: str
    ours: str
    verdict: str  # "agrees", "differs", "answered", "failed"
    why: str
    figures: list[str] = field(default_factory=list)
    command: str = ""
    table: list[dict] = field(default_factory=list)


def pm(value: float | None, err: float | None, digits: int = 1) -> str:
    if value is None or not math.isfinite(value):
        return "n/a"
    if err is None or not math.isfinite(err):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def agree(a: float | None, ea: float | None, b: float, eb: float | None) -> tuple[bool, float]:
    """|a - b| < 2 sqrt(ea^2 + eb^2); returns (agrees, z)."""
    if a is None or not math.isfinite(a):
        return False, math.nan
    sigma = math.hypot(ea or 0.0, eb or 0.0)
    if sigma == 0:
        return a == b, math.inf
    z = abs(a - b) / sigma
    return z < AGREE_SIGMA, z


def mean_of_runs(values: list[tuple[float, float]]) -> tuple[float | None, float | None]:
    """Mean over replicas; error = the larger of the scatter's standard error and the
    mean of the runs' own errors over sqrt(n)."""
    vals = [(v, e) for v, e in values if v is not None and math.isfinite(v)]
    if not vals:
        return None, None
    v = np.array([x for x, _ in vals])
    e = np.array([y if y is not None and math.isfinite(y) else 0.0 for _, y in vals])
    n = len(v)
    scatter = float(v.std(ddof=1) / math.sqrt(n)) if n > 1 else 0.0
    own = float(np.sqrt(np.sum(e**2)) / n)
    return float(v.mean()), max(scatter, own)


def run_failure(wf: WorkflowRuns, point) -> str | None:
    """The engine's error of a failed run (e.g. LAMMPS "Lost atoms"), else None."""
    import json

    path = wf.run_dir(point) / MANIFEST_FILE
    manifest = json.loads(path.read_text()) if path.exists() else {}
    return manifest.get("error") if manifest.get("status") == "failed" else None


def run_analysis(wf: WorkflowRuns, point) -> dict:
    a = wf.analysis(point)
    if a is None:
        raise RuntimeError(f"{wf.run_dir(point)}: no analysis.json (did the run fail?)")
    return a["runs"][0]


def waves_by_direction(run: dict) -> dict[str, dict]:
    """The strongest up and down wave of a run's analysis (first listed = strongest)."""
    out: dict[str, dict] = {}
    for w in (run.get("waves") or {}).get("waves") or []:
        if w.get("speed") is not None and w["direction"] not in out:
            out[w["direction"]] = w
    chars = {c["direction"]: c for c in run.get("character") or [] if "direction" in c}
    for d, w in out.items():
        w["character"] = chars.get(d)
    return out


def density_contrast(run_dir: Path) -> float:
    """Time-averaged std over bins of the density fluctuation (about each bin's mean)."""
    from granwaves.fields import Fields

    f = Fields.load(run_dir / FIELDS_FILE)
    n = f.density[len(f.time) // 10 :]
    return float(np.nanmean(np.nanstd(n - n.mean(axis=0), axis=1)))


# ---------------------------------------------------------------- theory -----
def fig_dvsk(ctx: Context) -> list[Section]:
    from granwaves.theory.continuum import ContinuumSetup, run_and_measure
    from granwaves.theory.figures import plot_space_time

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


# ---------------------------------------------------------------- tubes ------
def tube_sections(ctx: Context) -> list[Section]:
    wf = run_workflow("table_vdense", ctx.out, ctx.jobs, ctx.quick)
    sections = [_fig_mdtube(ctx, wf), _table_vdense(ctx, wf), _fig_fdtube(ctx, wf)]
    return sections


def _fig_mdtube(ctx: Context, wf: WorkflowRuns) -> Section:
    p = next(p for p in wf.points if p.spec["particles"]["count"] == 225)
    run = run_analysis(wf, p)
    figs = [ctx.figure(wf.run_dir(p) / n, f"mdtube_{n}") for n in ("density.png", "velocity.png")]
    r = run.get("correlation")
    kinetic = run.get("verdict") == "kinetic"
    return Section(
        "fig_mdtube",
        "Fig. mdtube — density and velocity fields of the N = 225 tube",
        "regions of high density form and travel at almost constant velocity; particles are "
        "slower in dense regions",
        f"dominant wave {pm(run.get('wave_speed'), run.get('wave_speed_err'))} cm/s, "
        f"density–speed correlation {pm(r, run.get('correlation_err'), 2)}, "
        f"verdict {run.get('verdict')}",
        "agrees" if kinetic else "differs",
        "travelling dense regions, slow particles in them (kinetic)"
        if kinetic
        else f"our verdict is {run.get('verdict')}",
        [f for f in figs if f],
        wf.command(),
    )


def _table_vdense(ctx: Context, wf: WorkflowRuns) -> Section:
    rows, n_agree = [], 0
    for n_part, (n_mean, v_paper, e_paper) in paper.TABLE_VDENSE.items():
        pts = [p for p in wf.points if p.spec["particles"]["count"] == n_part]
        runs = [run_analysis(wf, p) for p in pts]
        v, e = mean_of_runs([(r.get("wave_speed"), r.get("wave_speed_err")) for r in runs])
        s, se = mean_of_runs([(r.get("flux_slope"), r.get("flux_slope_err")) for r in runs])
        ok, z = agree(v, e, v_paper, e_paper)
        n_agree += ok
        rows.append(
            {
                "N": n_part,
                "<n>": n_mean,
                "paper": pm(v_paper, e_paper),
                "ours": pm(v, e),
                "runs": len(runs),
                "dj/dn (ours)": pm(s, se),
                "z": round(z, 1),
                "verdict": "agrees" if ok else "differs",
            }
        )
    means = [(r["N"], _value(r["ours"])) for r in rows if _value(r["ours"]) is not None]
    rising = len(means) > 1 and all(
        b > a for (_, a), (_, b) in zip(means[:-1], means[1:], strict=True)
    )
    crosses = bool(means) and means[0][1] < 0 < means[-1][1]
    trend = (
        ("rise with density" + (" through zero" if crosses else ""))
        if rising
        else "do not rise monotonically with density"
    )
    return Section(
        "table_vdense",
        "Table vdense — kinetic wave speed against the mean density",
        "-41 ± 2, 5 ± 9, 12 ± 11, 113 ± 4 cm/s for N = 150, 225, 280, 337: negative at low "
        "density, rising through zero to large positive values",
        f"{n_agree} of 4 agree within 2 sigma; "
        + ", ".join(f"N={r['N']}: {r['ours']}" for r in rows),
        "agrees" if n_agree == 4 else "differs",
        f"our speeds {trend}"
        + (
            ""
            if n_agree == 4
            else "; the magnitudes at the low and high densities are smaller "
            "than the paper's (z in the table)"
        ),
        [],
        wf.command(),
        rows,
    )


def _value(text: str) -> float | None:
    """The number in front of a "v ± e" cell."""
    try:
        return float(text.split("±")[0])
    except ValueError:
        return None


def _fig_fdtube(ctx: Context, wf: WorkflowRuns) -> Section:
    from granwaves.analysis.fieldsio import load_run
    from granwaves.analysis.report import analyze_runs, write_outputs

    runs = [load_run(wf.run_dir(p)) for p in wf.points]
    out = ctx.out / "fdtube"
    analysis = write_outputs(analyze_runs(runs), runs, out, figures=True)
    fig = ctx.figure(out / "flux_density.png", "fdtube_flux_density.png")
    flux = analysis["flux_density"]
    fit = flux.get("fit") or {}
    slopes = sorted(
        (r["mean_density"], r.get("flux_slope_pooled"), r.get("flux_slope_pooled_err"))
        for r in analysis["runs"]
    )
    lo, hi = slopes[0], slopes[-1]
    parabolic = bool(fit) and lo[1] is not None and hi[1] is not None and lo[1] < 0 < hi[1]
    rows = [{"<n>": round(n, 2), "pooled dj/dn": pm(v, e)} for n, v, e in slopes]
    return Section(
        "fig_fdtube",
        "Fig. fdtube — flux–density curve pooled over N = 150 … 337",
        "a well defined, parabolic (traffic-like) flux–density curve, slope negative at low "
        "density and positive at high density",
        f"pooled curve from {len(runs)} runs (fit degree {fit.get('degree')}): slope "
        f"{pm(lo[1], lo[2])} at n = {lo[0]:.1f}, {pm(hi[1], hi[2])} at n = {hi[0]:.1f}",
        "agrees" if parabolic else "differs",
        (
            "slope negative at low and positive at high density: traffic-like"
            if parabolic
            else "the slope does not change sign across the densities"
        )
        + "".join(f"; {note}" for note in flux.get("notes") or []),
        [fig] if fig else [],
        f"granwaves analyze {wf.directory}/runs/* -o fdtube",
        rows,
    )


def fig_dtube(ctx: Context) -> list[Section]:
    wf = run_workflow("fig_dtube", ctx.out, ctx.jobs, ctx.quick)
    rows, figs, dynamic = [], [], []
    for p in wf.points:
        run = run_analysis(wf, p)
        g = p.spec["contact"]["gamma_n"]
        growth, gerr = run.get("contrast_growth_rate"), run.get("contrast_growth_rate_err")
        grows = growth is not None and gerr is not None and growth > GROWTH_SIGMA * gerr
        dynamic.append(grows or run.get("verdict") == "dynamic")
        rows.append(
            {
                "gamma_n": g,
                "dt": p.spec["run"]["dt"],
                "wave": pm(run.get("wave_speed"), run.get("wave_speed_err")),
                "growth rate (1/s)": pm(growth, gerr, 3),
                "verdict": run.get("verdict"),
            }
        )
        f = ctx.figure(wf.run_dir(p) / "density.png", f"dtube_gamma{g:g}.png")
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
            "no significant contrast growth at any gamma_n"
            if none
            else "a growing contrast at some gamma_n (see table)",
            figs,
            wf.command(),
            rows,
        )
    ]


def static_friction(ctx: Context) -> list[Section]:
    wf = run_workflow("fig_mdstube", ctx.out, ctx.jobs, ctx.quick)
    rows, figs, verdicts = [], [], []
    for p in wf.points:
        run = run_analysis(wf, p)
        length = p.spec["geometry"]["length"]
        v, e = run.get("wave_speed"), run.get("wave_speed_err")
        want = paper.STATIC_TUBE_SPEED.get(length)
        regime = (run.get("regime") or {}).get("regime")
        if want is not None:
            # "about -25": no error given; take 30 % of the value as the paper's
            ok, _ = agree(v, e, want[0], want[1] if want[1] else abs(want[0]) * 0.3)
        else:  # L = 45: "travels upwards with larger fluctuations"
            ok = v is not None and v > 0
        verdicts.append(ok)
        rows.append(
            {
                "L": length,
                "N": p.spec["particles"]["count"],
                "regime": regime,
                "paper": pm(*want) if want else "upwards",
                "ours": pm(v, e),
                "verdict": "agrees" if ok else "differs",
            }
        )
        f = ctx.figure(wf.run_dir(p) / "density.png", f"mdstube_L{length:g}.png")
        figs += [f] if f else []
    regimes = {r["regime"] for r in rows}
    why = (
        "our mu_wp = 0.9 tubes are "
        + ", ".join(sorted(str(r) for r in regimes))
        + "; where they accelerate there is no steady wave to compare"
    )
    return [
        Section(
            "fig_mdstube",
            "Fig. mdstube — static friction (mu_pp = 0.5, mu_wp = 0.9), L = 15, 30, 45",
            "L = 15: a dense region travels at -86 ± 13; L = 30: about -25; L = 45: upwards",
            "; ".join(f"L={r['L']:g}: {r['ours']} ({r['regime']})" for r in rows),
            "agrees" if all(verdicts) else "differs",
            why,
            figs,
            wf.command(),
            rows,
        )
    ]


def mu_wp_regimes(ctx: Context) -> list[Section]:
    wf = run_workflow("mu_wp_regimes", ctx.out, ctx.jobs, ctx.quick)
    rows = []
    for p in wf.points:
        failure = run_failure(wf, p)
        reg = {} if failure else (run_analysis(wf, p).get("regime") or {})
        rows.append(
            {
                "mu_wp": p.spec["wall"]["mu"],
                "steps": p.spec["run"]["steps"],
                "regime": reg.get("regime") or f"run failed: {failure}",
                "a/g": round(reg.get("acceleration_over_g") or math.nan, 3),
            }
        )
    rows.sort(key=lambda r: (r["mu_wp"], r["steps"]))
    acc = [r["mu_wp"] for r in rows if r["regime"] == "accelerating"]
    sta = [r["mu_wp"] for r in rows if r["regime"] == "static column"]
    acc_up_to = max(acc) if acc else None
    static_from = min(sta) if sta else None
    ok = acc_up_to == paper.MU_WP_ACCELERATING_UP_TO and static_from == paper.MU_WP_STATIC_FROM
    return [
        Section(
            "mu_wp",
            "Regimes of the static-friction tube against mu_wp",
            "mu_wp <= 0.6 accelerating, mu_wp >= 1.0 static column(s), steady waves between",
            f"accelerating up to mu_wp = {acc_up_to}, static from mu_wp = {static_from}",
            "agrees" if ok else "differs",
            "thresholds as the paper's"
            if ok
            else "the thresholds move: see the table (regime from the centre-of-mass velocity)",
            [],
            wf.command(),
            rows,
        )
    ]


# ---------------------------------------------------------------- hoppers ----
def hopper_sections(ctx: Context) -> list[Section]:
    out = []
    wf = run_workflow("fig_mdhop", ctx.out, ctx.jobs, ctx.quick)
    rows, figs = [], []
    up1 = tube_up = None
    for p in wf.points:
        theta = p.spec["geometry"]["half_angle_deg"]
        run = run_analysis(wf, p)
        w = waves_by_direction(run)
        for d in ("up", "down"):
            if d in w:
                c = w[d].get("character") or {}
                rows.append(
                    {
                        "theta": theta,
                        "direction": d,
                        "speed": pm(w[d]["speed"], w[d]["stderr"]),
                        "correlation": pm(c.get("correlation"), c.get("correlation_stderr"), 2),
                        "growth (1/s)": pm(c.get("growth_rate"), c.get("growth_rate_stderr"), 3),
                        "verdict": c.get("verdict"),
                    }
                )
        if "up" in w and theta == 1.0:
            up1 = (w["up"]["speed"], w["up"]["stderr"])
        if "up" in w and theta == 0.0:
            tube_up = (w["up"]["speed"], w["up"]["stderr"])
        for n in ("density.png", "velocity.png"):
            f = ctx.figure(wf.run_dir(p) / n, f"mdhop_theta{theta:g}_{n}")
            figs += [f] if f else []
    ok, z = agree(*(up1 or (None, None)), *paper.HOPPER_UPWARD)
    out.append(
        Section(
            "fig_mdhop",
            "Fig. mdhop — hoppers theta = 0, 1, 4 deg: upward and downward waves",
            "theta = 1: an upward wave (113 ± 4, correlated with velocity: kinetic) and a downward "
            "one (no correlation, growing: dynamic); tube reference 93 ± 10",
            f"theta = 1 upward {pm(*(up1 or (None, None)))}, tube upward "
            f"{pm(*(tube_up or (None, None)))}",
            "agrees" if ok else "differs",
            f"upward speed z = {z:.1f} against the paper"
            if math.isfinite(z)
            else "no upward wave found at theta = 1",
            figs,
            wf.command(),
            rows,
        )
    )

    wf = run_workflow("table_vhop", ctx.out, ctx.jobs, ctx.quick)
    rows, n_agree = [], 0
    for p in wf.points:
        theta = p.spec["geometry"]["half_angle_deg"]
        down = waves_by_direction(run_analysis(wf, p)).get("down")
        v, e = (down["speed"], down["stderr"]) if down else (None, None)
        vp, ep = paper.TABLE_VHOP[theta]
        ok, z = agree(v, e, vp, ep)
        n_agree += ok
        rows.append(
            {
                "theta": theta,
                "paper": pm(vp, ep),
                "ours": pm(v, e),
                "z": round(z, 1),
                "verdict": "agrees" if ok else "differs",
            }
        )
    speeds = [r for r in rows if r["ours"] != "n/a"]
    out.append(
        Section(
            "table_vhop",
            "Table vhop — downward (dynamic) wave speed against theta",
            "-49 ± 3, -40 ± 5, -26 ± 4, -21 ± 5, -18 ± 4 for theta = 1, 2, 4, 6, 8: the magnitude "
            "falls as theta grows",
            ", ".join(f"{r['theta']:g}°: {r['ours']}" for r in speeds) or "no downward waves",
            "agrees" if n_agree == len(rows) else "differs",
            f"{n_agree} of {len(rows)} within 2 sigma",
            [],
            wf.command(),
            rows,
        )
    )

    wf = run_workflow("fig_dhopper", ctx.out, ctx.jobs, ctx.quick)
    rows, figs = [], []
    for p in wf.points:
        g = p.spec["contact"]["gamma_n"]
        rows.append({"gamma_n": g, "density contrast": round(density_contrast(wf.run_dir(p)), 3)})
        f = ctx.figure(wf.run_dir(p) / "density.png", f"dhopper_gamma{g:g}.png")
        figs += [f] if f else []
    rows.sort(key=lambda r: r["gamma_n"])
    larger = all(
        a["density contrast"] < b["density contrast"]
        for a, b in zip(rows[:-1], rows[1:], strict=True)
    )
    out.append(
        Section(
            "fig_dhopper",
            "Fig. dhopper — theta = 1 deg hopper at gamma_n = 1e3, 2e3",
            "waves form earlier and their density contrast is larger for larger gamma_n",
            ", ".join(f"gamma_n={r['gamma_n']:g}: contrast {r['density contrast']}" for r in rows),
            "agrees" if larger else "differs",
            "contrast grows with gamma_n" if larger else "contrast does not grow with gamma_n",
            figs,
            wf.command(),
            rows,
        )
    )

    wf = run_workflow("fig_mdohop", ctx.out, ctx.jobs, ctx.quick)
    rows, figs = [], []
    for p in wf.points:
        theta, mu = p.spec["geometry"]["half_angle_deg"], p.spec["contact"]["mu"]
        run = run_analysis(wf, p)
        w = waves_by_direction(run)
        up = w.get("up")
        rows.append(
            {
                "theta": theta,
                "mu": mu,
                "density contrast": round(density_contrast(wf.run_dir(p)), 3),
                "upward wave": pm(up["speed"], up["stderr"]) if up else "none",
                "verdict": ((up or {}).get("character") or {}).get("verdict"),
            }
        )
        for n in ("density.png", "velocity.png"):
            f = ctx.figure(wf.run_dir(p) / n, f"mdohop_theta{theta:g}_mu{mu:g}_{n}")
            figs += [f] if f else []
    no_fric = [r for r in rows if r["mu"] == 0]
    fric = [r for r in rows if r["mu"] > 0]
    ok = bool(no_fric and fric) and all(
        f["density contrast"] > n["density contrast"] for f in fric for n in no_fric
    )
    out.append(
        Section(
            "fig_mdohop",
            "Fig. mdohop — open hoppers with and without static friction",
            "without friction hardly any density fluctuation; with mu = 0.5 upward kinetic waves",
            "; ".join(
                f"theta={r['theta']:g}, mu={r['mu']:g}: contrast {r['density contrast']}, "
                f"up {r['upward wave']}"
                for r in rows
            ),
            "agrees" if ok else "differs",
            "friction raises the density contrast"
            if ok
            else "friction does not raise the contrast",
            figs,
            wf.command(),
            rows,
        )
    )
    return out


# ---------------------------------------------------------------- questions --
def _tube_sweep_text(body: str) -> str:
    return f'base = "{workflow_file("tube")}"\n{body}'


def _growth_rows(wf: WorkflowRuns, ctx: Context, key: str, tag: str) -> tuple[list, list, bool]:
    """Per point: restitution, wave, contrast growth; True if some contrast grows."""
    from granwaves.contact import damped_contact

    rows, figs, grows_any = [], [], False
    for p in wf.points:
        run = run_analysis(wf, p)
        g = p.spec["contact"]["gamma_n"]
        r = p.spec["particles"]["radius_mean"]
        v = math.sqrt(2 * p.spec["run"]["gravity"] * p.spec["geometry"]["length"])
        e = damped_contact(p.spec["contact"]["kn"], g, math.pi * r**2 / 2, v).restitution
        growth, gerr = run.get("contrast_growth_rate"), run.get("contrast_growth_rate_err")
        grows = growth is not None and gerr is not None and growth > GROWTH_SIGMA * gerr
        grows_any |= grows
        rows.append(
            {
                key: p.values.get(key, g),
                "gamma_n": g,
                "dt": p.spec["run"]["dt"],
                "restitution e": round(e, 3),
                "wave": pm(run.get("wave_speed"), run.get("wave_speed_err")),
                "contrast growth (1/s)": pm(growth, gerr, 3),
                "density contrast": round(density_contrast(wf.run_dir(p)), 3),
                "growth significant": bool(grows),
                "verdict": run.get("verdict"),
            }
        )
        f = ctx.figure(wf.run_dir(p) / "density.png", f"{tag}_gamma{g:g}.png")
        figs += [f] if f else []
    return rows, figs, grows_any


GAMMA_SWEEP = "".join(
    f'[[points]]\n"contact.gamma_n" = {g}\n"wall.gamma_n" = {g}\n' for g in (3.0e3, 1.0e4, 3.0e4)
)


def _gamma_question(
    ctx: Context, key: str, title: str, paper_says: str, base: str, where: str
) -> list[Section]:
    """Questions (a) and (c): ``base`` at gamma_n = 3e3, 1e4, 3e4 with dt from the contact
    time; does the density contrast grow (a dynamic instability)?"""
    text = (
        f'base = "{workflow_file(base)}"\n[set]\n"run.dump" = false\n'
        '"run.dt_from_contact" = true\n' + GAMMA_SWEEP
    )
    wf = run_sweep_text(f"{key}_{base}_gamma_n", text, ctx.out, ctx.jobs, ctx.quick)
    rows, figs, grows = _growth_rows(wf, ctx, "contact.gamma_n", key)
    growing = [
        r["gamma_n"]
        for r in rows
        if _value(r["contrast growth (1/s)"]) is not None and r["growth significant"]
    ]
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
                f"the density contrast grows significantly at gamma_n = "
                f"{', '.join(f'{g:g}' for g in growing)} in {where}: a dynamic instability"
            )
            if grows
            else f"no significant contrast growth up to gamma_n = 3e4 in {where}",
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
        "Open question (a): dynamic waves in tubes beyond gamma_n = 3e3?",
        "no dynamic waves up to gamma_n = 3e3 (e ~ 0.1); 'may occur for even larger values'",
        "tube",
        "the tube",
    )


def question_b(ctx: Context) -> list[Section]:
    """The L = 45 static-friction tube: replicas at L = 15, 30, 45, speed distribution."""
    text = (
        f'base = "{workflow_file("tube")}"\nreplicas = 4\n[set]\n"contact.mu" = 0.5\n'
        '"contact.gamma_t" = 0.0\n"wall.mu" = 0.9\n"wall.gamma_t" = 0.0\n'
        '"run.steps" = 100000\n"run.dump" = false\n'
        + "".join(
            f'[[points]]\n"geometry.length" = {L}\n"particles.count" = {15 * L}\n'
            for L in (15, 30, 45)
        )
    )
    wf = run_sweep_text("question_b_static_length", text, ctx.out, ctx.jobs, ctx.quick)
    rows, by_length = [], {}
    for p in wf.points:
        length = p.spec["geometry"]["length"]
        if run_failure(wf, p):  # e.g. LAMMPS lost atoms in a flow that kept accelerating
            by_length.setdefault(length, []).append((None, None, "run failed"))
            continue
        run = run_analysis(wf, p)
        reg = (run.get("regime") or {}).get("regime")
        by_length.setdefault(length, []).append(
            (run.get("wave_speed"), run.get("wave_speed_err"), reg)
        )
    for length, vals in sorted(by_length.items()):
        steady = [(v, e) for v, e, reg in vals if reg == "steady waves"]
        v, e = mean_of_runs(steady)
        rows.append(
            {
                "L": length,
                "replicas": len(vals),
                "regimes": ", ".join(sorted({str(r) for _, _, r in vals})),
                "speeds": ", ".join(pm(v_, e_) for v_, e_, _ in vals),
                "mean of steady replicas": pm(v, e),
            }
        )
    l45 = next((r for r in rows if r["L"] == 45), None)
    return [
        Section(
            "question_b",
            "Open question (b): does the L = 45 static-friction dense region drift up?",
            "L = 15 and 30: downward; L = 45: upward, larger fluctuations, 'can not be explained'",
            "; ".join(
                f"L={r['L']:g}: {r['mean of steady replicas']} ({r['regimes']})" for r in rows
            ),
            "answered",
            f"L = 45 over {l45['replicas']} replicas: {l45['mean of steady replicas']} "
            f"among steady runs; regimes {l45['regimes']}"
            if l45
            else "no L = 45 runs",
            [],
            wf.command(),
            rows,
        )
    ]


def question_c(ctx: Context) -> list[Section]:
    """Open hoppers at larger gamma_n: a dynamic instability?"""
    return _gamma_question(
        ctx,
        "question_c",
        "Open question (c): dynamic waves in open hoppers at larger gamma_n?",
        "no instability for gamma_n = 5e2 … 3e3; the periodic hoppers' dynamic waves may be an "
        "artifact of the boundary",
        "open_hopper",
        "the open hopper",
    )


# ---------------------------------------------------------------- contact law --
#: radius classes of the paper-exact run: largest normal-force error 3.8 % on the paper's
#: radii (seed 1; up to 4.1 % over 16 seeds), against 32 % (up to 36 %) for the single
#: mapping at the mean radius; 2 % would need 16 classes (granwaves.contact)
EXACT_CLASSES = 8


def flow_velocity(run_dir: Path, blocks: int = 10) -> tuple[float, float]:
    """Mean flow velocity u = particle-weighted mean vy (cm/s) after the analysis's
    transient, and its standard error from ``blocks`` contiguous block means of u(t)."""
    from granwaves.fields import Fields

    f = Fields.load(run_dir / FIELDS_FILE).skip_transient(0.1)
    count = f.count.sum(axis=1)
    u = np.where(f.count > 0, f.vy, 0.0)
    u = (u * f.count).sum(axis=1) / np.where(count > 0, count, 1)
    n = len(u) // blocks * blocks
    means = u[:n].reshape(blocks, -1).mean(axis=1)
    return float(means.mean()), float(means.std(ddof=1) / math.sqrt(blocks))


def paper_exact_contact(ctx: Context) -> list[Section]:
    """The paper's tube with the single mapping at the mean radius (run.radius_classes = 0)
    and with the paper's kn delta^1.5 by radius classes (K = EXACT_CLASSES): mean flow
    velocity, wave speed and the largest force error of each, over seed replicas."""
    import json

    points = "".join(f'[[points]]\n"run.radius_classes" = {k}\n' for k in (0, EXACT_CLASSES))
    text = f'base = "{workflow_file("tube")}"\nreplicas = 16\n[set]\n"run.dump" = false\n{points}'
    wf = run_sweep_text("paper_exact_contact", text, ctx.out, ctx.jobs, ctx.quick)
    by_k: dict[int, list] = {}
    for p in wf.points:
        run = run_analysis(wf, p)
        manifest = json.loads((wf.run_dir(p) / MANIFEST_FILE).read_text())
        errors = manifest["contact_classes"]
        by_k.setdefault(p.spec["run"]["radius_classes"], []).append(
            (
                flow_velocity(wf.run_dir(p)),
                (run.get("wave_speed"), run.get("wave_speed_err")),
                errors["largest_pair_error"],
                errors["largest_wall_error"],
            )
        )
    rows, stats = [], {}
    for k, runs in sorted(by_k.items()):
        u, ue = mean_of_runs([r[0] for r in runs])
        c, ce = mean_of_runs([r[1] for r in runs])
        pair, wall = max(r[2] for r in runs), max(r[3] for r in runs)
        stats[k] = (u, ue, c, ce, pair, wall)
        rows.append(
            {
                "radius_classes": k,
                "mapping": "mean radius" if k == 0 else "radius classes",
                "replicas": len(runs),
                "largest pair force error": f"{100 * pair:.1f} %",
                "largest wall force error": f"{100 * wall:.1f} %",
                "mean flow velocity (cm/s)": pm(u, ue),
                "wave speed (cm/s)": pm(c, ce),
            }
        )
    u0, ue0, c0, ce0, p0, w0 = stats[0]
    u8, ue8, c8, ce8, p8, w8 = stats[EXACT_CLASSES]

    def change(a, ea, b, eb, what: str) -> str:
        if a is None or b is None:
            return f"the {what} is not measured in both"
        same, z = agree(b, eb, a, ea)
        d, e = b - a, math.hypot(ea or 0.0, eb or 0.0)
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
        + change(c0, ce0, c8, ce8, "wave speed")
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
                f"{r['wave speed (cm/s)']} cm/s, force error up to "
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


STUDIES = (
    fig_dvsk,
    tube_sections,
    fig_dtube,
    static_friction,
    mu_wp_regimes,
    hopper_sections,
    question_a,
    question_b,
    question_c,
    paper_exact_contact,
)
