"""Run directories (:class:`RunDir`: the layout, the manifest, the status) and atomic writes.

Every file a run leaves is written to a temporary name in the same directory and
renamed into place, so a killed process never leaves a half-written file that
looks finished (``manifest.json`` last: its ``status`` is the run's verdict). The file
names of a run directory are defined here once (docs/design.md, "The run directory").
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import tempfile
import tomllib
from pathlib import Path
from typing import Any

from granwaves.errors import InputError

#: the files of a run directory
SPEC_FILE = "spec.toml"
DECK_FILE = "deck.lmp"
DATA_FILE = "particles.data"
LOG_FILE = "log.lammps"
BINS_FILE = "bins.chunk"
DUMP_FILE = "dump.lammpstrj"
OUTFLOW_FILE = "outflow.dat"
FIELDS_FILE = "fields.npz"
#: the binned and coarse-grained fields as netCDF, and their picture (granwaves.coarse)
CG_FIELDS_FILE = "fields.nc"
CG_PICTURE_FILE = "fields_cg.png"
MANIFEST_FILE = "manifest.json"

#: manifest statuses: written ``running`` first, then ``ok`` or ``failed``
RUNNING, OK, FAILED = "running", "ok", "failed"


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temp file in the same folder + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically (NaN written as null)."""
    return atomic_write_text(path, json.dumps(jsonable(obj), indent=2, sort_keys=False) + "\n")


def jsonable(obj: Any) -> Any:
    """Plain-JSON copy of ``obj``: numpy scalars/arrays to Python, NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):
        return jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def read_json_object(path: str | os.PathLike) -> tuple[dict[str, Any] | None, str]:
    """(the JSON object in ``path``, "") or (None, why not: "missing", "unreadable (...)"
    or "not a JSON object (...)")."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None, "missing"
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        return None, f"unreadable ({type(exc).__name__}: {exc})"
    if not isinstance(data, dict):
        return None, f"not a JSON object ({type(data).__name__})"
    return data, ""


def read_manifest(run_dir: str | os.PathLike, strict: bool = False) -> dict[str, Any] | None:
    """The ``manifest.json`` of a run directory: the one manifest reader.

    None when there is none; a manifest that cannot be used is None too, or with
    ``strict`` an :class:`~granwaves.errors.InputError` naming the file and the fault.
    """
    path = Path(run_dir) / MANIFEST_FILE
    data, problem = read_json_object(path)
    if data is None and strict and problem != "missing":
        raise InputError(f"{path}: {problem}")
    return data


def read_spec(run_dir: str | os.PathLike) -> dict[str, Any] | None:
    """The resolved scenario ``spec.toml`` of a run directory, or None if absent."""
    path = Path(run_dir) / SPEC_FILE
    if not path.exists():
        return None
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{path}: unreadable spec.toml: {exc}") from None


#: files a run (and its analysis) leaves; a new run into the same directory removes them
#: first, so no picture or result of an older run stays beside a new one
RUN_OUTPUTS = (
    MANIFEST_FILE,
    SPEC_FILE,
    DECK_FILE,
    DATA_FILE,
    LOG_FILE,
    DUMP_FILE,
    BINS_FILE,
    OUTFLOW_FILE,
    FIELDS_FILE,
    "overlaps.dat",  # granwaves.overlaps.OVERLAP_FILE
    "settle.log",  # granwaves.engines.settle.SETTLE_LOG
    "density.png",  # granwaves.plot
    "velocity.png",
    # the analysis of the run (granwaves.analysis.result.write_outputs)
    "analysis.json",
    "flux_density.csv",
    "flux_density.png",
    "branches.csv",
    "branches.md",
    "wave_speeds.csv",
    "wave_speeds.md",
    "waves.png",
    "tracks.png",
    # the coarse-grained fields (granwaves analyze --cg: granwaves.coarse)
    CG_FIELDS_FILE,
    CG_PICTURE_FILE,
)


def claim_run_directory(directory: str | os.PathLike, spec_hash: str, overwrite: bool) -> None:
    """Refuse (InputError) a directory that holds something other than this scenario's run.

    Accepted: a missing or empty directory (hidden files such as ``.lock`` aside), one
    whose ``manifest.json`` is of the same scenario (``spec_hash``: a rerun or a resume),
    or anything when ``overwrite`` is true.
    """
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise InputError(f"output {directory} exists and is not a directory")
    if overwrite or not directory.is_dir():
        return
    visible = [p.name for p in directory.iterdir() if not p.name.startswith(".")]
    if not visible:
        return
    manifest = read_manifest(directory)
    if isinstance(manifest, dict) and manifest.get("spec_hash") == spec_hash:
        return
    what = "another scenario's run" if isinstance(manifest, dict) else f"{len(visible)} files"
    raise InputError(
        f"output {directory} is not empty (it holds {what}); choose another -o, "
        "or pass --overwrite to replace it"
    )


def clear_stale_outputs(directory: str | os.PathLike) -> None:
    """Remove every file of :data:`RUN_OUTPUTS` (and half-written temporaries)."""
    directory = Path(directory)
    for name in RUN_OUTPUTS:
        (directory / name).unlink(missing_ok=True)
    for tmp in directory.glob(".*.tmp*"):  # also fields.nc's .fields.nc.tmp<pid>
        tmp.unlink(missing_ok=True)


def write_failure_marker(path: str | os.PathLike, manifest: dict) -> None:
    """Record a failed run's manifest even on a full disk.

    First atomically; if that cannot be written (no space for a new file), the existing
    ``manifest.json`` is overwritten in place with the short ``{"status": "failed",
    "error": ...}``, which fits in the blocks the ``running`` manifest already holds.
    """
    try:
        atomic_write_json(path, manifest)
        return
    except OSError:
        pass
    short = {"status": "failed", "error": manifest.get("error", "failed")}
    short.update({k: manifest[k] for k in ("engine", "spec_hash") if k in manifest})
    data = (json.dumps(short) + "\n").encode()
    with open(path, "r+b" if os.path.exists(path) else "wb") as fh:
        fh.write(data)
        fh.truncate()
        fh.flush()
        os.fsync(fh.fileno())


#: the lock file a running point (or ``granwaves run``) holds in its directory
LOCK_FILE = ".lock"


@contextlib.contextmanager
def run_lock(run_dir: Path):
    """Exclusive, non-blocking lock on a run directory; yields False if another holds it."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    with open(run_dir / LOCK_FILE, "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


class RunDir:
    """One run directory being written (the runner's): every file's path, the manifest
    and its status transitions. A run directory read is
    :class:`granwaves.analysis.fieldsio.Run`.

    ``start(manifest)`` writes the manifest with status ``running``; ``finish(**facts)``
    (status ``ok``) or ``fail(reason, **facts)`` (status ``failed``, ``error`` = reason)
    update it; the manifest is always written atomically. Reading: :meth:`read_manifest`,
    :attr:`status`, and ``Fields.load(run.fields)`` (:mod:`granwaves.fields` builds on this
    module, not the other way round).
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.manifest: dict[str, Any] = {}

    def __repr__(self) -> str:
        return f"RunDir({str(self.path)!r})"

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    # ---- the layout -----------------------------------------------------------
    @property
    def spec(self) -> Path:
        return self.path / SPEC_FILE

    @property
    def deck(self) -> Path:
        return self.path / DECK_FILE

    @property
    def data(self) -> Path:
        return self.path / DATA_FILE

    @property
    def log(self) -> Path:
        return self.path / LOG_FILE

    @property
    def bins(self) -> Path:
        return self.path / BINS_FILE

    @property
    def dump(self) -> Path:
        return self.path / DUMP_FILE

    @property
    def outflow(self) -> Path:
        return self.path / OUTFLOW_FILE

    @property
    def fields(self) -> Path:
        return self.path / FIELDS_FILE

    @property
    def manifest_path(self) -> Path:
        return self.path / MANIFEST_FILE

    #: the outputs of a run (removed before a new run writes into the directory)
    OUTPUTS = RUN_OUTPUTS

    # ---- the manifest and its status ------------------------------------------
    def read_manifest(self) -> dict[str, Any]:
        """The manifest on disk ({} when there is none; InputError when unusable)."""
        return read_manifest(self.path, strict=True) or {}

    @property
    def status(self) -> str | None:
        """``running``, ``ok``, ``failed``, or None without a manifest."""
        return self.read_manifest().get("status")

    def write_manifest(self) -> Path:
        return atomic_write_json(self.manifest_path, self.manifest)

    def start(self, manifest: dict[str, Any]) -> None:
        """Create the directory, write ``manifest`` with status ``running``."""
        self.path.mkdir(parents=True, exist_ok=True)
        self.manifest = {**manifest, "status": RUNNING}
        self.write_manifest()

    def finish(self, **facts: Any) -> dict[str, Any]:
        """Status ``ok`` with ``facts`` added; returns the manifest."""
        self.manifest.update(status=OK, **facts)
        self.write_manifest()
        return self.manifest

    def fail(self, reason: str, **facts: Any) -> dict[str, Any]:
        """Status ``failed``, ``error`` = ``reason``, ``facts`` added; returns the manifest.

        Written even on a full disk (:func:`write_failure_marker`)."""
        self.manifest.update(status=FAILED, error=reason, **facts)
        write_failure_marker(self.manifest_path, self.manifest)
        return self.manifest

    def claim(self, spec_hash: str, overwrite: bool = False) -> None:
        """Refuse a directory holding another run (:func:`claim_run_directory`)."""
        claim_run_directory(self.path, spec_hash, overwrite)

    def clear_stale_outputs(self) -> None:
        """Remove the outputs of an earlier run (:data:`RUN_OUTPUTS`)."""
        clear_stale_outputs(self.path)

    # ---- contents -------------------------------------------------------------
    def write_text(self, name: str, text: str) -> Path:
        return atomic_write_text(self.path / name, text)
