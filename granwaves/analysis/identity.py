"""Which runs are one run: pooling by identity, not by the name they were given.

A between-run error (:func:`granwaves.stats.mean_over_runs`) is the scatter of
*independent* seeds. A run listed twice, reached through a symbolic link, or copied
with ``cp -r`` is one run, and counting it twice shrinks the error and inflates
"n runs" (three seeds listed twice turn ±2.9 into ±1.8). So before anything is pooled:

* two entries with the same resolved real path, or with the same content (hash of the
  resolved scenario + hash of the fields file), are one run: the first is kept and a
  notice names the others;
* two different runs of the same scenario *and seed* are replicas of one random stream
  (e.g. the same seed rerun on another engine or rank count), not independent seeds:
  they are kept, flagged in ``replica_groups``, and a notice says so.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field

import numpy as np

from granwaves.analysis.fieldsio import Run
from granwaves.integrity import HASHES_KEY, file_digest
from granwaves.scenario import spec_hash


def _spec_hash(run: Run) -> str | None:

    if run.spec is not None:
        return spec_hash(run.spec)
    return (run.manifest or {}).get("spec_hash")


def _fields_hash(run: Run) -> str:
    """The fields source's sha256: the manifest's when the check found it intact."""
    recorded = ((run.manifest or {}).get(HASHES_KEY) or {}).get(run.fields_origin)
    if recorded and run.integrity is not None and run.integrity.intact:
        return recorded
    path = run.path / run.fields_origin
    if path.is_file():
        return file_digest(path)
    return _array_digest(run)  # fields held in memory only (the API, synthetic runs)


def _array_digest(run: Run) -> str:
    """sha256 of the fields' arrays, for runs that have no fields file on disk."""
    h = hashlib.sha256()
    f = run.fields
    for a in (f.time, f.edges, f.count, f.vy, f.area):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.hexdigest()


def _seed(run: Run):
    scenario = run.model
    return None if scenario is None else scenario.particles.seed


@dataclass
class Distinct:
    """The runs kept (one per identity), the entries dropped, replica groups, notices."""

    runs: list[Run]
    duplicates: dict[str, str] = field(default_factory=dict)  # dropped path -> kept path
    replica_groups: list[list[str]] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)


def distinct_runs(runs: list[Run]) -> Distinct:
    """Keep one entry per run (real path, else content); flag same-seed replicas."""
    kept: list[Run] = []
    by_path: dict[str, Run] = {}
    by_content: dict[tuple, Run] = {}
    out = Distinct(kept)
    for run in runs:
        real = os.path.realpath(run.path)
        content = (_spec_hash(run), _fields_hash(run))
        same = by_path.get(real) or by_content.get(content)
        if same is not None:
            how = "the same directory as" if real in by_path else "a copy of"
            out.duplicates[str(run.path)] = str(same.path)
            out.notices.append(
                f"{run.path} is {how} {same.path} (same "
                + ("real path" if real in by_path else "scenario and fields")
                + "): counted once"
            )
            continue
        by_path[real] = by_content[content] = run
        kept.append(run)
    streams: dict[tuple, list[Run]] = {}
    for run in kept:
        seed, spec = _seed(run), _spec_hash(run)
        if seed is not None and spec is not None:
            streams.setdefault((spec, seed), []).append(run)
    for (_, seed), group in streams.items():
        if len(group) > 1:
            names = [str(r.path) for r in group]
            out.replica_groups.append(names)
            out.notices.append(
                f"{', '.join(names)} are runs of one scenario with the same seed {seed}: "
                "replicas of one random stream, not independent seeds; their scatter is "
                "not the seed-to-seed error"
            )
    return out
