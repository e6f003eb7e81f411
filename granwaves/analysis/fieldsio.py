"""Run directories for the analysis: fields (``granwaves.fields``), spec and manifest.

Every problem with a file is an :class:`~granwaves.errors.InputError` that names the
file and the key or shape at fault, so the command line exits 2 without a traceback.
The :class:`~granwaves.fields.Fields` container itself lives in :mod:`granwaves.fields`
(import it from there).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from granwaves.errors import InputError
from granwaves.fields import Fields, load_fields
from granwaves.integrity import Integrity, require_intact
from granwaves.rundir import DUMP_FILE, FIELDS_FILE, read_manifest, read_spec


@dataclass(frozen=True)
class Run:
    """A run directory: its fields, the resolved spec and the manifest (if present)."""

    path: Path
    fields: Fields
    spec: dict[str, Any] | None
    manifest: dict[str, Any] | None
    fields_origin: str  # "fields.npz" or "dump.lammpstrj"
    integrity: Integrity | None = None  # the manifest's hashes against the files

    @property
    def particle_count(self) -> float:
        """N from the spec, else the mean total count in the bins."""
        try:
            return float(self.spec["particles"]["count"])  # type: ignore[index]
        except (TypeError, KeyError):
            return float(np.mean(self.fields.count.sum(axis=1)))

    @property
    def name(self) -> str:
        return self.path.name


def load_run(run_dir: str | Path, accept_modified: bool = False) -> Run:
    """Load a run directory: ``fields.npz``, or else fields binned from ``dump.lammpstrj``.

    Files that differ from the hashes the manifest recorded are refused (InputError
    naming each) unless ``accept_modified`` (:func:`granwaves.integrity.require_intact`).
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError(f"run directory {run_dir} does not exist or is not a directory")
    manifest = read_manifest(run_dir, strict=True)
    if manifest is not None and manifest.get("status") not in (None, "ok"):
        raise InputError(
            f"{run_dir}/manifest.json: run status is {manifest.get('status')!r}, not 'ok'; "
            "nothing to analyze"
        )
    integrity = require_intact(run_dir, manifest, accept_modified)
    spec = read_spec(run_dir)
    fields_path = run_dir / FIELDS_FILE
    dump_path = run_dir / DUMP_FILE
    if fields_path.exists():
        return Run(run_dir, load_fields(fields_path), spec, manifest, FIELDS_FILE, integrity)
    if dump_path.exists():
        if spec is None:
            raise InputError(
                f"{run_dir}: no fields.npz, and binning dump.lammpstrj needs spec.toml "
                "(bin height, geometry, dt), which is missing"
            )
        # imported here, for the runs that have no fields.npz: MDAnalysis adds 0.6 s
        from granwaves.dumpbins import fields_from_dump

        fields = fields_from_dump(dump_path, spec)
        return Run(run_dir, fields, spec, manifest, DUMP_FILE, integrity)
    raise InputError(f"{run_dir}: neither fields.npz nor dump.lammpstrj found; nothing to analyze")
