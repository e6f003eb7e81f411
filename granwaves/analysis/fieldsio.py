"""Run directories read: :class:`Run` (manifest, spec, fields, trajectory, pictures).

Every problem with a file is an :class:`~granwaves.errors.InputError` that names the
file and the key or shape at fault, so the command line exits 2 without a traceback.
The :class:`~granwaves.fields.Fields` container itself lives in :mod:`granwaves.fields`
(import it from there).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from granwaves.errors import InputError, RunFailed
from granwaves.fields import Fields, load_fields
from granwaves.integrity import Integrity, require_intact
from granwaves.model import ScenarioModel
from granwaves.plot import DEFAULT_V_LIMIT
from granwaves.plot_axes import draw_density, draw_velocity, new_axes
from granwaves.rundir import DUMP_FILE, FIELDS_FILE, read_manifest, read_spec

#: a value not read from the run directory yet (read on first use)
_UNREAD: Any = object()


class Run:
    """A run directory, the one Run type of the analysis and the API (``gw.run``,
    ``gw.open_run`` return it; ``granwaves.api.Run`` adds ``scenario`` and ``analyze``).

    Its manifest, resolved spec and fields are read on first use, unless given (as
    :func:`load_run` does, having checked them): ``fields`` from ``fields.npz``, else
    binned from ``dump.lammpstrj``; ``fields_origin`` says which, ``integrity`` how the
    files compare with the hashes the manifest recorded. A run is path-like
    (``os.fspath(run)``), so every function taking a run directory takes a Run.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        fields: Fields | None = None,
        spec: dict[str, Any] | None = _UNREAD,
        manifest: dict[str, Any] | None = _UNREAD,
        fields_origin: str | None = None,  # "fields.npz" or "dump.lammpstrj"
        integrity: Integrity | None = None,  # the manifest's hashes against the files
    ) -> None:
        self.path = Path(path)
        self._fields = fields
        self._spec = spec
        self._manifest = manifest
        self.fields_origin = fields_origin
        self.integrity = integrity

    def __fspath__(self) -> str:
        return os.fspath(self.path)

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r}, status={self.status!r})"

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def manifest(self) -> dict[str, Any] | None:
        """``manifest.json`` (status, engine, versions, seed, timings, LAMMPS
        coefficients), None without one; read afresh unless given."""
        if self._manifest is _UNREAD:
            return read_manifest(self.path, strict=True)
        return self._manifest

    @property
    def status(self) -> str:
        """``ok``, ``failed`` or ``running`` (the manifest's), or ``unknown`` without one."""
        return str((self.manifest or {}).get("status", "unknown"))

    @property
    def spec(self) -> dict[str, Any] | None:
        """The resolved scenario (``spec.toml``), None without one."""
        if self._spec is _UNREAD:
            self._spec = read_spec(self.path)
        return self._spec

    @property
    def fields(self) -> Fields:
        """The space-time fields (:class:`granwaves.fields.Fields`: ``time``, ``edges``,
        ``count``, ``vy``, ``density``, ``wall_fy``, ...), read once: a failed run raises
        RunFailed, an unfinished or modified one InputError."""
        if self._fields is None:
            self._require_finished()
            loaded = load_run(self.path)
            self._fields, self.fields_origin = loaded.fields, loaded.fields_origin
            self.integrity = loaded.integrity
        return self._fields

    @property
    def model(self) -> ScenarioModel | None:
        """The typed model of ``spec.toml`` (None without one); ``granwaves.api.Run``
        adds ``scenario``, the spec with its API."""
        return None if self.spec is None else ScenarioModel.from_spec(self.spec)

    @property
    def particle_count(self) -> float:
        """N from the spec, else the mean total count in the bins."""
        model = self.model
        if model is not None:
            return float(model.particles.count)
        return float(np.mean(self.fields.count.sum(axis=1)))

    def _require_finished(self) -> None:
        manifest = self.manifest or {}
        if manifest.get("status") == "failed":
            raise RunFailed(f"{self.path}: the run failed: {manifest.get('error', '')}")
        if manifest.get("status") == "running":
            raise InputError(f"{self.path}: the run has not finished (status 'running')")

    def trajectory(self):
        """An MDAnalysis ``Universe`` on ``dump.lammpstrj`` (time in s between samples)."""
        self._require_finished()
        model = self.model
        if model is None:
            raise InputError(f"{self.path}: no spec.toml (the dump's sampling interval)")
        dump = self.path / DUMP_FILE
        if not dump.is_file():
            raise InputError(f"{self.path}: no dump.lammpstrj (run.dump = false?)")
        # imported here: MDAnalysis adds 0.6-0.8 s to importing this module
        # lazy: granwaves.dumpbins +365 ms at import (bench_imports.py)
        from granwaves.dumpbins import open_dump

        return open_dump(dump, dt=model.run.dt * model.run.sample_every)

    def plot_density(self, ax=None, d_lower: float | None = None, d_upper: float | None = None):
        """Space-time density like Fig. ``fig:mdtube`` on ``ax`` (new figure if None)."""
        ax = new_axes(ax)
        draw_density(ax, self.fields, d_lower, d_upper)
        return ax

    def plot_velocity(self, ax=None, v_limit: float | None = None):
        """Space-time v - v_cm like Fig. ``fig:mdtube`` on ``ax`` (new figure if None)."""
        ax = new_axes(ax)
        draw_velocity(ax, self.fields, DEFAULT_V_LIMIT if v_limit is None else v_limit)
        return ax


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
        # lazy: granwaves.dumpbins +365 ms at import (bench_imports.py)
        from granwaves.dumpbins import fields_from_dump

        fields = fields_from_dump(dump_path, ScenarioModel.from_spec(spec))
        return Run(run_dir, fields, spec, manifest, DUMP_FILE, integrity)
    raise InputError(f"{run_dir}: neither fields.npz nor dump.lammpstrj found; nothing to analyze")
