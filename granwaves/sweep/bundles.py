"""Cluster bundles of a scenario or a sweep, for plain LAMMPS or plain LIGGGHTS, and the
collection of what such a run left (``granwaves deck ... -o DIR``, ``sweep --collect``).

What the two engines' bundles share and the LAMMPS one live in :mod:`granwaves.bundle`,
the LIGGGHTS one in :mod:`granwaves.liggghts.bundle`; this module chooses between them.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from granwaves.bundle import LAMMPS_BUNDLE, BundleKind, finalize_lammps_run
from granwaves.errors import InputError
from granwaves.liggghts.bundle import LIGGGHTS_BUNDLE, finalize_liggghts_run, is_liggghts_run
from granwaves.rundir import SPEC_FILE, atomic_write_text
from granwaves.scenario import to_toml
from granwaves.sweep.plan import write_plan


def bundle_kind(engine: str) -> BundleKind:
    """The bundle for ``engine`` (``lammps`` or ``liggghts``)."""
    if engine == "liggghts":
        return LIGGGHTS_BUNDLE
    if engine != "lammps":
        raise InputError(f"--engine {engine!r}: bundles are for lammps or liggghts")
    return LAMMPS_BUNDLE


def write_single_bundle(spec: dict, directory: Path, source: str, engine: str = "lammps") -> Path:
    """One scenario: deck.lmp, particles.data, spec.toml, job.sbatch, README.md."""
    kind = bundle_kind(engine)
    deck, run_spec = kind.decks(spec)
    directory.mkdir(parents=True, exist_ok=True)
    deck.write(directory)
    atomic_write_text(directory / SPEC_FILE, to_toml(run_spec))
    atomic_write_text(directory / "job.sbatch", kind.job_script)
    (directory / "job.sbatch").chmod(0o755)
    body = f"Run it:\n\n    sbatch job.sbatch            # or: {kind.single_hint}"
    atomic_write_text(directory / "README.md", _readme(kind, source, body, str(directory)))
    return directory


def write_sweep_bundle(points, directory: Path, source: str, engine: str = "lammps") -> Path:
    """A sweep: runs/<run_id>/{deck.lmp, particles.data, spec.toml}, run_ids.txt and a
    job array (array.sbatch); every point is checked before anything is written."""
    kind = bundle_kind(engine)
    decks = [(p, *kind.decks(p.spec)) for p in points]  # all checked first
    for p, deck, run_spec in decks:
        run_dir = directory / "runs" / p.run_id
        run_dir.mkdir(parents=True, exist_ok=True)
        deck.write(run_dir)
        atomic_write_text(run_dir / SPEC_FILE, to_toml(run_spec))
    atomic_write_text(directory / "run_ids.txt", "".join(f"{p.run_id}\n" for p in points))
    atomic_write_text(
        directory / "array.sbatch", kind.array_script.replace("@LAST@", str(len(points) - 1))
    )
    (directory / "array.sbatch").chmod(0o755)
    write_plan(directory, points, source)
    body = (
        f"{len(points)} runs, one per line of `run_ids.txt`. Submit them as one job array:"
        f"\n\n    sbatch array.sbatch\n\nor run one by hand: `cd runs/<run_id> && "
        f"{kind.run_hint}`. Re-submitting skips runs whose log is complete."
    )
    atomic_write_text(directory / "README.md", _readme(kind, source, body, str(directory)))
    return directory


def _readme(kind: BundleKind, source: str, body: str, collect_dir: str) -> str:
    date = datetime.now(UTC).strftime("%Y-%m-%d")
    return kind.readme.format(date=date, source=source, body=body, collect_dir=collect_dir)


def finalize_bundle_run(run_dir: Path, spec: dict) -> bool:
    """Turn what a plain-``lmp`` or plain-``liggghts`` bundle run left into fields.npz and
    an ok (or failed) manifest; False (nothing written) while its log is incomplete."""
    if is_liggghts_run(run_dir):
        return finalize_liggghts_run(run_dir, spec)
    return finalize_lammps_run(run_dir, spec)
