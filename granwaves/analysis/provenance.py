"""Provenance of an analysis: the options that made it, recorded with every output.

``analysis.json`` carries ``analysis_options`` (``{"id", "options"}``) and its
``summary`` (so every ``results.csv`` row) the ``analysis_options`` id: a short hash of
the options, identical for identical options. ``sweep --collect`` re-analyses the runs
whose id differs from the sweep's, so one table never mixes two sets of options.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from typing import Any

from granwaves.analysis.options import AnalysisOptions

#: the summary column (and ``analysis.json`` key) naming the options
OPTIONS_KEY = "analysis_options"


def _plain(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)  # "inf": JSON has no infinity, and the id must stay stable
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def options_record(opts) -> dict[str, Any]:
    """``{"id": 12 hex digits, "options": the AnalysisOptions as plain JSON}``."""
    plain = _plain(dataclasses.asdict(opts))
    canonical = json.dumps(plain, sort_keys=True, separators=(",", ":"))
    return {"id": hashlib.sha256(canonical.encode()).hexdigest()[:12], "options": plain}


def default_options_id() -> str:
    """The id of the default options (``granwaves analyze`` without flags, the sweep's)."""
    return options_record(AnalysisOptions())["id"]


def recorded_options_id(analysis_json: dict | None) -> str | None:
    """The options id an ``analysis.json`` records (None: written before it did)."""
    if not analysis_json:
        return None
    record = analysis_json.get(OPTIONS_KEY)
    return record.get("id") if isinstance(record, dict) else None
