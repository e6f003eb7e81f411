"""What the paper left unstated (issue 15): the calibration, and why dense flows are slow.

The paper gives kn, kt, the damping rates, the radii and the geometry, but not the
particles' mass (so not kn/m), not g and not the initial velocities. This study runs
the calibrations of ``workflows/`` through :func:`granwaves.calibrate.calibration.
calibrate` (the code of ``granwaves calibrate``) and a small dump workflow for the
wall-contact drag law (:mod:`granwaves.calibrate.walls`), and writes four sections:

* the chi2 landscape over rho and the initial agitation (every target of
  ``workflows/paper_targets.toml``: tubes, hoppers, static friction);
* which of the paper's numbers some setting reproduces (chi2 of the target < 4, i.e.
  within two combined standard errors), with the closest value reached otherwise;
* the other conventions: g, and sphere instead of disc masses at equal mean mass;
* the physics of the dense-flow speed gap, measured: the walls carry the weight, so
  the discs on the walls move at g / (gamma_s f), f the fraction touching a wall.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from granwaves.analysis.validity import impact_speed
from granwaves.calibrate.calibration import Calibration, calibrate
from granwaves.calibrate.markdown import point_text
from granwaves.calibrate.walls import wall_contact
from granwaves.contact import damped_contact
from granwaves.fields import Fields
from granwaves.report.common import Context, Section, pm
from granwaves.report.runs import run_workflow, workflow_file
from granwaves.rundir import FIELDS_FILE, MANIFEST_FILE, atomic_write_text

TARGETS = "paper_targets"
#: name -> the sweep files of one calibration (workflows/<file>.toml)
CALIBRATIONS: dict[str, tuple[str, ...]] = {
    "paper": (
        "calibrate_paper",
        "calibrate_paper_hopper",
        "calibrate_paper_friction",
        "calibrate_paper_friction_l30",
    ),
    "gravity": ("calibrate_paper_gravity",),
    "sphere": ("calibrate_paper_sphere",),
}
#: the calibrations compared on the tube targets, and how the report names them
CONVENTIONS = {
    "paper": "disc masses, rho x agitation",
    "gravity": "g",
    "sphere": "sphere masses, rho",
}
WALLS = "unstated_walls"
#: a target is reproduced where its chi2 is below this (two combined standard errors)
REPRODUCED_CHI2 = 4.0
#: the drag law holds when g / (gamma_s f) gives the wall discs' speed to this fraction
DRAG_LAW_TOLERANCE = 0.2
#: Table vdense's N = 337 upward wave (cm/s)
PAPER_DENSE_WAVE = 113.0


@dataclass
class Found:
    """One calibration's result and the command that made it."""

    name: str
    result: Calibration
    command: str


def _run_calibrations(ctx: Context) -> dict[str, Found]:
    found = {}
    for name, files in CALIBRATIONS.items():
        out = ctx.out / "calibrations" / name
        sweeps = [workflow_file(f) for f in files]
        result = calibrate(
            workflow_file(TARGETS),
            sweeps,
            out,
            ctx.jobs,
            quick=ctx.quick,
            skip_missing=True,
        )
        command = (
            f"granwaves calibrate workflows/{TARGETS}.toml "
            + " ".join(f"workflows/{f}.toml" for f in files)
            + " --skip-missing"
            + (" --quick" if ctx.quick else "")
            + f" -o {out}"
        )
        found[name] = Found(name, result, command)
    return found


def _fmt_point(point: dict[str, Any] | None) -> str:
    return point_text(point, empty="none")


def _params(row: dict[str, Any], params: list[str]) -> dict[str, Any]:
    return {k: row[k] for k in params}


def landscape_section(ctx: Context, paper: Found) -> Section:
    """The chi2 over rho and the initial agitation, every target at once."""
    s = paper.result.summary
    params = s["parameters"]
    g = s.get("goodness") or {}
    rows = [
        {
            **{k.split(".")[-1]: r[k] for k in params},
            "chi2": round(r["chi2"], 1) if math.isfinite(r["chi2"]) else "n/a",
            "failed or invalid runs": r["n_failed_runs"],
            "in best region": "yes" if r.get("in_best_region") else "",
        }
        for r in paper.result.rows
    ]
    figs = [
        f
        for i, src in enumerate(s.get("figures", []))
        if (f := ctx.figure(Path(src), f"unstated_{i}_{Path(src).name}"))
    ]
    if s.get("best") is None:
        ours = "no parameter point has every target evaluated"
        why = f"{paper.result.failed_runs} runs failed or were invalid; the others are pending"
    else:
        p_value = g.get("p_value")
        ours = (
            f"best {_fmt_point(s['best'])}: chi2 = {g['chi2_min']:.1f} for {g['n_targets']} "
            f"targets ({g['dof']} degrees of freedom"
            + (f", p = {p_value:.2g}" if p_value is not None else "")
            + f"); {len(s['region']['points'])} point(s) in the "
            f"{s['level']:.0%} region"
        )
        fits = p_value is not None and p_value > 0.01
        why = (
            "the best point fits (p > 0.01)"
            if fits
            else "no point fits: chi2/dof = "
            f"{g.get('scale_factor_squared', math.nan):.3g} at the best point, so the "
            "region is where the misfit is least, not where the paper's setting lies"
        )
    return Section(
        "unstated_landscape",
        "What the paper left unstated: the chi2 landscape over rho (kn/m) and agitation",
        "the mass (so kn/m), g and the initial velocities are not stated; granwaves uses "
        "m = pi r^2 (rho = 1), g = 981, init_velocity_sd = 10 cm/s",
        ours,
        "answered",
        why,
        figs,
        paper.command,
        rows,
    )


def _target_rows(found: dict[str, Found]) -> list[dict[str, Any]]:
    """Every target over every calibration: at the best point, anywhere, the closest."""
    paper = found["paper"].result.summary
    at_best = {t["name"]: t for t in paper.get("targets_at_best", [])}
    names = list(at_best) or [
        t.removeprefix("chi2_") for t in found["paper"].result.rows[0] if t.startswith("chi2_")
    ]
    out = []
    for name in names:
        t = at_best.get(name, {})
        hits, best_dev, closest = [], math.inf, None
        for f in found.values():
            params = f.result.summary["parameters"]
            for r in f.result.rows:
                if r.get(f"{name}_status") != "ok":
                    continue
                chi2 = r.get(f"chi2_{name}")
                where = f"{f.name}: {_fmt_point(_params(r, params))}"
                if chi2 is not None and chi2 < REPRODUCED_CHI2:
                    hits.append(where)
                dev = abs(r[name] - t.get("target", r[name]))
                if dev < best_dev:
                    best_dev, closest = dev, (r[name], r.get(f"{name}_err"), where)
        measured = t.get("measured")
        out.append(
            {
                "target": name,
                "paper": pm(t.get("target"), t.get("target_err")),
                "at the best point": pm(measured, t.get("measured_err"))
                if measured is not None
                else (t.get("status") or "n/a"),
                "chi2 there": f"{t['chi2']:.1f}" if t.get("chi2") is not None else "n/a",
                "reproduced somewhere": f"yes, at {len(hits)} setting(s): {hits[0]}"
                + (" ..." if len(hits) > 1 else "")
                if hits
                else "no",
                "closest reached": f"{pm(closest[0], closest[1])} ({closest[2]})"
                if closest
                else "nothing measured",
            }
        )
    return out


def targets_section(found: dict[str, Found]) -> Section:
    rows = _target_rows(found)
    yes = [r["target"] for r in rows if r["reproduced somewhere"].startswith("yes")]
    no = [r["target"] for r in rows if not r["reproduced somewhere"].startswith("yes")]
    return Section(
        "unstated_targets",
        "What the paper left unstated: which of its numbers some setting reproduces",
        "Table vdense, Table vhop, the tube and hopper reference speeds, the mu_wp regimes "
        "and the friction waves (workflows/paper_targets.toml)",
        f"reproduced (chi2 < {REPRODUCED_CHI2:g} at some setting of rho, agitation, g or "
        f"the sphere convention): {', '.join(yes) or 'none'}; never: {', '.join(no) or 'none'}",
        "answered",
        "no single setting reproduces them all; the closest value reached is listed for "
        "each target no setting reproduces",
        [],
        " ; ".join(f.command for f in found.values()),
        rows,
    )


def _best_chi2_on(f: Found, names: list[str]) -> tuple[float, dict[str, Any] | None]:
    """The smallest sum of chi2 over ``names`` and where (rows where all are measured)."""
    best, at = math.inf, None
    params = f.result.summary["parameters"]
    for r in f.result.rows:
        vals = [r.get(f"chi2_{n}") for n in names]
        if any(v is None or not math.isfinite(v) for v in vals):
            continue
        if sum(vals) < best:
            best, at = sum(vals), _params(r, params)
    return best, at


def offer_workflow(f: Found, at: dict[str, Any], out: Path) -> Path:
    """The calibration's sweep file with each parameter fixed at ``at``: the Table vdense
    tubes in that convention, as a workflow a user runs with ``granwaves sweep``."""

    # lazy: tomli_w +0.6 ms at import (bench_imports.py)
    import tomli_w

    source = Path(f.result.summary["sweeps"][0])
    plan = tomllib.loads(source.read_text())
    plan["base"] = str((source.parent / plan["base"]).resolve())
    for key, value in at.items():
        plan.setdefault("grid", {})[key] = [value]
    path = out / "workflows" / f"table_vdense_{f.name}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    head = (
        f"# Offered by granwaves report (What the paper left unstated): {source.name} at "
        f"its best setting, {_fmt_point(at)}.\n"
        f"#   granwaves sweep {path} -o sweeps/table_vdense_{f.name}\n"
    )
    atomic_write_text(path, head + tomli_w.dumps(plan))
    return path


def conventions_section(found: dict[str, Found], out: Path | None = None) -> Section:
    """g and the sphere masses against the disc grid, on the targets they share; a
    convention that halves the disc grid's best chi2 is offered as a workflow in ``out``."""
    shared = {
        name: [k.removeprefix("chi2_") for k in f.result.rows[0] if k.startswith("chi2_")]
        if f.result.rows
        else []
        for name, f in found.items()
    }
    tube_targets = sorted(set(shared["gravity"]) | set(shared["sphere"]))
    tube_targets = [t for t in tube_targets if t in shared["paper"]]
    column = f"chi2 ({len(tube_targets)} tube targets)"
    disc, disc_at = _best_chi2_on(found["paper"], tube_targets)
    rows, better = [], []
    for name, label in CONVENTIONS.items():
        chi2, at = _best_chi2_on(found[name], tube_targets)
        rows.append(
            {
                "convention": label,
                "best setting": _fmt_point(at),
                column: f"{chi2:.1f}" if math.isfinite(chi2) else "n/a",
            }
        )
        if name != "paper" and math.isfinite(chi2) and math.isfinite(disc) and chi2 < disc / 2:
            offered = offer_workflow(found[name], at, out) if out is not None else None
            better.append(f"{label} ({offered})" if offered else label)
    return Section(
        "unstated_conventions",
        "What the paper left unstated: g and the mass convention",
        "g is never stated (cgs: 981 assumed); the mass convention (disc or sphere) neither",
        "; ".join(f"{r['convention']}: best chi2 {r[column]} at {r['best setting']}" for r in rows),
        "answered",
        (
            f"{', '.join(better)} fits the tube targets at least twice as well as the disc "
            "grid: offered as a named workflow (the defaults stay the paper's stated ones)"
            if better
            else "neither g nor sphere masses halve the disc grid's best chi2 on the tube "
            f"targets ({disc:.1f} at {_fmt_point(disc_at)}): the defaults stay the "
            "paper's stated parameters"
        ),
        [],
        " ; ".join(found[n].command for n in ("gravity", "sphere")),
        rows,
    )


def _wall_rows(ctx: Context) -> tuple[list[dict[str, Any]], Any]:

    wf = run_workflow(WALLS, ctx.out, ctx.jobs, ctx.quick)
    rows = []
    for point in sorted(
        wf.points,
        key=lambda p: (p.scenario.particles.count, p.scenario.particles.density),
    ):
        d = wf.run_dir(point)
        if not (d / MANIFEST_FILE).exists() or not (d / "dump.lammpstrj").exists():
            continue
        try:
            w = wall_contact(d)
        except Exception as exc:  # a run that failed: say so in the row
            rows.append({"N": point.scenario.particles.count, "error": str(exc)})
            continue
        model = point.scenario
        v = impact_speed(Fields.load(d / FIELDS_FILE))
        e = (
            damped_contact(
                model.contact.kn,
                model.contact.gamma_n,
                model.particles.mean_mass / 2,
                v,
            ).restitution
            if v > 0
            else math.nan
        )
        law = w["drag_law_speed"]
        rows.append(
            {
                "N": model.particles.count,
                "<n> (1/cm)": round(model.particles.count / model.geometry.length, 2),
                "rho": model.particles.density,
                "f (on a wall)": round(w["wall_contact_fraction"], 3),
                "mean flow (cm/s)": round(w["mean_vy"], 1),
                "wall discs v_w (cm/s)": round(w["wall_discs_vy"], 1),
                "g/(gamma_s f) (cm/s)": round(law, 1) if law is not None else "n/a",
                "wall force / weight": round(w["wall_force_over_weight"], 3),
                "normal force per wall contact": f"{w['mean_wall_normal_force_per_contact']:.3g}"
                if w["mean_wall_normal_force_per_contact"] is not None
                else "n/a",
                "impact speed (cm/s)": round(v, 1),
                "e at that speed": round(e, 3) if math.isfinite(e) else "n/a",
            }
        )
    return rows, wf


def kinetic_chord(n1: float, v1: float, n2: float, v2: float, wave: float) -> tuple[float, float]:
    """The chord of the flux j = n v between two states, (j2 - j1) / (n2 - n1) (a kinetic
    wave's speed, eq. ``eq:kvel``), and the flow v1 that would make it ``wave`` with
    the dense state (n2, v2) kept."""
    chord = (n2 * v2 - n1 * v1) / (n2 - n1)
    return chord, (n2 * v2 - wave * (n2 - n1)) / n1


def _drag_law_holds(r: dict[str, Any]) -> bool | None:
    law, vw = r.get("g/(gamma_s f) (cm/s)"), r.get("wall discs v_w (cm/s)")
    if not isinstance(law, float) or not vw:
        return None
    return abs(law - vw) <= DRAG_LAW_TOLERANCE * abs(vw)


def speed_gap_section(ctx: Context, found: dict[str, Found]) -> Section:
    rows, wf = _wall_rows(ctx)
    ok = [r for r in rows if "error" not in r]
    holds = [_drag_law_holds(r) for r in ok]
    tested = [h for h in holds if h is not None]
    balance = [abs(r["wall force / weight"] - 1.0) for r in ok]
    by = {(r["N"], r["rho"]): r for r in ok}
    text = []
    if tested:
        text.append(
            f"the walls carry the weight (wall force / weight within "
            f"{max(balance):.1%} of 1 in {len(ok)} runs) and g/(gamma_s f) gives the wall "
            f"discs' speed within {DRAG_LAW_TOLERANCE:.0%} in {sum(tested)} of {len(tested)}"
        )
    counts = sorted({r["N"] for r in ok})
    rhos = sorted({r["rho"] for r in ok})
    if counts and len(rhos) > 1:
        for n in (counts[0], counts[-1]):
            lo, hi = by.get((n, rhos[0])), by.get((n, rhos[-1]))
            if lo and hi:
                text.append(
                    f"N = {n}: f = {lo['f (on a wall)']} ... {hi['f (on a wall)']} and mean "
                    f"flow {lo['mean flow (cm/s)']} ... {hi['mean flow (cm/s)']} cm/s for "
                    f"rho = {rhos[0]:g} ... {rhos[-1]:g}"
                )
    # the kinetic chord the paper's N = 337 wave needs, between <n> = 15 and 22.5 at rho = 1
    need = ""
    a, b = by.get((225, 1.0)), by.get((337, 1.0))
    if a and b:
        n1, n2 = a["<n> (1/cm)"], b["<n> (1/cm)"]
        v1, v2 = a["mean flow (cm/s)"], b["mean flow (cm/s)"]
        chord, v1_needed = kinetic_chord(n1, v1, n2, v2, PAPER_DENSE_WAVE)
        f_needed = a["f (on a wall)"] * v1 / v1_needed if v1_needed else math.nan
        f_range = [r["f (on a wall)"] for r in ok if r["N"] == 225]
        need = (
            f"; the chord of j = n v between <n> = {n1:.3g} and {n2:.3g} is {chord:+.1f} cm/s "
            f"(the paper's wave: {PAPER_DENSE_WAVE:+g}): it needs a flow of "
            f"{v1_needed:.0f} cm/s at "
            f"<n> = {n1:g} (ours {v1:.1f}), i.e. by the drag law f ~ {f_needed:.3f} at "
            f"N = 225 where the masses tried give {min(f_range):.3f} ... {max(f_range):.3f}"
        )
    verdict_ok = bool(tested) and all(tested)
    if verdict_ok:
        why = "the walls carry the column, so the flow is set by the wall drag"
        spread = {n: [r["f (on a wall)"] for r in ok if r["N"] == n] for n in counts}
        if len(counts) > 1 and all(min(v) > 0 for v in spread.values()):
            dense, dilute = spread[counts[-1]], spread[counts[0]]
            why += (
                f": over the masses tried f changes {max(dense) / min(dense):.2g}x at "
                f"N = {counts[-1]} against {max(dilute) / min(dilute):.2g}x at N = "
                f"{counts[0]}, so kn/m barely moves a dense flow"
            )
        why += _wave_trend(found.get("paper"))
        why += _gravity_reach(found.get("gravity"))
    else:
        why = (
            "the drag law does not describe every run (see the table): the explanation "
            "is incomplete"
        )
    return Section(
        "unstated_speed_gap",
        "What the paper left unstated: why our dense flows are 2.5-4x slower",
        "Table vdense's N = 337 upward wave moves at 113 +- 4 cm/s",
        "; ".join(text) + need,
        "answered" if verdict_ok else "differs",
        why,
        [],
        wf.command() + " ; python -m granwaves.calibrate.walls " + str(wf.directory / "runs" / "*"),
        rows,
    )


def _wave_trend(paper: Found | None, target: str = "vdense_N337") -> str:
    """``; the N = 337 wave itself does depend on kn/m: V1 at rho = R1 ... V2 at R2``."""
    if paper is None:
        return ""
    by_rho: dict[float, list[float]] = {}
    for r in paper.result.rows:
        if r.get(f"{target}_status") == "ok" and "particles.density" in r:
            by_rho.setdefault(r["particles.density"], []).append(r[target])
    if len(by_rho) < 2:
        return ""
    lo, hi = min(by_rho), max(by_rho)
    light = max(by_rho[lo])
    return (
        f"; the N = 337 wave itself does follow kn/m: {light:.1f} cm/s at rho = {lo:g} "
        f"against {max(by_rho[hi]):.1f} at rho = {hi:g} (the faster of the agitations), "
        + ("still below" if light < PAPER_DENSE_WAVE else "reaching")
        + f" the paper's {PAPER_DENSE_WAVE:g} at the lightest discs tried"
    )


def _gravity_reach(gravity: Found | None, target: str = "vdense_N337") -> str:
    """``; the largest g tried, G, gives the N = 337 wave V`` from the g calibration."""
    if gravity is None:
        return ""
    measured = [
        (r["run.gravity"], r[target], r.get(f"{target}_err"))
        for r in gravity.result.rows
        if r.get(f"{target}_status") == "ok" and "run.gravity" in r
    ]
    if not measured:
        return ""
    g, v, err = max(measured)
    return (
        f"; g is the lever that is left: the largest g tried, {g:g} cm/s^2, gives the "
        f"N = 337 wave {pm(v, err)} cm/s against the paper's {PAPER_DENSE_WAVE:g}"
    )


def what_the_paper_left_unstated(ctx: Context) -> list[Section]:
    """The calibrations, the targets they reproduce, the conventions, the speed gap."""
    found = _run_calibrations(ctx)
    return [
        landscape_section(ctx, found["paper"]),
        targets_section(found),
        conventions_section(found, ctx.out),
        speed_gap_section(ctx, found),
    ]
