"""The tables an analysis writes: wave branches, per-run waves, flux-density groups, and
the flat scalars of the sweep table.

* ``branches.csv`` / ``branches.md``: one row per wave branch (Table ``table:vdense``
  per branch: speed with its between-run error, runs showing it, tangent and chord
  slopes, centre-of-mass velocity, growth, verdict);
* ``wave_speeds.csv`` / ``wave_speeds.md``: one row per run (its dominant wave);
* ``flux_density.csv``: the pooled density groups with fit, band and slope;
* :func:`summary`: the columns a sweep's ``results.csv`` takes from a single run.
"""

from __future__ import annotations

import csv
import io
import math
from typing import Any

import numpy as np

from granwaves.analysis.flux import FluxDensityCurve
from granwaves.analysis.wave_methods import column_methods, method_columns


def fmt(v: Any, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def pm(v: float | None, e: float | None, digits: int = 3) -> str:
    """``v ± e`` (``n/a`` without a value)."""
    if v is None or not np.isfinite(v):
        return "n/a"
    return f"{v:.{digits}g}" + (f" ± {e:.2g}" if e is not None and np.isfinite(e) else "")


def branch_rows(analysis) -> list[dict[str, Any]]:
    """One row per branch, most runs first."""
    rows = []
    for b in analysis.branches:
        rows.append(
            {
                "direction": b.direction,
                "speed": b.speed.mean,
                "speed_err": b.speed.err,
                "n_runs": b.n_runs,
                "n_runs_total": b.n_runs_total,
                "chi2_dof": b.speed.chi2_dof,
                "tangent": b.vs_tangent.reference,
                "tangent_err": b.vs_tangent.reference_err,
                "tangent_z": b.vs_tangent.z,
                "chord": b.vs_chord.reference,
                "chord_err": b.vs_chord.reference_err,
                "chord_z": b.vs_chord.z,
                "v_cm": b.vs_flow.reference,
                "v_cm_err": b.vs_flow.reference_err,
                "v_cm_z": b.vs_flow.z,
                "growth_rate": b.growth.mean,
                "growth_rate_err": b.growth.err,
                "weak_only": b.weak_only,
                "verdict": b.verdict,
            }
        )
    return rows


def branch_markdown(analysis) -> str:
    lines = [
        "| direction | speed (cm/s) | runs | chi2/dof | tangent dj/dn | chord Δj/Δn | v_cm "
        "| growth (1/s) | verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for b in analysis.branches:
        weak = " (weak)" if b.weak_only else ""
        lines.append(
            f"| {b.direction}{weak} | {pm(b.speed.mean, b.speed.err)} "
            f"| {b.n_runs}/{b.n_runs_total} | {fmt(b.speed.chi2_dof, 3)} "
            f"| {pm(b.vs_tangent.reference, b.vs_tangent.reference_err)} "
            f"| {pm(b.vs_chord.reference, b.vs_chord.reference_err)} "
            f"| {pm(b.vs_flow.reference, b.vs_flow.reference_err)} "
            f"| {pm(b.growth.mean, b.growth.err)} | {b.verdict} |"
        )
    return "\n".join(lines) + "\n"


def run_rows(analysis) -> list[dict[str, Any]]:
    """One row per run (its dominant wave), by N."""
    rows = []
    for r in sorted(analysis.runs, key=lambda r: (r.N or 0, r.label)):
        d = r.dominant
        vs = r.speed_vs_slope()
        rows.append(
            {
                "run": r.label,
                "N": r.N,
                "mean_density": r.mean_density,
                "valid": r.valid,
                "regime": r.regime.get("regime"),
                "wave_speed": d.speed if d else None,
                "wave_speed_err": d.speed_err if d else None,
                "method": d.method if d else None,
                **method_columns(d.method_speeds if d else None),
                "methods_agree": d.methods_agree if d else None,
                "n_waves": len([t for t in r.tests if not t.weak]),
                "flux_slope": r.flux_slope,
                "flux_slope_err": r.flux_slope_err,
                "flux_slope_pooled": r.flux_slope_pooled
                if r.flux_slope_pooled is not None
                else r.flux_slope,
                "flux_slope_pooled_err": r.flux_slope_pooled_err
                if r.flux_slope_pooled is not None
                else r.flux_slope_err,
                "speed_slope_z": vs.z,
                "speed_slope_agree": vs.agree,
                "verdict": d.verdict if d else None,
                "status": r.wave_status,
            }
        )
    return rows


def to_csv(rows: list[dict[str, Any]]) -> str:
    """Rows as CSV (empty cells for missing values)."""
    if not rows:
        return ""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: fmt(v, 6) if isinstance(v, float) else v for k, v in row.items()})
    return buf.getvalue()


def run_markdown(rows: list[dict[str, Any]]) -> str:
    """The per-run table as Markdown, laid out like the paper's Table table:vdense."""
    each = column_methods()
    lines = [
        "| N | ⟨n_i⟩ | wave speed (cm/s) "
        + "".join(f"| {m.table_label} (cm/s) " for m in each)
        + "| dj/dn at ⟨n_i⟩, own run (cm/s) | dj/dn, pooled (cm/s) | agree | verdict |",
        "|---|---|---" + "|---" * len(each) + "|---|---|---|---|",
    ]
    for r in rows:
        agree = {True: "yes", False: "no", None: "–"}[r["speed_slope_agree"]]
        n = r["N"]
        lines.append(
            f"| {int(n) if n is not None and float(n).is_integer() else fmt(n)} "
            f"| {fmt(r['mean_density'], 3)} "
            f"| {pm(r['wave_speed'], r['wave_speed_err'])} "
            + "".join(f"| {pm(*(r[c] for c in m.columns()))} " for m in each)
            + f"| {pm(r['flux_slope'], r['flux_slope_err'])} "
            f"| {pm(r['flux_slope_pooled'], r['flux_slope_pooled_err'])} "
            f"| {agree} | {r['verdict'] or '–'} |"
        )
    return "\n".join(lines) + "\n"


def flux_csv(curve: FluxDensityCurve | None, options_id: str | None = None) -> str:
    """``flux_density.csv``: the pooled groups with their errors, the fit, band, slope, and
    the id of the analysis options that made them (analysis.json, ``analysis_options``)."""
    header = "n,j,j_err,count,fit_j,fit_lo,fit_hi,slope,slope_lo,slope_hi,analysis_options\n"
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
        lines.append(",".join([*(fmt(float(v), 7) for v in row), options_id or ""]))
    return "\n".join(lines) + "\n"


def summary(analysis) -> dict[str, Any]:
    """Flat scalars of a single-run analysis: the sweep table's columns (``results.csv``)."""
    if len(analysis.runs) != 1:
        return {}
    r = analysis.runs[0]
    d = r.dominant
    vs = r.speed_vs_slope()
    out: dict[str, Any] = {
        "valid": r.valid,
        "invalid_reason": r.validity.invalid_reason,
        "impact_speed": r.validity.impact_speed,
        "overlap_over_diameter": r.validity.overlap_over_diameter,
        "regime": r.regime.get("regime"),
        "acceleration": r.regime.get("acceleration"),
        "acceleration_over_g": r.regime.get("acceleration_over_g"),
        "acceleration_over_g_err": r.regime.get("acceleration_over_g_err"),
        "wave_speed": d.speed if d else None,
        "wave_speed_err": d.speed_err if d else None,
        "wave_method": d.method if d else None,
        "wave_status": r.wave_status,
        "wave_status_reason": r.wave_status_reason,
        "mean_density": r.mean_density,
        "mean_vy_err": r.mean_flow.err,
        "tau_density_samples": r.tau_density,
        "flux_slope": r.flux_slope,
        "flux_slope_err": r.flux_slope_err,
        "correlation": d.correlation if d else None,
        "correlation_err": d.correlation_err if d else None,
        "contrast_growth_rate": d.growth_rate if d else None,
        "contrast_growth_rate_err": d.growth_rate_err if d else None,
        "verdict": d.verdict if d else None,
        **method_columns(d.method_speeds if d else None),
        "methods_agree": d.methods_agree if d else None,
        "n_waves": len([t for t in r.tests if not t.weak]),
        "speed_slope_z": vs.z,
        "speed_slope_agree": vs.agree,
        "stagnant_spacing": (r.stagnant_zones or {}).get("spacing"),
        "density_contrast": r.density_contrast,
    }
    for direction in ("up", "down"):  # the strongest wave each way: the branch columns
        t = next((t for t in r.tests if t.direction == direction and not t.weak), None)
        out[f"{direction}_speed"] = t.speed if t else None
        out[f"{direction}_speed_err"] = t.speed_err if t else None
        out[f"{direction}_verdict"] = t.verdict if t else None
    return out
