"""``results.csv``: one row per planned run, written with the standard library (the
sweep command imports no pandas); :func:`build_table` / :func:`write_table` give the
same rows as a pandas DataFrame (the API, the report)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

from granwaves.rundir import atomic_write_text
from granwaves.sweep.plan import Point
from granwaves.sweep.results import (
    BASE_COLUMNS,
    RESULTS_FILE,
    add_regime_fractions,
    lookup,
    summarize_run,
)


def point_row(sweep_dir: Path, keys: list[str], p: Point) -> dict[str, Any]:
    """The row of one planned run: run_id, swept values, status, results."""
    row: dict[str, Any] = {"run_id": p.run_id}
    row.update({k: p.values.get(k, lookup(p.spec, k)) for k in keys})
    summary = summarize_run(Path(sweep_dir) / "runs" / p.run_id)
    for col in BASE_COLUMNS:
        row[col] = summary.pop(col, None)
    row.update(summary)
    return row


def table_rows(sweep_dir: Path, keys: list[str], points: list[Point]) -> list[dict[str, Any]]:
    """One row per planned run, in plan order: run_id, swept values, status, results."""
    rows = [point_row(sweep_dir, keys, p) for p in points]
    add_regime_fractions(rows, [k for k in keys if k != "particles.seed"])
    return rows


def csv_text(rows: list[dict[str, Any]]) -> str:
    """The rows as CSV, one column for every key any row has (first-seen order)."""
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(row.get(k)) for k in columns})
    return buf.getvalue()


def _cell(value: Any) -> Any:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return value


def write_results(sweep_dir: Path, keys: list[str], points: list[Point]) -> list[dict[str, Any]]:
    """Rebuild and atomically write ``DIR/results.csv``; return its rows."""
    rows = table_rows(sweep_dir, keys, points)
    atomic_write_text(Path(sweep_dir) / RESULTS_FILE, csv_text(rows))
    return rows


def status_counts(rows: list[dict[str, Any]]) -> dict[str, int]:
    """How many runs have each status."""
    counts: dict[str, int] = {}
    for row in rows:
        status = str(row.get("status") or "pending")
        counts[status] = counts.get(status, 0) + 1
    return counts


def build_table(sweep_dir: Path, keys: list[str], points: list[Point]):
    """The rows of :func:`table_rows` as a pandas DataFrame."""
    # lazy: pandas +212 ms at import (bench_imports.py)
    import pandas as pd

    return pd.DataFrame(table_rows(sweep_dir, keys, points))


def write_table(sweep_dir: Path, keys: list[str], points: list[Point]):
    """:func:`write_results`, returning the rows as a pandas DataFrame."""
    # lazy: pandas +212 ms at import (bench_imports.py)
    import pandas as pd

    return pd.DataFrame(write_results(sweep_dir, keys, points))
