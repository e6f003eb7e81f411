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
        f["seed"], f["mu_w"] = model.particles.seed, mu
        fits.append(f)
        profiles.append(prof)
    return fits, profiles


def _figure(ctx: Context, fits: list[dict], profiles: list) -> str:
    plt = _pyplot()
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(13, 3.6))
    mus = sorted({f["mu_w"] for f in fits})
    for f, prof in zip(fits, profiles, strict=True):
        c = f"C{mus.index(f['mu_w'])}"
        z = np.linspace(0, prof.depth[-1], 100)
        ax.plot(prof.depth, prof.wall_stress, "o", ms=2.5, color=c)
        ax.plot(z, f["P_s"] * (1 - np.exp(-z / f["lambda"])), "-", lw=0.8, color=c)
        bx.plot(prof.depth, prof.vertical_stress, "o-", ms=2.5, lw=0.8, color=c)
    for k, mu in enumerate(mus):
        ax.plot([], [], "o-", color=f"C{k}", label=f"μ_w = {mu:g}")
        group = [f for f in fits if f["mu_w"] == mu]
        lam = [f["lambda"] for f in group]
        cx.errorbar(1 / mu, np.mean(lam), yerr=np.std(lam, ddof=1) / np.sqrt(len(lam))
                    if len(lam) > 1 else 0, fmt="o", color=f"C{k}")  # fmt: skip
        cx.plot([1 / mu] * len(lam), lam, ".", color=f"C{k}", alpha=0.5)
    k_mean = float(np.mean([f["K_stress"] for f in fits]))
    inv = np.linspace(0, 1.1 / min(mus), 50)
    cx.plot(inv, fits[0]["hydraulic_radius"] * inv / k_mean, "k--", lw=1,
            label=f"D/(4 K μ_w), K = {k_mean:.2f} (stress)")  # fmt: skip
    ax.legend(fontsize=7)
    ax.set_xlabel("depth below the top z (cm)")
    ax.set_ylabel("wall normal stress σ_w (dyn/cm²)")
    ax.set_title("σ_w per seed and its fit P_s(1 − e^(−z/λ))", fontsize=8)
    bx.set_xlabel("depth below the top z (cm)")
    bx.set_ylabel("vertical stress σ_yy (dyn/cm²)")
    bx.set_title("mean vertical stress from the pair stress", fontsize=8)
    cx.set_xlabel("1 / μ_w")
    cx.set_ylabel("λ (cm)")
    cx.set_title("λ per seed (dots), mean ± error", fontsize=8)
    cx.legend(fontsize=7)
    fig.tight_layout()
    return ctx.save_figure(fig, "janssen_pipe.png")


def _row(group: list[dict], d: float) -> dict:
    keys = ("P_s", "lambda", "K", "K_stress", "mu_mob", "K_lambda_mob", "mu_eff", "janssen_P_s")
    m = {k: _mean_err([f[k] for f in group]) for k in keys}
    return {
        "μ_w": group[0]["mu_w"],
        "columns": len(group),
        "P_s (dyn/cm²)": pm(*m["P_s"], digits=0),
        "ρ_b g D/(4 μ_w)": f"{m['janssen_P_s'][0]:.0f}",
        "λ (cm)": pm(*m["lambda"], digits=3),
        "λ / D": pm(m["lambda"][0] / d, (m["lambda"][1] or 0) / d, digits=3),
        "K = D/(4 μ_w λ)": pm(*m["K"], digits=3),
        "μ mobilised at the wall": pm(*m["mu_mob"], digits=3),
        "K = D/(4 μ_mob λ)": pm(*m["K_lambda_mob"], digits=3),
        "K = σ_w/σ_yy (stress)": pm(*m["K_stress"], digits=3),
        "μ_eff = ρ_b g D/(4 P_s)": pm(*m["mu_eff"], digits=3),
    }


def janssen_pipe(ctx: Context) -> list[Section]:
    """Janssen's law in a pipe: K and lambda with their errors over the seeds, per mu_w."""
    if ctx.quick:
        return []
    wf = run_workflow(WORKFLOW, ctx.out, ctx.jobs, ctx.quick)
    fits, profiles = column_fits(wf)
    if not fits:
        return []
    d = wf.points[0].scenario.geometry.width
    rows = [
        _row([f for f in fits if f["mu_w"] == mu], d) for mu in sorted({f["mu_w"] for f in fits})
    ]
    ours = "; ".join(
        f"μ_w = {r['μ_w']:g}: λ = {r['λ (cm)']} cm, K = {r['K = D/(4 μ_w λ)']} (from λ), "
        f"{r['K = D/(4 μ_mob λ)']} (at the mobilised μ {r['μ mobilised at the wall']}), "
        f"{r['K = σ_w/σ_yy (stress)']} (stress)"
        for r in rows
    )
    return [
        Section(
            "janssen_pipe",
            "Janssen's law in a pipe (3-d): wall normal stress against depth",
            "issue 25: the wall normal stress of a static frictional column saturates, "
            "σ_w = P_s (1 − exp(−z/λ)), λ = D/(4 K μ_w)",
            ours,
            "answered",
            "each seed's settled column (D = 1.2 cm, D/d = 6, 800 spheres, μ = 0.5 between "
            "spheres): the inward wall force per wall area of 0.5 cm depth bins, fitted; "
            "errors are the scatter over the seeds. Janssen's K from λ assumes the wall "
            "friction fully mobilised; the friction the wall actually carries, Σ|F_y|/ΣF_n, "
            "and the measured stress ratio σ_w/σ_yy (the pair stress of each bin's spheres) "
            "test that assumption",
            [_figure(ctx, fits, profiles)],
            f"gwslot granwaves sweep workflows/{WORKFLOW}.toml -o docs/report/runs/{WORKFLOW} -j 1",
            rows,
        )
    ]
