"""Air: the paper's mechanism tested (issue 27; docs/gas.md, "The science").

The paper (Sec. sec:dis) proposes that air passing through a dense block slows it, the
drag balancing gravity, and that in vacuum the waves disappear. Raafat, Hansen & Nagel
(PRE 53, 4345, 1996) saw waves whose speed rose linearly with the mass flow rate. Two
workflows answer it: ``air_tubes`` (the paper's 2-d tube) and ``air_pipes`` (a 3-d pipe
like Raafat et al.'s, D/d = 8, glass beads), each in vacuum, in air open at both ends
(the periodic loop: the reduced pressure returns to itself) and in air with the bottom
sealed (``gas.bottom = "sealed"``: no net volume flux). Per run: the analysis's wave
speeds and mean flow (the sweep's table), and the manifest's gas force on the grains
against their weight; the walls' share follows from the mass centre's momentum balance,
``F_wall / W = 1 + a_cm / g - F_gas / W``. Verdicts from the seeds' scatter: the air
and vacuum runs of one seed start from the same packing, so they are paired (t-test).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats as sps

from granwaves.analysis.figures import _pyplot
from granwaves.packing import make_packing
from granwaves.report.common import Context, Section, pm, point_groups
from granwaves.report.runs import run_points, workflow_file
from granwaves.rundir import read_manifest
from granwaves.sweep.plan import load_plan

#: the conditions of a workflow's points: (label, gas.enabled, gas.bottom)
CONDITIONS = (
    ("vacuum", False, "open"),
    ("air, open", True, "open"),
    ("air, sealed", True, "sealed"),
)
#: the quick report's one density of the tube (its lowest seed, 1 s; the pipes not run)
QUICK_COUNT = 225


def _condition(scenario) -> str:
    gas = scenario.gas
    return next(
        c for c, on, bottom in CONDITIONS if on == gas.enabled and (not on or bottom == gas.bottom)
    )


def _runs(ctx: Context, name: str):
    points = load_plan(workflow_file(name))
    if ctx.quick:
        if name != "air_tubes":
            return None
        points = [p for p in points if p.scenario.particles.count == QUICK_COUNT]
    return run_points(name, workflow_file(name), points, ctx.out, ctx.jobs, ctx.quick)


def _number(x, missing: float = math.nan) -> float:
    """A table or manifest value as a float; None (nothing measured) as ``missing``."""
    return missing if x is None else float(x)


def _per_run(wf) -> list[dict]:
    """One row per finished run: condition, N, seed, speeds, flow and the forces."""
    table = wf.table.set_index("run_id") if len(wf.table) else None
    rows = []
    for p in wf.points:
        manifest = read_manifest(wf.run_dir(p)) or {}
        if table is None or p.run_id not in table.index or manifest.get("status") != "ok":
            continue
        t = table.loc[p.run_id]
        model = p.scenario
        mass = float(np.sum(make_packing(model).mass))
        g = model.run.gravity
        gas = manifest.get("gas") or {}
        f_gas = _number(gas.get("mean_axial_force"), 0.0) / (mass * g)
        accel = float(t["acceleration"]) if t["acceleration"] == t["acceleration"] else math.nan
        v = float(t["mean_vy"])
        rows.append(
            {
                "condition": _condition(model),
                "N": model.particles.count,
                "seed": model.particles.seed,
                "regime": t["regime"],
                "up": _number(t["up_speed"]),  # None: no wave of that sign
                "down": _number(t["down_speed"]),
                "up_verdict": t["up_verdict"],
                "v": v,
                "j": mass / model.geometry.length * abs(v),  # mass flow rate, g/s
                "gas_share": f_gas,
                "wall_share": 1.0 + accel / g - f_gas,
                "flux": gas.get("mean_flux", math.nan),
            }
        )
    return rows


def _finite(x) -> list[float]:
    return [float(v) for v in x if v is not None and math.isfinite(v)]


def _mean_se(x) -> tuple[float, float]:
    x = _finite(x)
    if not x:
        return math.nan, math.nan
    return float(np.mean(x)), float(np.std(x, ddof=1) / math.sqrt(len(x))) if len(
        x
    ) > 1 else math.nan


def _paired(rows, a: str, b: str, key: str) -> tuple[int, float, float, float]:
    """n pairs, mean difference a - b, its standard error, two-sided p (paired t-test)."""
    by = {(r["condition"], r["N"], r["seed"]): r[key] for r in rows}
    d = _finite(by[(a, n, s)] - by[(b, n, s)] for (c, n, s) in by if c == a and (b, n, s) in by)
    if len(d) < 2:
        return len(d), math.nan, math.nan, math.nan
    res = sps.ttest_rel(d, np.zeros(len(d)))
    return (
        len(d),
        float(np.mean(d)),
        float(np.std(d, ddof=1) / math.sqrt(len(d))),
        float(res.pvalue),
    )


def _line(rows, condition: str, key: str = "up") -> dict | None:
    """Least-squares line key(j) over the condition's runs (each seed a point, the
    residuals' scatter the error), and a quadratic's curvature as the test of the line."""
    sel = [r for r in rows if r["condition"] == condition and math.isfinite(r[key])]
    pts = [(r["j"], r[key]) for r in sel]
    if len(pts) < 4 or len({r["N"] for r in sel}) < 3:  # a line needs three flow rates
        return None
    j, c = np.array(pts).T
    (slope, icpt), cov = np.polyfit(j, c, 1, cov=True)
    quad, qcov = np.polyfit(j, c, 2, cov=True) if len(pts) > 4 else (None, None)
    out = {"slope": slope, "slope_err": math.sqrt(cov[0, 0]), "intercept": icpt, "n": len(pts)}
    if quad is not None:
        out["curvature_z"] = float(quad[0] / math.sqrt(qcov[0, 0]))
    return out


def _figure(ctx: Context, rows: dict[str, list[dict]]) -> str:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2 * len(rows), figsize=(4.2 * 2 * len(rows), 3.4))
    for k, (name, rs) in enumerate(rows.items()):
        ax, bx = axes[2 * k], axes[2 * k + 1]
        for i, (c, _, _) in enumerate(CONDITIONS):
            sel = [r for r in rs if r["condition"] == c]
            ax.plot([r["j"] for r in sel], [r["up"] for r in sel], "o", color=f"C{i}", label=c)
            bx.plot([r["N"] + 8 * (i - 1) for r in sel], [r["gas_share"] for r in sel], "o",
                    color=f"C{i}", label=c)  # fmt: skip
        ax.set_xlabel("mass flow rate (g/s" + (" per cm of depth)" if name == "air_tubes" else ")"))
        ax.set_ylabel("up-going wave speed (cm/s)")
        ax.set_title(f"{name}: wave speed vs mass flow rate", fontsize=8)
        ax.legend(fontsize=6)
        bx.axhline(0.0, color="k", lw=0.5)
        bx.set_xlabel("N (grains)")
        bx.set_ylabel("gas force on the grains / their weight")
        bx.set_title(f"{name}: what the air carries", fontsize=8)
    fig.tight_layout()
    return ctx.save_figure(fig, "air_mechanism.png")


def _table(rows: list[dict], name: str) -> list[dict]:
    out = []
    for c, _, _ in CONDITIONS:
        for n in sorted({r["N"] for r in rows if r["condition"] == c}):
            sel = [r for r in rows if r["condition"] == c and r["N"] == n]
            waves = sum(r["regime"] == "steady waves" for r in sel)
            verdicts = sorted(
                {str(r["up_verdict"]) for r in sel if isinstance(r["up_verdict"], str)}
            )
            out.append(
                {
                    "geometry": "2-d tube" if name == "air_tubes" else "3-d pipe",
                    "condition": c,
                    "N": n,
                    "seeds": len(sel),
                    "steady waves": f"{waves}/{len(sel)}",
                    "up wave (cm/s)": pm(*_mean_se(r["up"] for r in sel)),
                    "up verdicts": ", ".join(verdicts),
                    "down wave (cm/s)": pm(*_mean_se(r["down"] for r in sel)),
                    "mean v (cm/s)": pm(*_mean_se(r["v"] for r in sel)),
                    "mass flow rate (g/s; 2-d per cm)": pm(*_mean_se(r["j"] for r in sel), 2),
                    "F_gas / W": pm(*_mean_se(r["gas_share"] for r in sel), 4),
                    "F_wall / W": pm(*_mean_se(r["wall_share"] for r in sel), 3),
                }
            )
    return out


def _answers(rows: list[dict], name: str) -> list[str]:
    where = "tube" if name == "air_tubes" else "pipe"
    texts = []
    for c, _, _ in CONDITIONS:
        sel = [r for r in rows if r["condition"] == c]
        if not sel:
            continue
        waves = sum(r["regime"] == "steady waves" for r in sel)
        gas, gerr = _mean_se(r["gas_share"] for r in sel)
        wall, werr = _mean_se(r["wall_share"] for r in sel)
        texts.append(
            f"{where}, {c}: steady waves (the analysis's regime) in {waves}/{len(sel)} runs; "
            f"the air carries "
            f"{pm(gas, gerr, 3)} of the weight, the walls (and the flow's acceleration) "
            f"{pm(wall, werr, 3)}"
        )
    for c in ("air, open", "air, sealed"):
        for key, what in (("up", "up-going wave speed"), ("v", "mean velocity")):
            n, d, e, p = _paired(rows, c, "vacuum", key)
            if n >= 2:
                texts.append(
                    f"{where}: {what}, {c} minus vacuum (paired by seed and N, {n} pairs): "
                    f"{pm(d, e, 2)} cm/s, p = {p:.2g}"
                    + (" (differs)" if p < 0.05 else " (no significant difference)")
                )
    for c, _, _ in CONDITIONS:
        fit = _line(rows, c)
        if fit:
            z = fit["slope"] / fit["slope_err"]
            curv = fit.get("curvature_z")
            trend = "rises" if z > 2 else "falls" if z < -2 else "no significant slope"
            shape = "" if curv is None else ", curved" if abs(curv) > 2 else ", a line"
            texts.append(
                f"{where}, {c}: up-going wave speed vs mass flow rate {trend}{shape}: slope "
                f"{pm(fit['slope'], fit['slope_err'], 3)} cm/s per g/s ({fit['n']} runs, "
                f"z = {z:.1f}"
                + (f"; a quadratic's curvature z = {curv:.1f}" if curv is not None else "")
                + ")"
            )
    return texts


def _wave_presence(rows: list[dict], name: str) -> str:
    """Do the waves vanish in vacuum? Steady-wave runs in vacuum against each air
    condition at the same N, with Fisher's exact test (a verdict the runs could have
    reversed)."""
    where = "tube" if name == "air_tubes" else "pipe"

    def waves(c: str, n: int) -> list[bool]:
        return [r["regime"] == "steady waves" for r in rows if (r["condition"], r["N"]) == (c, n)]

    parts = []
    for n in sorted({r["N"] for r in rows if r["condition"] == "vacuum"}):
        vac = waves("vacuum", n)
        nv, tests = sum(vac), []
        for c, _, _ in CONDITIONS[1:]:
            air = waves(c, n)
            if air:
                na = sum(air)
                p = sps.fisher_exact([[nv, len(vac) - nv], [na, len(air) - na]]).pvalue
                differ = "differs" if p < 0.05 else "no significant difference"
                tests.append(f"{c} {na}/{len(air)} (Fisher p = {p:.2g}: {differ})")
        parts.append(f"N = {n}: vacuum {nv}/{len(vac)}, " + ", ".join(tests))
    return f"in the {where}, runs with steady waves, " + "; ".join(parts) if parts else ""


def _flow_rate_trend(rows: list[dict], name: str) -> str:
    """Raafat et al.'s line: the up-going wave speed against the mass flow rate."""
    where = "tube" if name == "air_tubes" else "pipe"
    parts = []
    for c, _, _ in CONDITIONS:
        fit = _line(rows, c)
        if fit:
            z = fit["slope"] / fit["slope_err"]
            parts.append(f"{c}: {'rises' if z > 2 else 'falls' if z < -2 else 'no slope'}")
    if not parts:
        return ""
    return (
        f"in the {where} the up-going wave speed against the mass flow rate set by the "
        f"density: {', '.join(parts)}"
    )


def air_mechanism(ctx: Context) -> list[Section]:
    """The paper's proposed mechanism and Raafat et al.'s observations, tested."""
    rows: dict[str, list[dict]] = {}
    figs, tables, texts, commands, findings = [], [], [], [], []
    for name in ("air_tubes", "air_pipes"):
        wf = _runs(ctx, name)
        if wf is None:
            continue
        rs = _per_run(wf)
        rows[name] = rs
        tables += _table(rs, name)
        texts += _answers(rs, name)
        findings += [t for t in (_wave_presence(rs, name), _flow_rate_trend(rs, name)) if t]
        commands.append(wf.command())
        groups = {(_condition(g.scenario), g.scenario.particles.count): g for g in point_groups(wf)}
        for (c, n), g in sorted(groups.items()):
            if n in (QUICK_COUNT, 760):
                tag = c.replace(", ", "_").replace(" ", "_")
                f = ctx.figure(wf.run_dir(g.point) / "density.png", f"air_{name}_{tag}_{n}.png")
                figs += [f] if f else []
    if any(rows.values()):
        figs.insert(0, _figure(ctx, rows))
    all_rows = [r for rs in rows.values() for r in rs]
    open_gas = _mean_se(r["gas_share"] for r in all_rows if r["condition"] == "air, open")
    sealed_gas = _mean_se(r["gas_share"] for r in all_rows if r["condition"] == "air, sealed")
    why = (
        "air open at both ends (the periodic loop or a tube open to one atmosphere) cannot "
        f"carry the column's weight: the gas's total force is the buoyancy less the walls' "
        f"shear on it ({pm(*open_gas, 4)} of the weight, measured); the drag slows the dense "
        "blocks and pushes the dilute regions down by the same total. A sealed bottom makes "
        "the pressure difference that lets the drag carry weight "
        f"({pm(*sealed_gas, 3)} of it, all sealed runs). "
        + "".join(f"{f[0].upper()}{f[1:]}. " for f in findings)
        + "(Raafat et al. set the flow rate by the outflow.) The compressible gas (pressure "
        "fluctuations against density) is not built."
    )
    return [
        Section(
            "air_mechanism",
            "Air: the paper's mechanism tested",
            "(Sec. sec:dis) air passing through a dense block slows it, the drag balancing "
            "gravity, giving kinetic waves; in vacuum the waves disappear; Raafat et al.: "
            "wave speed rises linearly with the mass flow rate",
            "; ".join(texts) if texts else "no runs",
            "answered",
            why,
            figs,
            " && ".join(commands),
            tables,
        )
    ]
