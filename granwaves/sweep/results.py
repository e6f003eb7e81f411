"""One row per run, rebuilt from the run directories (never appended to).

Because ``results.csv`` is always rebuilt from every run's ``manifest.json``
(and ``analysis.json``), a sweep killed at any moment loses no row and counts
none twice: the table is a pure function of what the run directories hold.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from granwaves.fields import Fields
from granwaves.fields_mean import fields_mean_vy
from granwaves.integrity import check_run
from granwaves.rundir import FIELDS_FILE, read_json_object, read_manifest
from granwaves.scenario import spec_hash, value
from granwaves.sweep.plan import Point

RESULTS_FILE = "results.csv"
BASE_COLUMNS = ("status", "wave_speed", "wave_speed_err", "mean_vy", "wall_s", "steps_per_s")


def mean_vy(run_dir: Path, manifest: dict | None = None) -> float | None:
    """Count-weighted mean vertical velocity over the second half of the samples (cm/s):
    the manifest's ``mean_vy`` (recorded at the run's end), else from ``fields.npz``
    (run directories written before it was recorded)."""

    manifest = manifest if manifest is not None else read_manifest(run_dir) or {}
    if "mean_vy" in manifest:
        return manifest["mean_vy"]
    try:
        f = Fields.load(run_dir / FIELDS_FILE)
    except Exception:
        return None
    return fields_mean_vy(f)


def analysis_columns(analysis: dict | None) -> dict[str, Any]:
    """Flat columns from ``analysis.json``: wave speed and whatever scalars it reports."""
    if not analysis:
        return {}
    cols: dict[str, Any] = {}

    def walk(obj: Any, prefix: str) -> None:
        if isinstance(obj, dict):
            for k, v in obj.items():
                walk(v, f"{prefix}{k}.")
        elif isinstance(obj, (int, float, str, bool)) or obj is None:
            cols[prefix[:-1]] = obj

    walk(analysis.get("summary", {}), "")
    return cols


def summarize_run(run_dir: Path) -> dict[str, Any]:
    """The table row of one run directory (without the swept values)."""
    manifest = read_manifest(run_dir)
    if manifest is None:
        return {"status": "pending"}
    row: dict[str, Any] = {
        "status": manifest.get("status", "pending"),
        "wall_s": manifest.get("wall_s"),
        "steps_per_s": manifest.get("steps_per_s"),
    }
    if manifest.get("error"):
        row["error"] = manifest["error"]
    if row["status"] == "ok":
        row["mean_vy"] = mean_vy(run_dir, manifest)
        extra = analysis_columns(read_json_object(run_dir / "analysis.json")[0])
        row.update(extra)
    return row


def is_finished(run_dir: Path, point: Point) -> bool:
    """True when the run directory holds a successful, undamaged run of exactly this
    scenario (the files its manifest vouches for unchanged, :mod:`granwaves.integrity`)."""

    manifest = read_manifest(run_dir)
    return bool(
        manifest
        and manifest.get("status") == "ok"
        and manifest.get("spec_hash") == spec_hash(point.spec)
        and (run_dir / FIELDS_FILE).is_file()
        and not check_run(run_dir, manifest).modified  # a damaged point is run again
    )


#: the regimes counted per point (granwaves.analysis.regimes; failed runs count as invalid)
REGIME_COLUMNS = ("steady waves", "accelerating", "static column", "invalid", "undetermined")


def add_regime_fractions(rows: list[dict[str, Any]], point_keys: list[str]) -> None:
    """Add, to every row, the fraction of its point's seeds in each regime
    (``regime_fraction.<regime>``) and ``seeds`` (runs finished or failed at that point)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        key = json.dumps([row.get(k) for k in point_keys], default=str)
        groups.setdefault(key, []).append(row)
    for members in groups.values():
        done = [r for r in members if r.get("status") in ("ok", "failed")]
        regimes = [
            "invalid" if r.get("status") == "failed" or r.get("valid") is False else r.get("regime")
            for r in done
        ]
        for row in members:
            row["seeds"] = len(done)
            for name in REGIME_COLUMNS:
                count = sum(1 for x in regimes if x == name)
                row[f"regime_fraction.{name}"] = count / len(done) if done else None


def lookup(spec: dict, dotted: str) -> Any:
    """The value of ``section.key`` in a resolved spec."""

    return value(spec, dotted)
