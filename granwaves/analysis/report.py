"""One or several runs -> ``analysis.json``, ``flux_density.csv``, the wave-speed table.

The table is the paper's Table ``table:vdense`` (N, <n_i> = N / L, wave speed) with the
measured error, the second method, and the slope of the pooled flux-density curve at
each run's mean density (eq. ``eq:kvel``) for comparison.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from granwaves.analysis.character import CharacterOptions, characterise
from granwaves.analysis.fieldsio import Fields, Run
from granwaves.analysis.flux import (
    FluxDensityCurve,
    FluxOptions,
    flux_density_curve,
    flux_samples,
    residence_window,
)
from granwaves.analysis.regimes import flow_regime, stagnant_zones
from granwaves.analysis.waves import NotEnoughData, WaveOptions, measure_waves
from granwaves.errors import InputError

#: format version of analysis.json
SCHEMA = 1
#: steady-state thresholds r of the sensitivity scan (the paper: "0.1 to infinity")
R_SCAN = (0.5, 1.0, 2.0, math.inf)


@dataclass(frozen=True)
class AnalysisOptions:
    skip: float = 0.1  # fraction of the record dropped as transient
    waves: WaveOptions = field(default_factory=WaveOptions)
    flux: FluxOptions = field(default_factory=FluxOptions)
    character: CharacterOptions = field(default_factory=CharacterOptions)
    r_scan: tuple[float, ...] = R_SCAN


def _wave_speed_for_character(w: dict) -> float | None:
    if w["speed"] is not None:
        return float(w["speed"])
    return None


def analyze_fields(fields: Fields, opts: AnalysisOptions) -> dict[str, Any]:
    """Wave speeds and kinetic/dynamic diagnostics of one run's (transient-free) fields."""
    out: dict[str, Any] = {
        "n_samples": fields.nt,
        "mean_density": fields.mean_density(),
        "mean_vy": fields.mean_vy(),
        "steady_state_filter_data": fields.has_forces,
    }
    try:
        res = measure_waves(fields, opts.waves)
    except NotEnoughData as exc:
        out.update(
            wave_status=f"not enough data: {exc}",
            # without the file name: the same run gives the same table row wherever it ran
            wave_status_reason=f"not enough data: {str(exc).replace(f'{fields.source}: ', '', 1)}",
            wave_speed=None,
            wave_speed_err=None,
            waves=None,
            character=[],
            verdict=None,
        )
        out["_wave_result"] = None
        out["regime"] = flow_regime(fields)
        return out
    waves = res.as_dict()
    out["_wave_result"] = res
    out.update(
        wave_status=res.status,
        wave_speed=waves["speed"],
        wave_speed_err=waves["stderr"],
        wave_method=waves["method"],
        wave_direction=waves["direction"],
        methods_agree=waves["agree"],
        waves=waves,
    )
    speeds = [_wave_speed_for_character(w) for w in waves["waves"]]
    usable = [s for s in speeds if s is not None]
    chars = characterise(fields, usable, opts.character) if usable else []
    by_speed = dict(zip(usable, chars, strict=True))
    out["character"] = []
    for w, s in zip(waves["waves"], speeds, strict=True):
        if s is None:
            continue
        c = by_speed[s].as_dict()
        c["direction"] = w["direction"]
        # a component moving with the particles is advected noise, not a kinetic wave
        c["speed_minus_mean_vy"] = s - out["mean_vy"]
        se = w["stderr"]
        c["comoving_with_particles"] = bool(se is not None and abs(s - out["mean_vy"]) <= 2.0 * se)
        out["character"].append(c)
    dom = out["character"][0] if out["character"] and waves["speed"] is not None else None
    out["verdict"] = dom["verdict"] if dom else None
    out["correlation"] = dom["correlation"] if dom else None
    out["correlation_err"] = dom["correlation_stderr"] if dom else None
    out["contrast_growth_rate"] = dom["growth_rate"] if dom else None
    out["contrast_growth_rate_err"] = dom["growth_rate_stderr"] if dom else None
    out["regime"] = flow_regime(fields)
    out["stagnant_zones"] = stagnant_zones(fields)
    return out


def _curve_summary(curve: FluxDensityCurve | None, opts: FluxOptions) -> dict[str, Any]:
    if curve is None:
        return {"status": "not enough data"}
    fit = curve.fit
    return {
        "status": "ok" if fit is not None else "no fit",
        "r": opts.r,
        "filter_applied": curve.filter_applied,
        "kept_fraction": curve.kept_fraction,
        "block_length_samples": curve.block_length,
        "n_bootstrap": opts.n_boot,
        "groups": int(curve.n.size),
        "fit": None
        if fit is None
        else {
            "kind": "weighted polynomial",
            "degree": fit.degree,
            "chosen_by": "fixed" if opts.degree else "AICc",
            "centre": fit.centre,
            "coefficients": fit.coef.tolist(),
            "chi2_dof": fit.chi2_dof,
            "error_scale": fit.scale,
        },
        "notes": curve.notes,
    }


def _pooled_curve(
    runs_fields: list[tuple[str, Fields]], opts: FluxOptions
) -> tuple[FluxDensityCurve | None, list[str]]:
    notes = []
    samples = [flux_samples(f, opts, label) for label, f in runs_fields]
    if not all(s.filter_applied for s in samples) and not math.isinf(opts.r):
        missing = [s.label for s in samples if not s.filter_applied]
        notes.append(
            "steady-state filter not applied to "
            + ", ".join(missing)
            + ": no wall_fy/mass/gravity in the fields, or gravity = 0 (no weight to test)"
        )
    try:
        return flux_density_curve(samples, opts), notes
    except InputError as exc:
        notes.append(str(exc))
        return None, notes


def _r_scan(runs_fields, opts: AnalysisOptions, at: list[float]) -> list[dict]:
    """Slope at each mean density for several thresholds r (the paper's check)."""
    rows = []
    for r in opts.r_scan:
        fo = replace(opts.flux, r=r, n_boot=min(opts.flux.n_boot, 200))
        curve, _ = _pooled_curve(runs_fields, fo)
        row: dict[str, Any] = {"r": r if math.isfinite(r) else "inf"}
        if curve is not None and curve.fit is not None:
            row["kept_fraction"] = curve.kept_fraction
            row["slopes"] = [list(curve.slope_at(n0)) for n0 in at]
        else:
            row["slopes"] = None
        rows.append(row)
    return rows


def analyze_runs(runs: list[Run], opts: AnalysisOptions | None = None) -> dict[str, Any]:
    """Analyze several runs: per-run waves and character, one pooled flux-density curve.

    Returns the ``analysis.json`` content; ``_curve`` and per-run ``_wave_result`` /
    ``_fields`` entries (stripped before writing) feed the figures and the CSV files.
    """
    opts = opts or AnalysisOptions()
    t0 = time.perf_counter()
    per_run = []
    runs_fields = []
    for run in runs:
        fields = run.fields.skip_transient(opts.skip)
        info = analyze_fields(fields, opts)
        info = {
            "run": str(run.path),
            "label": run.name,
            "fields_origin": run.fields_origin,
            "engine": (run.manifest or {}).get("engine"),
            "N": run.particle_count,
            "skip_fraction": opts.skip,
            **info,
            "_fields": fields,
        }
        per_run.append(info)
        runs_fields.append((run.name, fields))
    curve, notes = _pooled_curve(runs_fields, opts.flux)
    flux = _curve_summary(curve, opts.flux)
    flux["notes"] = notes + flux.get("notes", [])
    if curve is not None:
        flux["force_window_samples"] = [
            opts.flux.force_window or residence_window(f) for _, f in runs_fields
        ]
    means = [r["mean_density"] for r in per_run]
    flux["r_sensitivity"] = _r_scan(runs_fields, opts, means)
    own_curves = (
        [curve] if len(runs) == 1 else [_pooled_curve([rf], opts.flux)[0] for rf in runs_fields]
    )
    if len(runs) > 1 and curve is not None:
        flux["pooling"] = pooling_consistency(curve, own_curves, [r["label"] for r in per_run])
        if flux["pooling"]["chi2_dof"] is not None and flux["pooling"]["chi2_dof"] > 3:
            flux["notes"].append(
                f"the runs' curves differ (chi2/dof = {flux['pooling']['chi2_dof']:.3g} against "
                "the pooled curve): j(n) depends on N, so each run is compared with its own "
                "curve's slope ('flux_slope'); the pooled slope is 'flux_slope_pooled'"
            )
    for info, own in zip(per_run, own_curves, strict=True):
        n0 = info["mean_density"]
        slope, err = own.slope_at(n0) if own is not None else (math.nan, math.nan)
        info["flux_slope"] = slope
        info["flux_slope_err"] = err
        info["flux_slope_by_degree"] = own.slopes_by_degree(n0) if own is not None else {}
        info["speed_vs_slope"] = compare(
            info.get("wave_speed"), info.get("wave_speed_err"), slope, err
        )
        if len(runs) > 1:
            ps, pe = curve.slope_at(n0) if curve is not None else (math.nan, math.nan)
            info["flux_slope_pooled"] = ps
            info["flux_slope_pooled_err"] = pe
            info["speed_vs_pooled_slope"] = compare(
                info.get("wave_speed"), info.get("wave_speed_err"), ps, pe
            )
    elapsed = time.perf_counter() - t0
    out: dict[str, Any] = {
        "schema": SCHEMA,
        "paper": 'J. Lee, "Density waves in the flows of granular media"',
        "flux_density": flux,
        "runs": per_run,
        "timing": {"analysis_s": elapsed},
        "_curve": curve,
    }
    if len(per_run) == 1:
        # a single run: its results at the top level too (docs/design.md's sweep columns)
        for key in (
            "wave_speed",
            "wave_speed_err",
            "wave_method",
            "wave_status",
            "mean_vy",
            "mean_density",
            "N",
            "flux_slope",
            "flux_slope_err",
            "speed_vs_slope",
            "correlation",
            "correlation_err",
            "contrast_growth_rate",
            "contrast_growth_rate_err",
            "verdict",
        ):
            out[key] = per_run[0].get(key)
    return out


def pooling_consistency(
    pooled: FluxDensityCurve, own: list[FluxDensityCurve | None], labels: list[str]
) -> dict[str, Any]:
    """Do the runs share one j(n)? chi2 of each run's group means against the pooled ones.

    The paper pools N = 150 ... 337 on the claim that "for the intermediate values of
    n_i all the systems give good estimates, which agree with each other"; this tests it.
    """
    chi2, dof, per = 0.0, 0, {}
    for label, c in zip(labels, own, strict=True):
        if c is None:
            continue
        idx = np.searchsorted(pooled.n, c.n)
        idx = np.clip(idx, 0, pooled.n.size - 1)
        near = np.abs(pooled.n[np.clip(idx, 0, pooled.n.size - 1)] - c.n) < 1e-6 * (1 + c.n)
        if not np.any(near):
            continue
        z = (c.j[near] - pooled.j[idx[near]]) / c.err[near]
        chi2 += float((z * z).sum())
        dof += int(near.sum())
        per[label] = float((z * z).mean())
    return {"chi2_dof": chi2 / dof if dof else None, "groups": dof, "per_run_chi2_dof": per}


def compare(speed, speed_err, slope, slope_err) -> dict[str, Any]:
    """Wave speed vs flux-density slope: difference, z and agreement within 2 sigma."""
    vals = [speed, speed_err, slope, slope_err]
    if any(v is None or not np.isfinite(v) for v in vals):
        return {"difference": None, "z": None, "agree": None}
    diff = speed - slope
    se = math.hypot(speed_err, slope_err)
    z = diff / se if se > 0 else math.inf
    return {"difference": diff, "combined_err": se, "z": z, "agree": bool(abs(z) <= 2.0)}


#: scalars copied to ``analysis["summary"]`` (the sweep's results.csv columns)
SUMMARY_KEYS = (
    "wave_speed",
    "wave_speed_err",
    "wave_method",
    "wave_status",
    "mean_density",
    "flux_slope",
    "flux_slope_err",
    "correlation",
    "correlation_err",
    "contrast_growth_rate",
    "contrast_growth_rate_err",
    "verdict",
)


def summary(analysis: dict[str, Any]) -> dict[str, Any]:
    """Flat scalars of a single-run analysis (docs/design.md's sweep table columns)."""
    if len(analysis["runs"]) != 1:
        return {}
    run = analysis["runs"][0]
    out = {k: run.get(k) for k in SUMMARY_KEYS}
    out["wave_status"] = run.get("wave_status_reason", out.get("wave_status"))
    waves = run.get("waves") or {}
    dom = (waves.get("waves") or [{}])[0]
    f = dom.get("fourier") or {}
    out.update(
        fourier_speed=f.get("speed"),
        fourier_speed_err=f.get("stderr"),
        methods_agree=run.get("methods_agree"),
        n_waves=waves.get("n_waves"),
        speed_slope_z=(run.get("speed_vs_slope") or {}).get("z"),
        speed_slope_agree=(run.get("speed_vs_slope") or {}).get("agree"),
        regime=(run.get("regime") or {}).get("regime"),
        acceleration=(run.get("regime") or {}).get("acceleration"),
        stagnant_spacing=(run.get("stagnant_zones") or {}).get("spacing"),
    )
    return out


def write_outputs(
    analysis: dict[str, Any], runs: list[Run], out: Path, figures: bool = True
) -> dict[str, Any]:
    """Write analysis.json, flux_density.csv, wave_speeds.csv/.md (and figures) to ``out``.

    Returns the JSON-ready dict written as analysis.json.
    """
    from granwaves.rundir import _jsonable, atomic_write_json, atomic_write_text

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    drawn: list[str] = []
    t0 = time.perf_counter()
    if figures:
        from granwaves.analysis.figures import plot_flux_density, plot_waves

        p = plot_flux_density(analysis, out / "flux_density.png")
        drawn += [str(p)] if p else []
        for r in analysis["runs"]:
            name = "waves.png" if len(runs) == 1 else f"waves_{r['label']}.png"
            p = plot_waves(r, out / name)
            drawn += [str(p)] if p else []
    for run in runs:  # the run's own space-time diagrams (granwaves.plot), when present
        own = (run.path / "density.png", run.path / "velocity.png")
        drawn += [str(p) for p in own if p.exists()]
    analysis["timing"]["figures_s"] = time.perf_counter() - t0
    analysis["figures"] = drawn
    analysis["summary"] = summary(analysis)
    rows = table_rows(analysis)
    atomic_write_text(out / "flux_density.csv", flux_csv(analysis.get("_curve")))
    atomic_write_text(out / "wave_speeds.csv", table_csv(rows))
    atomic_write_text(out / "wave_speeds.md", table_markdown(rows))
    names = ("analysis.json", "flux_density.csv", "wave_speeds.csv", "wave_speeds.md")
    analysis["outputs"] = [str(out / f) for f in names]
    clean = _jsonable(strip_private(analysis))
    atomic_write_json(out / "analysis.json", clean)  # last: its presence means done
    return clean


def analyze_directory(
    run_dir: str | Path, figures: bool = True, opts: AnalysisOptions | None = None
) -> dict[str, Any]:
    """Analyze one run directory and write the outputs into it (used by ``sweep``).

    Bad input raises InputError; a run too short for a wave speed is not an error
    here: analysis.json says "not enough data" and the flux-density part is kept.
    """
    from granwaves.analysis.fieldsio import load_run

    run = load_run(run_dir)
    return write_outputs(analyze_runs([run], opts), [run], Path(run_dir), figures=figures)


def strip_private(obj: Any) -> Any:
    """Drop the ``_``-prefixed entries (arrays and objects for figures) before writing."""
    if isinstance(obj, dict):
        return {k: strip_private(v) for k, v in obj.items() if not str(k).startswith("_")}
    if isinstance(obj, list):
        return [strip_private(v) for v in obj]
    return obj


# --------------------------------------------------------------------------- tables


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def table_rows(analysis: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows of the Table ``table:vdense``-style wave-speed table, one per run, by N."""
    rows = []
    for r in sorted(analysis["runs"], key=lambda r: (r.get("N") or 0, r["label"])):
        dom = (r.get("waves") or {}).get("waves") or [{}]
        f = (dom[0].get("fourier") or {}) if dom else {}
        cmp_ = r.get("speed_vs_slope") or {}
        rows.append(
            {
                "run": r["label"],
                "N": r.get("N"),
                "mean_density": r.get("mean_density"),
                "wave_speed": r.get("wave_speed"),
                "wave_speed_err": r.get("wave_speed_err"),
                "method": r.get("wave_method"),
                "fourier_speed": f.get("speed"),
                "fourier_speed_err": f.get("stderr"),
                "methods_agree": r.get("methods_agree"),
                "n_waves": (r.get("waves") or {}).get("n_waves"),
                "flux_slope": r.get("flux_slope"),
                "flux_slope_err": r.get("flux_slope_err"),
                "flux_slope_pooled": r.get("flux_slope_pooled", r.get("flux_slope")),
                "flux_slope_pooled_err": r.get("flux_slope_pooled_err", r.get("flux_slope_err")),
                "speed_slope_z": cmp_.get("z"),
                "speed_slope_agree": cmp_.get("agree"),
                "verdict": r.get("verdict"),
                "status": r.get("wave_status"),
            }
        )
    return rows


def table_csv(rows: list[dict[str, Any]]) -> str:
    """The wave-speed table as CSV (empty cells for missing values)."""
    import csv
    import io

    buf = io.StringIO()
    if not rows:
        return ""
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: _fmt(v, 6) if isinstance(v, float) else v for k, v in row.items()})
    return buf.getvalue()


def _pm(v: Any, e: Any) -> str:
    if v is None or not np.isfinite(v):
        return "n/a"
    return f"{v:.3g}" + (f" ± {e:.2g}" if e is not None and np.isfinite(e) else "")


def table_markdown(rows: list[dict[str, Any]]) -> str:
    """The wave-speed table as Markdown, laid out like the paper's Table table:vdense."""
    lines = [
        "| N | ⟨n_i⟩ | wave speed (cm/s) | Fourier (cm/s) | dj/dn at ⟨n_i⟩, own run (cm/s) "
        "| dj/dn, pooled (cm/s) | agree | verdict |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        agree = {True: "yes", False: "no", None: "–"}[r["speed_slope_agree"]]
        n = r["N"]
        lines.append(
            f"| {int(n) if n is not None and float(n).is_integer() else _fmt(n)} "
            f"| {_fmt(r['mean_density'], 3)} "
            f"| {_pm(r['wave_speed'], r['wave_speed_err'])} "
            f"| {_pm(r['fourier_speed'], r['fourier_speed_err'])} "
            f"| {_pm(r['flux_slope'], r['flux_slope_err'])} "
            f"| {_pm(r['flux_slope_pooled'], r['flux_slope_pooled_err'])} "
            f"| {agree} | {r['verdict'] or '–'} |"
        )
    return "\n".join(lines) + "\n"


def flux_csv(curve: FluxDensityCurve | None) -> str:
    """``flux_density.csv``: the pooled groups with their errors, the fit, band, slope."""
    header = "n,j,j_err,count,fit_j,fit_lo,fit_hi,slope,slope_lo,slope_hi\n"
    if curve is None or curve.n.size == 0:
        return header
    if curve.fit is not None:
        fit = curve.fit.value(curve.n)
        lo, hi = curve.band(curve.n)
        sl = curve.fit.slope(curve.n)
        slo, shi = curve.slope_band(curve.n)
    else:
        fit = lo = hi = sl = slo = shi = np.full(curve.n.shape, np.nan)
    lines = [header.rstrip("\n")]
    for row in zip(
        curve.n, curve.j, curve.err, curve.count, fit, lo, hi, sl, slo, shi, strict=True
    ):
        lines.append(",".join(_fmt(float(v), 7) for v in row))
    return "\n".join(lines) + "\n"
