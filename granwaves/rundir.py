"""Run directories and atomic writes.

Every file a run leaves is written to a temporary name in the same directory and
renamed into place, so a killed process never leaves a half-written file that
looks finished (``manifest.json`` last: its ``status`` is the run's verdict).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any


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
    return atomic_write_text(path, json.dumps(_jsonable(obj), indent=2, sort_keys=False) + "\n")


def _jsonable(obj: Any) -> Any:
    """Plain-JSON copy of ``obj``: numpy scalars/arrays to Python, NaN/inf to None."""
    import math

    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):
        return _jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


#: files a run (and its analysis) leaves; a new run into the same directory removes them
#: first, so no picture or result of an older run stays beside a new one
RUN_OUTPUTS = (
    "manifest.json",
    "spec.toml",
    "deck.lmp",
    "particles.data",
    "log.lammps",
    "dump.lammpstrj",
    "bins.chunk",
    "outflow.dat",
    "fields.npz",
    "density.png",
    "velocity.png",
    "analysis.json",
    "flux_density.csv",
    "flux_density.png",
    "wave_speeds.csv",
    "wave_speeds.md",
    "waves.png",
)


def claim_run_directory(directory: str | os.PathLike, spec_hash: str, overwrite: bool) -> None:
    """Refuse (InputError) a directory that holds something other than this scenario's run.

    Accepted: a missing or empty directory (hidden files such as ``.lock`` aside), one
    whose ``manifest.json`` is of the same scenario (``spec_hash``: a rerun or a resume),
    or anything when ``overwrite`` is true.
    """
    from granwaves.errors import InputError

    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise InputError(f"output {directory} exists and is not a directory")
    if overwrite or not directory.is_dir():
        return
    visible = [p.name for p in directory.iterdir() if not p.name.startswith(".")]
    if not visible:
        return
    try:
        manifest = json.loads((directory / "manifest.json").read_text())
    except (OSError, ValueError):
        manifest = None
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
    for tmp in directory.glob(".*.tmp"):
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
