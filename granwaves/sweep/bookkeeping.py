"""Incremental sweep bookkeeping: each run's row is built once, the table written cheaply.

Rebuilding ``results.csv`` from every run directory after each point (reading every
finished run's manifest, ``analysis.json`` and ``fields.npz`` again) costs a time that
grows with the number of finished runs, so a sweep's bookkeeping grew with the square of
its size (about 2 s a point by point 420 of 10 000 short runs). :class:`ResultsTable`
instead holds the rows: a point's row is built once, from its own small JSON files, when
the point finishes (:meth:`ResultsTable.update`; the run's ``mean_vy`` is in its
manifest, so no ``fields.npz`` is read). The table is written (atomically, in plan order,
with every point's regime fractions) at most once every :data:`MIN_INTERVAL_S` seconds
or :data:`INTERVAL_FACTOR` times the last write's duration, whichever is longer, and
always at the end and on an interrupt; a killed sweep loses nothing, because a resume
rebuilds the table from the run directories. ``benchmarks/bench_bookkeeping.py``
measures it on a 10 000-point sweep.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from granwaves.rundir import atomic_write_text
from granwaves.sweep.plan import Point
from granwaves.sweep.results import RESULTS_FILE, add_regime_fractions
from granwaves.sweep.table import csv_text, point_row

#: shortest time between two writes of results.csv during a sweep (s)
MIN_INTERVAL_S = 2.0
#: ... and at least this many times the last write's duration (writing <= 1 % of the time)
INTERVAL_FACTOR = 100.0


class ResultsTable:
    """The rows of a sweep's ``results.csv``, kept in memory and updated point by point."""

    def __init__(self, sweep_dir: Path, keys: list[str], points: list[Point]) -> None:
        self.sweep_dir, self.keys, self.points = Path(sweep_dir), keys, points
        self._by_id = {p.run_id: p for p in points}
        self._point_keys = [k for k in keys if k != "particles.seed"]
        self._next_write = 0.0
        self.write_s = 0.0  # time spent writing the table (the benchmark reads these)
        self.update_s = 0.0  # time spent building rows
        self.writes = 0
        self._rows = {p.run_id: point_row(self.sweep_dir, keys, p) for p in points}

    def update(self, run_id: str) -> None:
        """Rebuild the row of the point ``run_id`` (it finished, failed or was refused)."""
        t0 = time.perf_counter()
        if run_id in self._by_id:
            self._rows[run_id] = point_row(self.sweep_dir, self.keys, self._by_id[run_id])
        self.update_s += time.perf_counter() - t0

    def refresh_unfinished(self) -> None:
        """Rebuild the rows not yet ``ok`` or ``failed`` (after an interrupt, at the end:
        points stopped, or run by another process, without a row update here)."""
        for run_id, row in self._rows.items():
            if row.get("status") not in ("ok", "failed"):
                self.update(run_id)

    def rows(self) -> list[dict[str, Any]]:
        """The rows in plan order, with each point's regime fractions."""
        rows = [dict(self._rows[p.run_id]) for p in self.points]
        add_regime_fractions(rows, self._point_keys)
        return rows

    def write(self, force: bool = True) -> list[dict[str, Any]] | None:
        """Write results.csv (unless ``force`` is false and the last write was recent)."""
        if not force and time.monotonic() < self._next_write:
            return None
        t0 = time.perf_counter()
        rows = self.rows()
        atomic_write_text(self.sweep_dir / RESULTS_FILE, csv_text(rows))
        spent = time.perf_counter() - t0
        self.write_s += spent
        self.writes += 1
        self._next_write = time.monotonic() + max(MIN_INTERVAL_S, INTERVAL_FACTOR * spent)
        return rows
