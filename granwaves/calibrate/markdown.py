"""``summary.md`` of a calibration: the best point, the parameter intervals, and each
target against the value measured at the best point and the closest value reached."""

from __future__ import annotations

import math
from typing import Any


def _v(x: Any, err: Any = None) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    s = f"{x:.3g}"
    if err is not None and isinstance(err, (int, float)) and math.isfinite(err):
        s += f" ± {err:.2g}"
    return s


def point_text(point: dict[str, Any] | None, empty: str = "–") -> str:
    """``density = 0.3, init_velocity_sd = 10`` for a parameter point."""
    if not point:
        return empty
    return ", ".join(
        f"{k.split('.', 1)[1]} = {v:g}" if isinstance(v, float) else f"{k.split('.', 1)[1]} = {v}"
        for k, v in point.items()
    )


def _interval(iv: dict[str, Any]) -> str:
    if iv.get("categorical"):
        return f"{iv['best']} (in the region: {', '.join(iv['in_region'])})"
    if iv.get("low") is None:
        return _v(iv.get("best"))
    lo = ("≤ " if iv["low_open"] else "") + f"{iv['low']:.4g}"
    hi = ("≥ " if iv["high_open"] else "") + f"{iv['high']:.4g}"
    return f"{iv['best']:.4g} [{lo}, {hi}]"


def summary_markdown(summary: dict[str, Any]) -> str:
    """The calibration's result as Markdown (written as ``summary.md``)."""
    lines = ["# Calibration", ""]
    if summary.get("quick"):
        lines += ["*`--quick`: one seed, 1/10 of the steps, ≤ 3 values per parameter.*", ""]
    lines += ["Sweeps: " + ", ".join(f"`{s}`" for s in summary.get("sweeps", [])), ""]
    if summary.get("best") is None:
        return "\n".join(lines + ["No parameter point has every target evaluated.", ""])
    g = summary["goodness"]
    region = summary["region"]
    lines += [
        f"Best point: {point_text(summary['best'])}; chi2 = {g['chi2_min']:.4g} for "
        f"{g['n_targets']} targets ({g['dof']} degrees of freedom"
        + (f", p = {g['p_value']:.2g}" if g.get("p_value") is not None else "")
        + f"). Best region ({summary['level']:.0%}, delta-chi2 = {region['delta']:.3g}): "
        f"{len(region['points'])} point(s).",
        "",
        "| parameter | best [interval] | scaled by chi2/dof |",
        "|---|---|---|",
    ]
    scaled = summary.get("intervals_scaled", {})
    for k, iv in summary["intervals"].items():
        sc = _interval(scaled[k]) if k in scaled else "–"
        lines.append(f"| `{k}` | {_interval(iv)} | {sc} |")
    lines += [
        "",
        "| target | source | paper | at the best point | chi2 | closest reached | at |",
        "|---|---|---|---|---|---|---|",
    ]
    for t in summary.get("targets_at_best", []):
        c = t.get("closest") or {}
        got = _v(t["measured"], t["measured_err"]) if t["status"] == "ok" else t["status"]
        if t.get("verdict"):
            got += f" ({t['verdict']})"
        lines.append(
            f"| {t['name']} | {t['source']} | {_v(t['target'], t['target_err'])} | {got} "
            f"| {_v(t['chi2'])} | {_v(c.get('measured'), c.get('measured_err'))} "
            f"| {point_text(c.get('at'))} |"
        )
    if summary.get("skipped_targets"):
        lines += [
            "",
            "Skipped (point in none of the sweeps): " + ", ".join(summary["skipped_targets"]) + ".",
        ]
    return "\n".join(lines) + "\n"
