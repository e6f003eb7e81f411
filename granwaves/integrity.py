"""Integrity of a run directory: the manifest vouches for its files by their SHA-256.

A finished run records ``"hashes": {file name: sha256}`` in ``manifest.json`` for the
files its results rest on (:data:`VOUCHED`: the scenario, the deck, the data file, the
fields, the dump, the outflow record). :func:`check_run` compares them with the files
now on disk and names every difference, file by file; ``analyze``, ``plot``, a sweep's
resume and ``sweep --collect`` call it. A directory written before the hashes were
recorded is still read; its check says it was not possible.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from granwaves.errors import InputError
from granwaves.rundir import (
    DATA_FILE,
    DECK_FILE,
    DUMP_FILE,
    FIELDS_FILE,
    OUTFLOW_FILE,
    SPEC_FILE,
)

#: the files a finished run's manifest vouches for (those that exist at its end)
VOUCHED = (SPEC_FILE, DECK_FILE, DATA_FILE, FIELDS_FILE, DUMP_FILE, OUTFLOW_FILE)
#: the manifest key holding ``{file name: sha256}``
HASHES_KEY = "hashes"
#: the flag that lets analysis go on with modified files (and the outputs say so)
ACCEPT_FLAG = "--accept-modified"


def file_digest(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes, read in blocks."""
    with open(path, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def output_hashes(run_dir: str | Path, names: tuple[str, ...] = VOUCHED) -> dict[str, str]:
    """``{name: sha256}`` of the files ``names`` that exist in ``run_dir``."""
    run_dir = Path(run_dir)
    return {n: file_digest(run_dir / n) for n in names if (run_dir / n).is_file()}


@dataclass(frozen=True)
class Integrity:
    """What :func:`check_run` found: ``checked`` false when the manifest holds no hashes
    (``note`` says why), else ``modified`` lists each file that differs, one line each,
    and ``missing`` the vouched-for files no longer there (a dump deleted to save space:
    not an error; an analysis that needs a file finds it missing by itself)."""

    checked: bool
    modified: tuple[str, ...] = ()
    note: str = ""
    accepted: bool = False  # analysed anyway (ACCEPT_FLAG)
    missing: tuple[str, ...] = ()  # vouched for, now absent (a dump deleted to save space)

    @property
    def intact(self) -> bool:
        return self.checked and not self.modified

    def to_json(self) -> dict[str, Any]:
        return {
            "checked": self.checked,
            "intact": self.intact,
            "modified": list(self.modified),
            "accepted_modified": self.accepted,
            "missing": list(self.missing),
            "note": self.note,
        }


def check_run(run_dir: str | Path, manifest: dict[str, Any] | None) -> Integrity:
    """Compare the files of ``run_dir`` with the hashes its ``manifest`` recorded."""
    run_dir = Path(run_dir)
    hashes = (manifest or {}).get(HASHES_KEY)
    if manifest is None:
        return Integrity(False, note=f"{run_dir}: no manifest.json; integrity not checked")
    if not isinstance(hashes, dict) or not hashes:
        return Integrity(
            False,
            note=f"{run_dir}: the manifest records no file hashes (written before granwaves "
            "recorded them); integrity check not possible",
        )
    lines, missing = [], []
    for name, expected in hashes.items():
        path = run_dir / name
        if not path.is_file():
            missing.append(name)  # not used, so not wrong (what is used is checked)
        elif file_digest(path) != expected:
            lines.append(f"{name}: content differs from the sha256 the run recorded")
    note = f"absent (not checked): {', '.join(missing)}" if missing else ""
    return Integrity(True, tuple(lines), note, missing=tuple(missing))


def require_intact(
    run_dir: str | Path, manifest: dict[str, Any] | None, accept_modified: bool = False
) -> Integrity:
    """:func:`check_run`, refusing (InputError, exit 2) modified files unless accepted."""
    found = check_run(run_dir, manifest)
    if not found.modified:
        return found
    if not accept_modified:
        raise InputError(
            f"{run_dir}: files changed since the run wrote them: "
            + "; ".join(found.modified)
            + f". Rerun it, or pass {ACCEPT_FLAG} to analyse the files as they are "
            "(the outputs then say so)"
        )
    return Integrity(True, found.modified, found.note, accepted=True, missing=found.missing)
