"""The paper's theory with its simulation's closures (issue 26, items 4-6).

For each N of Table vdense (``workflows/closures_tube.toml``) and each gamma_n of Fig.
dtube (``workflows/closures_dtube.toml``), the runs' coarse-grained fields
(:mod:`granwaves.coarse`, ``fields.nc``, made here when missing) give the measured
closures (:mod:`granwaves.coarse.closures`); the theory fed with them
(:mod:`granwaves.coarse.prediction`) gives the uniform flow, the kinetic-wave speed and
the growth rate of eq. ``eq:omega``; these are set against the DEM's waves (the
physical waves of :func:`granwaves.analysis.pipeline.analyze_point`, errors between
seeds). Tests: a predicted and a measured speed agree when |z| < 2 with both errors;
the theory calls the uniform flow unstable when its growth rate is three jackknife
errors above zero; the DEM shows dynamic waves when a branch has that verdict.
``--quick``: N = 225 only, one seed, 1 s (the time-block replicates); no Fig. dtube.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from granwaves.coarse import coarse_grain_run
from granwaves.coarse.closures import (
    ClosureOptions,
    block_replicates,
    cell_sums,
    measure_closures,
    steady_samples,
)
from granwaves.coarse.dataset import NETCDF_FILE
from granwaves.coarse.prediction import Estimate, continuum_run, predict
from granwaves.report.closures_figures import closure_figure, spacetime_figure, speed_figure
from granwaves.report.closures_locality import locality_section
from granwaves.report.common import Context, PointGroup, Section, agree, pm, point_groups
from granwaves.report.regime_map import workflow
from granwaves.report.wave_rows import shown_waves

OPTS = ClosureOptions()
#: the theory calls the uniform flow unstable at this many jackknife errors above zero
GROWTH_SIGMA = 3.0
#: a continuum run whose closure evaluations were clipped more often than this (it left
#: the measured (rho, V) domain) is not compared with the DEM
MAX_CLIPPED = 0.5


def _dataset(run_dir: Path):
    # lazy: xarray +368 ms at import (bench_imports.py)
    import xarray as xr

    nc = run_dir / NETCDF_FILE
    if nc.exists():
        return xr.open_dataset(nc, engine="h5netcdf")
    return coarse_grain_run(run_dir, write=True)


def _run_dirs(wf, group: PointGroup) -> list[Path]:
    dirs = [wf.run_dir(p) for p in group.points]
    return [d for d in dirs if (d / "dump.lammpstrj").exists() or (d / NETCDF_FILE).exists()]


def _mean_err(values: list[float]) -> tuple[float, float]:
    x = np.asarray([v for v in values if math.isfinite(v)])
    if x.size == 0:
        return math.nan, math.nan
    return float(x.mean()), float(x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else math.nan


def continuum_runs(wf, group: PointGroup, closures, span: float) -> list:
    """The continuum from each run's CG state at the start of its steady record."""
    sc = group.scenario
    out = []
    for d in _run_dirs(wf, group):
        with _dataset(d) as ds:
            out.append(
                continuum_run(ds, closures, sc.geometry.width, sc.run.gravity, OPTS.skip, span)
            )
    return out


def point_closures(wf, group: PointGroup):
    """The group's closures (replicates: its seeds, or time blocks of its one run) and
    its mean density rho0 (the CG density's mean: mass over the tube's area)."""
    samples, rho0 = [], []
    for d in _run_dirs(wf, group):
        with _dataset(d) as ds:
            samples.append(steady_samples(ds, OPTS))
            rho0.append(float(ds["density"].mean()))
    blocks = [block_replicates(s, OPTS) for s in samples]  # per run (the locality test)
    if len(samples) == 1:
        reps, kind = blocks[0], "time blocks of one run"
    else:
        reps, kind = [cell_sums(s, OPTS) for s in samples], "seeds"
    return measure_closures(reps, kind, OPTS), float(np.mean(rho0)), blocks


def _z(a: Estimate, value: float, err: float) -> tuple[bool, float]:
    return agree(a.value, a.err, value, err)


def _nearest(estimate: Estimate, waves):
    """(wave, agrees, |z|) of the wave nearest ``estimate`` in z (None without waves)."""
    best = None
    for w in waves:
        ok, z = _z(estimate, w.speed.mean, w.speed.err)
        if math.isfinite(z) and (best is None or z < best[2]):
            best = (w, ok, z)
    return best


def _ztext(best) -> str | float:
    return round(best[2], 1) if best else "n/a"


def _row(label: dict, group: PointGroup, closures, rho0: float, cont: list) -> dict:
    sc = group.scenario
    W, g, L = sc.geometry.width, sc.run.gravity, sc.geometry.length
    p = predict(closures, rho0, W, g, L)
    a = group.analysis
    waves = shown_waves(a)
    flow = a.mean_flow
    lead = a.leading_branch
    dem_dynamic = any(b.verdict == "dynamic" and not b.weak_only for b in a.branches)
    grows = math.isfinite(p.max_growth.err) and p.max_growth.value > GROWTH_SIGMA * p.max_growth.err
    best = _nearest(p.flux_slope, waves)  # the DEM wave nearest the flux slope
    best_f = _nearest(p.kinetic_speed, waves)  # ... and nearest J' from f
    c_speed = _mean_err([c.continuum_speed for c in cont])
    d_speed = _mean_err([c.dem_speed for c in cont])
    clipped = max(
        (c.clipped_fraction for c in cont if math.isfinite(c.clipped_fraction)), default=0.0
    )
    # a continuum that left the measured states (its closures mostly clipped) predicts nothing
    best_c = _nearest(Estimate(*c_speed, len(cont)), waves) if clipped <= MAX_CLIPPED else None
    row = {
        **label,
        "n0 (1/cm^2)": round(sc.particles.count / (L * W), 2),
        "f/(rho g W) at n0": pm(p.balance.value, p.balance.err, 2),
        "V0 theory": pm(p.uniform_velocity.value, p.uniform_velocity.err),
        "V measured at n0": f"{p.v_searched[0]:.0f} … {p.v_searched[1]:.0f}",
        "DEM mean flow": pm(flow.mean, flow.err),
        "J' from f": pm(p.kinetic_speed.value, p.kinetic_speed.err),
        "dJ/drho (measured J)": pm(p.flux_slope.value, p.flux_slope.err),
        "DEM waves": ", ".join(f"{w.direction} {pm(w.speed.mean, w.speed.err)}" for w in waves)
        or "none",
        "z (dJ/drho vs nearest wave)": _ztext(best),
        "z (J' vs nearest wave)": _ztext(best_f),
        "growth theory (1/s)": pm(p.max_growth.value, p.max_growth.err, 2),
        "DEM growth (1/s)": pm(lead.growth.mean, lead.growth.err, 3) if lead else "n/a",
        "DEM dynamic": "yes" if dem_dynamic else "no",
        "continuum pattern speed": pm(*c_speed),
        "DEM CG pattern speed": pm(*d_speed),
        "z (continuum vs nearest wave)": _ztext(best_c)
        if clipped <= MAX_CLIPPED
        else "n/a (left the measured states)",
        "contrast continuum (end) / DEM": " / ".join(
            pm(*_mean_err(x), 2)
            for x in ([c.continuum_contrast for c in cont], [c.dem_contrast for c in cont])
        ),
        "closures clipped": f"{clipped:.1%}",
        "continuum failed": sum(bool(c.failure) for c in cont),
        "replicates": f"{closures.n_replicates} {closures.replicate_kind}",
    }
    verdict = {
        "uniform_flow": math.isfinite(p.uniform_velocity.value),
        "speed_agrees": bool(best and best[1]),
        "kinetic_agrees": bool(best_f and best_f[1]),
        "theory_grows": bool(grows),
        "growth_testable": math.isfinite(p.max_growth.value) and math.isfinite(p.max_growth.err),
        "dem_dynamic": dem_dynamic,
        "continuum_agrees": bool(best_c and best_c[1]),
        "continuum": cont,
        "prediction": p,
        "waves": waves,
        "rho0": rho0,
    }
    return row | {"_verdict": verdict}


def _study(ctx: Context, name: str, key, label, quick_filter=None):
    wf = workflow(name, ctx, quick_filter=quick_filter)
    groups = sorted(point_groups(wf), key=key)
    rows, made = [], []
    for g in groups:
        if not g.analysis.runs:
            continue
        closures, rho0, blocks = point_closures(wf, g)
        cont = continuum_runs(wf, g, closures, 0.5 if ctx.quick else 2.0)
        row = _row(label(g), g, closures, rho0, cont)
        row["_verdict"]["blocks"] = blocks
        rows.append(row)
        made.append((g, closures, row["_verdict"]))
    return wf, rows, made


def _summary(rows, made, what: str) -> tuple[str, str, str]:
    n = len(made)
    uniform = sum(v["uniform_flow"] for _, _, v in made)
    speed = sum(v["speed_agrees"] for _, _, v in made)
    testable = [v for _, _, v in made if v["growth_testable"]]
    grow_match = sum(v["theory_grows"] == v["dem_dynamic"] for v in testable)
    cont = sum(v["continuum_agrees"] for _, _, v in made)
    ours = (
        f"{what}: the measured friction balances the weight (a uniform flow exists) at the "
        f"mean density in {uniform}/{n}; the kinetic-wave speed dJ/drho of the measured "
        f"J(rho) agrees with a DEM wave in {speed}/{n}; the continuum run with the measured "
        f"closures from the DEM's state moves its pattern at a DEM wave's speed in {cont}/{n}; "
        f"eq:omega's growth verdict is testable (a uniform flow to perturb) in "
        f"{len(testable)}/{n}" + (f" and matches the DEM's in {grow_match}" if testable else "")
    )
    good = (uniform, speed, cont)
    verdict = "agrees" if all(x == n for x in good) and grow_match == len(testable) else "differs"
    why = (
        "per point: f/(rho g W) at n0 is the friction of the states at the mean density "
        "over their weight, no fit (below 1: they accelerate, no uniform flow there); V0 "
        "solves f(rho0, V0) = rho0 g W, searched only where the cells at rho0 straddle the "
        "weight (some two errors above, some two below); J' = V0 + "
        "rho0 dV0/drho (eq:rekvel with the measured f); dJ/drho the slope of the measured "
        "flux-density relation (eq:kvel); growth: the largest Im omega of eq:omega with the "
        "measured derivatives over k = 2 pi/L … 2 pi/1 cm (unstable at "
        f"{GROWTH_SIGMA:g} jackknife errors above 0); the continuum: eq:motion with the "
        "measured f and sigma (theory/closure_continuum.py) from each run's CG density and "
        "velocity at the start of its steady record, 2 s, its pattern speed (median "
        "cross-correlation shift every 50 ms; the DEM's CG density measured alike is shown) "
        "against the nearest tracked DEM wave; closures clipped: the share of evaluations "
        "outside the measured (rho, V) domain (above 50 %: the continuum left the measured "
        "states and is not compared). "
        "Errors: jackknife over the seeds (closures), scatter between seeds (continuum)."
    )
    return ours, verdict, why


def theory_with_closures(ctx: Context) -> list[Section]:
    """The report's section "The paper's theory with its simulation's closures"."""
    sections = []
    wf, rows, made = _study(
        ctx,
        "closures_tube",
        lambda g: g.scenario.particles.count,
        lambda g: {"N": g.scenario.particles.count},
        quick_filter=lambda p: p.scenario.particles.count == 225,
    )
    figs = [closure_figure(ctx, made, "closures_tube.png", "N")]
    figs.append(spacetime_figure(ctx, made, "closures_spacetime_tube.png", "N"))
    figs.append(
        speed_figure(
            ctx, made, "closures_speeds_tube.png", "N", lambda g: g.scenario.particles.count
        )
    )
    ours, verdict, why = _summary(rows, made, "Table vdense's N")
    local = locality_section(made, "N", wf.command())
    sections.append(
        Section(
            "closures_tube",
            "The paper's theory with its simulation's closures — Table vdense's tube",
            "eq:motion with a friction force and a pressure predicts kinetic waves at "
            "U = dj/drho (eq:rekvel) and dynamic waves where eq:omega has Im omega > 0",
            ours,
            verdict,
            why,
            figs,
            wf.command(),
            [{k: v for k, v in r.items() if k != "_verdict"} for r in rows],
        )
    )
    sections += [local] if local else []
    if ctx.quick:  # Fig. dtube's four gamma_n are not in --quick
        return sections
    wf, rows, made = _study(
        ctx,
        "closures_dtube",
        lambda g: g.scenario.contact.gamma_n,
        lambda g: {"gamma_n": g.scenario.contact.gamma_n},
    )
    figs = [closure_figure(ctx, made, "closures_dtube.png", "gamma_n")]
    figs.append(spacetime_figure(ctx, made, "closures_spacetime_dtube.png", "gamma_n"))
    figs.append(
        speed_figure(
            ctx, made, "closures_speeds_dtube.png", "gamma_n", lambda g: g.scenario.contact.gamma_n
        )
    )
    ours, verdict, why = _summary(rows, made, "Fig. dtube's gamma_n")
    sections.append(
        Section(
            "closures_dtube",
            "The paper's theory with its simulation's closures — Fig. dtube's gamma_n",
            "no dynamic waves for gamma_n up to 3e3 (the theory cannot say: f_ij unknown)",
            ours,
            verdict,
            why,
            figs,
            wf.command(),
            [{k: v for k, v in r.items() if k != "_verdict"} for r in rows],
        )
    )
    return sections
