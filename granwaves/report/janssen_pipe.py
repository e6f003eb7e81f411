"""Issue 25's Janssen section: the wall normal stress of settled frictional columns of
spheres in a pipe against depth (workflows/janssen_pipe.toml).

Each seed's settled column (the settling's ``settled.csv``, with the wall force and the
pair stress of every sphere) gives the profile sigma_w(z) of
:mod:`granwaves.analysis.janssen`, the fit P_s (1 - exp(-z / lambda)), Janssen's K =
D / (4 mu_w lambda) (friction fully mobilised), the K measured directly from the stress,
sigma_w / sigma_yy, and the wall friction actually mobilised; the errors are the scatter
over the seeds (standard error of the mean). Not in ``--quick`` (a settling per seed).
"""

from __future__ import annotations

import numpy as np

from granwaves.analysis.figures import _pyplot
from granwaves.analysis.janssen import (
    derived,
    fit_janssen,
    janssen_profile,
    measured_k,
)
from granwaves.engines.settle import SETTLED_CSV, cache_root
from granwaves.report.common import Context, Section, pm
from granwaves.report.runs import run_workflow
from granwaves.rundir import read_manifest

WORKFLOW = "janssen_pipe"
#: depth bins of the profile (cm): 2.5 sphere diameters of the workflow's pipe
BIN_HEIGHT = 0.5


def _mean_err(xs: list[float]) -> tuple[float, float | None]:
    a = np.array(xs, float)
    return float(a.mean()), (float(a.std(ddof=1) / np.sqrt(len(a))) if len(a) > 1 else None)


def column_fits(wf) -> tuple[list[dict], list]:
    """(one fit per finished seed, its profile) from the runs' settled columns."""
    fits, profiles = [], []
    for p in sorted(wf.points, key=lambda p: p.scenario.particles.seed):
        m = read_manifest(wf.run_dir(p), strict=True) or {}
        key = (m.get("settled") or {}).get("cache_key")
        csv = cache_root() / str(key) / SETTLED_CSV
        if m.get("status") != "ok" or not key or not csv.exists():
            continue
        model = p.scenario
        width, g, mu = model.geometry.width, model.run.gravity, model.wall.mu
        prof = janssen_profile(
            csv, width, model.particles.density, g, BIN_HEIGHT, model.particles.mass
        )
        f = fit_janssen(prof)
        if f.get("P_s") is None:
            continue
        f.update(derived(f, mu, width, g), K_stress=measured_k(prof), mu_mob=prof.mu_mobilised)
        f["K_lambda_mob"] = f["hydraulic_radius"] / (prof.mu_mobilised * f["lambda"])
        f["janssen_P_s"] = f["rho_b"] * g * f["hydraulic_radius"] / mu
        f["seed"] = model.particles.seed
        fits.append(f)
        profiles.append(prof)
    return fits, profiles


def _figure(ctx: Context, fits: list[dict], profiles: list) -> str:
    plt = _pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 3.6))
    for i, (f, prof) in enumerate(zip(fits, profiles, strict=True)):
        z = np.linspace(0, prof.depth[-1], 100)
        ax.plot(prof.depth, prof.wall_stress, "o", ms=3, color=f"C{i}")
        ax.plot(z, f["P_s"] * (1 - np.exp(-z / f["lambda"])), "-", lw=1, color=f"C{i}")
        bx.plot(prof.depth, prof.vertical_stress, "o-", ms=3, lw=1, color=f"C{i}")
        hydro = prof.rho_b * prof.gravity * z
        ax.plot(z, f["K_stress"] * hydro, ":", lw=0.8, color=f"C{i}")
    ax.set_xlabel("depth below the top z (cm)")
    ax.set_ylabel("wall normal stress σ_w (dyn/cm²)")
    ax.set_title("σ_w per seed, fit P_s(1 − e^(−z/λ)); dotted: K ρ_b g z", fontsize=8)
    bx.set_xlabel("depth below the top z (cm)")
    bx.set_ylabel("vertical stress σ_yy (dyn/cm²)")
    bx.set_title("mean vertical stress from the pair stress", fontsize=8)
    fig.tight_layout()
    return ctx.save_figure(fig, "janssen_pipe.png")


def janssen_pipe(ctx: Context) -> list[Section]:
    """Janssen's law in a pipe: K and lambda with their errors over the seeds."""
    if ctx.quick:
        return []
    wf = run_workflow(WORKFLOW, ctx.out, ctx.jobs, ctx.quick)
    fits, profiles = column_fits(wf)
    if not fits:
        return []
    keys = ("P_s", "lambda", "K", "K_stress", "mu_mob", "K_lambda_mob", "mu_eff", "rho_b")
    m = {k: _mean_err([f[k] for f in fits]) for k in keys}
    mu_w = wf.points[0].scenario.wall.mu
    d = wf.points[0].scenario.geometry.width
    row = {
        "columns": len(fits),
        "P_s (dyn/cm²)": pm(*m["P_s"], digits=0),
        "λ (cm)": pm(*m["lambda"], digits=3),
        "λ / D": pm(m["lambda"][0] / d, (m["lambda"][1] or 0) / d, digits=3),
        "K = D/(4 μ_w λ)": pm(*m["K"], digits=3),
        "K = σ_w/σ_yy (stress)": pm(*m["K_stress"], digits=3),
        "μ mobilised at the wall": pm(*m["mu_mob"], digits=3),
        "K = D/(4 μ_mob λ)": pm(*m["K_lambda_mob"], digits=3),
        "μ_eff = ρ_b g D/(4 P_s)": pm(*m["mu_eff"], digits=3),
        "ρ_b (g/cm³)": pm(*m["rho_b"], digits=3),
    }
    rows = [
        row,
        *(
            {
                "columns": f"seed {f['seed']}",
                "P_s (dyn/cm²)": f"{f['P_s']:.0f} ± {f['P_s_err']:.0f}",
                "λ (cm)": f"{f['lambda']:.3f} ± {f['lambda_err']:.3f}",
                "K = D/(4 μ_w λ)": f"{f['K']:.3f}",
                "K = σ_w/σ_yy (stress)": f"{f['K_stress']:.3f}",
                "μ mobilised at the wall": f"{f['mu_mob']:.3f}",
            }
            for f in fits
        ),
    ]
    return [
        Section(
            "janssen_pipe",
            "Janssen's law in a pipe (3-d): wall normal stress against depth",
            "issue 25: the wall normal stress of a static frictional column saturates, "
            "σ_w = P_s (1 − exp(−z/λ)), λ = D/(4 K μ_w)",
            f"λ = {row['λ (cm)']} cm = {row['λ / D']} D; K = {row['K = D/(4 μ_w λ)']} "
            f"from λ at μ_w = {mu_w:g}, {row['K = D/(4 μ_mob λ)']} at the mobilised "
            f"μ = {row['μ mobilised at the wall']}; K = σ_w/σ_yy measured "
            f"{row['K = σ_w/σ_yy (stress)']}",
            "answered",
            "each seed's settled column (D = 1.2 cm, D/d = 6, 800 spheres, μ = μ_w = 0.5): "
            "the inward wall force per wall area of 0.5 cm depth bins, fitted; errors are "
            "the scatter over the seeds. Janssen's K from λ assumes the wall friction fully "
            "mobilised; the measured stress ratio σ_w/σ_yy (the pair stress of each bin's "
            "spheres) and the friction the wall actually carries, Σ|F_y|/ΣF_n, test it",
            [_figure(ctx, fits, profiles)],
            f"gwslot granwaves sweep workflows/{WORKFLOW}.toml -o docs/report/runs/{WORKFLOW} -j 1",
            rows,
        )
    ]
