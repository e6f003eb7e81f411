"""The chi2 table of a calibration (``calibration.csv``) and its best region (``best.json``).

``calibration.csv`` has one row per parameter point: the parameters' values, the total
``chi2``, ``complete`` (every target evaluated: its scenario point in the sweeps and run;
else ``chi2`` is empty; a point whose runs all failed or were invalid is evaluated, and
its targets score their ``missing_chi2``: a setting that breaks the contact model does
not reproduce the paper), ``in_best_region``,
then per target ``chi2_<name>``, the measured ``<name>`` with ``<name>_err`` and
``<name>_runs`` (runs behind it), ``<name>_status`` ("ok" or why it is missing) and,
for wave targets, the branch's ``<name>_verdict``.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from granwaves.calibrate.chi2 import (
    DEFAULT_LEVEL,
    best_region,
    free_parameters,
    parameter_interval,
    scale_factor,
    target_chi2,
)
from granwaves.calibrate.observables import evaluate_point, observe
from granwaves.calibrate.targets import Target
from granwaves.rundir import atomic_write_json, atomic_write_text, jsonable

CSV_FILE = "calibration.csv"
BEST_FILE = "best.json"
SUMMARY_FILE = "summary.md"


def evaluate(
    targets: list[Target],
    found: dict[str, dict[tuple, list[Path]]],
    params: list[str],
    points: list[tuple],
    evaluator=evaluate_point,
) -> list[dict[str, Any]]:
    """One row per parameter point: measured observables, chi2 per target and total.

    A target whose observable is missing at a point (no branch in its direction, or
    every run failed or invalid) scores the larger of its ``missing_chi2`` and the worst
    chi2 it reaches where it was measured: a setting that shows nothing is never
    preferred to one that measures a poor value.
    """
    cache: dict[tuple, dict] = {}
    rows = []
    for pp in points:
        row: dict[str, Any] = dict(zip(params, pp, strict=True))
        complete, failed = True, 0
        for t in targets:
            if t.name not in found:
                continue
            dirs = found[t.name].get(pp)
            if dirs is None:
                complete = False
                row.update({f"chi2_{t.name}": None, f"{t.name}_status": "not in the sweep"})
                continue
            key = tuple(str(d) for d in dirs)
            if key not in cache:
                cache[key] = evaluator(dirs)
                failed += cache[key].get("n_failed", 0)
            obs = cache[key]
            m = observe(t, obs)
            if obs["n_runs"] == 0 and obs.get("n_pending", 0) == len(dirs):
                complete = False  # nothing has run yet: not evaluated
            row.update(
                {
                    f"chi2_{t.name}": target_chi2(t.value, t.error, m),
                    t.name: m["value"],
                    f"{t.name}_err": m["error"],
                    f"{t.name}_runs": m["n_runs"],
                    f"{t.name}_status": m["status"],
                }
            )
            if "verdict" in m:
                row[f"{t.name}_verdict"] = m["verdict"]
        row["complete"] = complete
        row["n_failed_runs"] = failed
        rows.append(row)
    for t in targets:
        col = f"chi2_{t.name}"
        measured = [r[col] for r in rows if r.get(col) is not None]
        penalty = max([t.missing_chi2, *measured])
        for r in rows:
            if col in r and r[col] is None and r.get(f"{t.name}_status") != "not in the sweep":
                r[col] = penalty
                r["n_missing"] = r.get("n_missing", 0) + 1
    for r in rows:
        r.setdefault("n_missing", 0)
        chi2s = [r[f"chi2_{t.name}"] for t in targets if r.get(f"chi2_{t.name}") is not None]
        r["chi2"] = float(sum(chi2s)) if r["complete"] else math.nan
    return rows


def _numeric(values: list[Any]) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def summarize(
    rows: list[dict[str, Any]], params: list[str], targets: list[Target], level: float
) -> dict[str, Any]:
    """The best region, per-parameter intervals and the targets at the best point."""
    chi2 = np.array([r["chi2"] for r in rows], dtype=float)
    values = {k: np.array([r[k] for r in rows], dtype=object) for k in params}
    free = free_parameters(values)
    region = best_region(chi2, len(free), level)
    for i, r in enumerate(rows):
        r["in_best_region"] = i in region["members"]
    intervals: dict[str, Any] = {}
    for k in free:
        vals = values[k].tolist()
        if _numeric(vals):
            intervals[k] = parameter_interval(np.array(vals, dtype=float), chi2, level)
        else:  # a categorical parameter (e.g. a mass convention): the values in the region
            inside = sorted({str(vals[i]) for i in region["members"]})
            best = vals[region["best"]] if region["best"] is not None else None
            intervals[k] = {"best": best, "in_region": inside, "categorical": True}
    out: dict[str, Any] = {
        "parameters": params,
        "free_parameters": free,
        "level": level,
        "region": {
            **{k: v for k, v in region.items() if k != "members"},
            "points": [{k: rows[i][k] for k in params} for i in region["members"]],
        },
        "intervals": intervals,
    }
    if region["best"] is not None:
        best = rows[region["best"]]
        n_used = sum(1 for t in targets if f"chi2_{t.name}" in best)
        dof = n_used - len(free)

        out["best"] = {k: best[k] for k in params}
        out["goodness"] = {
            "chi2_min": best["chi2"],
            "n_targets": n_used,
            "dof": dof,
            "p_value": float(stats.chi2.sf(best["chi2"], dof)) if dof > 0 else None,
        }
        s2 = scale_factor(best["chi2"], dof)
        out["goodness"]["scale_factor_squared"] = s2
        if s2 > 1.0:
            out["intervals_scaled"] = {
                k: parameter_interval(np.array(values[k].tolist(), dtype=float), chi2, level, s2)
                for k in free
                if _numeric(values[k].tolist())
            }
        out["targets_at_best"] = [
            {
                "name": t.name,
                "observable": t.observable,
                "source": t.source,
                "target": t.value,
                "target_err": t.error,
                "measured": best.get(t.name),
                "measured_err": best.get(f"{t.name}_err"),
                "runs": best.get(f"{t.name}_runs"),
                "status": best.get(f"{t.name}_status"),
                "verdict": best.get(f"{t.name}_verdict"),
                "chi2": best.get(f"chi2_{t.name}"),
                "closest": closest(rows, t, params),
            }
            for t in targets
            if f"chi2_{t.name}" in best
        ]
    return out


def closest(rows: list[dict[str, Any]], t: Target, params: list[str]) -> dict[str, Any] | None:
    """The parameter point whose measured value comes closest to this target's."""
    cands = [r for r in rows if r.get(f"{t.name}_status") == "ok"]
    if not cands:
        return None
    r = min(cands, key=lambda r: abs(r[t.name] - t.value))
    return {
        "measured": r[t.name],
        "measured_err": r[f"{t.name}_err"],
        "chi2": r[f"chi2_{t.name}"],
        "at": {k: r[k] for k in params},
    }


def write_outputs(out: Path, rows: list[dict[str, Any]], summary: dict[str, Any]) -> None:
    """``calibration.csv`` (rows in parameter order), ``best.json`` and ``summary.md``."""
    # lazy: pandas +241 ms at import (bench_imports.py)
    import pandas as pd

    buf = io.StringIO()
    pd.DataFrame(rows).to_csv(buf, index=False)
    atomic_write_text(out / CSV_FILE, buf.getvalue())
    atomic_write_json(out / BEST_FILE, summary)
    # lazy: granwaves.calibrate.markdown +1.2 ms at import (bench_imports.py)
    from granwaves.calibrate.markdown import summary_markdown

    atomic_write_text(out / SUMMARY_FILE, summary_markdown(jsonable(summary)))


def run_fit(
    targets: list[Target],
    found: dict[str, dict[tuple, list[Path]]],
    params: list[str],
    points: list[tuple],
    level: float = DEFAULT_LEVEL,
    evaluator=evaluate_point,
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The table rows and the summary (``evaluator``: run directories -> observables)."""
    rows = evaluate(targets, found, params, points, evaluator)
    return rows, summarize(rows, params, targets, level)
