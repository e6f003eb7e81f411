"""``sweep --collect`` (and :func:`granwaves.collect_sweep`): what each run left, checked.

For every planned point (:func:`collect_point`):

* no manifest, but a plain-``lmp`` bundle run's log and bins: the run is finalized into
  ``fields.npz`` and a manifest marked ``collected`` (:mod:`granwaves.bundle`);
* a manifest that cannot be read, or an ``ok`` run whose files differ from the hashes
  it recorded (:mod:`granwaves.integrity`): collect never rewrites a manifest it did not
  write. The damaged manifest is kept aside as ``manifest.damaged.json``, and a
  ``failed`` manifest records what collect saw (a sweep resume then reruns the point);
* a finished run whose ``analysis.json`` is missing, or was made with other analysis
  options than the sweep's (:mod:`granwaves.analysis.provenance`), is analysed again
  with the sweep's options, so the table never mixes two sets.
"""

from __future__ import annotations

import os
from pathlib import Path

from granwaves.analysis.pipeline import analyze_directory
from granwaves.analysis.provenance import default_options_id, recorded_options_id
from granwaves.errors import InputError
from granwaves.integrity import check_run
from granwaves.rundir import MANIFEST_FILE, atomic_write_json, read_json_object
from granwaves.scenario import spec_hash
from granwaves.sweep.bundles import finalize_bundle_run
from granwaves.sweep.plan import Point

#: where a damaged manifest is kept
DAMAGED_MANIFEST = "manifest.damaged.json"


def keep_aside(run_dir: Path, point: Point, saw: dict) -> None:
    """Move the damaged manifest to :data:`DAMAGED_MANIFEST`; record ``saw`` in a
    ``failed`` manifest of this point (the original is never rewritten)."""

    os.replace(run_dir / MANIFEST_FILE, run_dir / DAMAGED_MANIFEST)
    atomic_write_json(
        run_dir / MANIFEST_FILE,
        {
            "status": "failed",
            "spec_hash": spec_hash(point.spec),
            "seed": point.scenario.particles.seed,
            "error": "damaged run found by --collect (" + "; ".join(saw["problems"]) + "); "
            f"its manifest is kept as {DAMAGED_MANIFEST}; a sweep resume reruns the point",
            "collect_saw": saw,
        },
    )


def write_run_analysis(run_dir: Path) -> None:
    """Write the run's ``analysis.json`` and tables (no figures) with the sweep's options,
    when it can say something (:func:`granwaves.analysis.pipeline.analyze_directory`)."""
    try:
        analyze_directory(run_dir, figures=False)
    except InputError:
        pass  # e.g. a run too short for a wave speed: the columns stay empty


def ensure_analysis(run_dir: Path) -> bool:
    """Analyse a finished run again when its analysis.json is missing or was made with
    other options than the sweep's; True when it did."""
    recorded = recorded_options_id(read_json_object(run_dir / "analysis.json")[0])
    if recorded == default_options_id():
        return False
    write_run_analysis(run_dir)
    return True


def collect_point(run_dir: Path, point: Point) -> str:
    """Collect one point; returns what was done ("finalized", "kept aside", "analysed",
    "as found")."""

    manifest, problem = read_json_object(run_dir / MANIFEST_FILE)
    if manifest is None and problem == "missing":
        if run_dir.is_dir() and finalize_bundle_run(run_dir, point.spec):
            write_run_analysis(run_dir)
            return "finalized"
        return "as found"
    if manifest is None:
        keep_aside(run_dir, point, {"problems": [f"manifest.json {problem}"]})
        return "kept aside"
    if manifest.get("status") != "ok":
        if "collected" in manifest and finalize_bundle_run(run_dir, point.spec):
            write_run_analysis(run_dir)  # collect's own manifest of a run that went on since
            return "finalized"
        return "as found"
    found = check_run(run_dir, manifest)
    problems = list(found.modified)
    if manifest.get("spec_hash") != spec_hash(point.spec):
        problems.append("manifest.json: spec_hash is not this point's scenario")
    if problems:
        keep_aside(run_dir, point, {"problems": problems, "integrity": found.to_json()})
        return "kept aside"
    return "analysed" if ensure_analysis(run_dir) else "as found"


def collect_points(sweep_dir: Path, points: list[Point]) -> dict[str, list[str]]:
    """:func:`collect_point` for every point; the run ids by what was done."""
    done: dict[str, list[str]] = {}
    for p in points:
        what = collect_point(Path(sweep_dir) / "runs" / p.run_id, p)
        done.setdefault(what, []).append(p.run_id)
    return done
