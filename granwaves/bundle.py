"""Self-contained cluster bundles: decks that run with plain LAMMPS, no Python.

``granwaves deck SPEC -o DIR``  -> DIR/deck.lmp, particles.data, spec.toml, job.sbatch, README.md
``granwaves deck SWEEP -o DIR`` -> DIR/runs/<run_id>/{deck.lmp, particles.data, spec.toml},
                                  DIR/run_ids.txt, DIR/array.sbatch (a job array), README.md
Afterwards ``granwaves sweep --collect DIR`` (anywhere granwaves is installed) turns
what LAMMPS left (``bins.chunk``, ``log.lammps``) into fields, manifests and results.csv.
"""

from __future__ import annotations

import re
from datetime import UTC, datetime
from pathlib import Path

from granwaves.rundir import atomic_write_json, atomic_write_text

JOB_SCRIPT = """#!/bin/bash
#SBATCH --job-name=granwaves
#SBATCH --ntasks=1
#SBATCH --output=slurm-%j.out
# One granwaves scenario with plain LAMMPS. More ranks: sbatch --ntasks=4 job.sbatch
# LMP names the LAMMPS executable (default: lmp); extra LAMMPS -var overrides go in LMP_VARS.
cd "${SLURM_SUBMIT_DIR:-.}"
srun ${LMP:-lmp} -in deck.lmp -log log.lammps -screen none ${LMP_VARS:-}
"""

ARRAY_SCRIPT = """#!/bin/bash
#SBATCH --job-name=granwaves-sweep
#SBATCH --array=0-@LAST@
#SBATCH --ntasks=1
#SBATCH --output=slurm-%A_%a.out
# One sweep point per array task, with plain LAMMPS (no Python on the cluster).
# LMP names the LAMMPS executable (default: lmp); extra -var overrides go in LMP_VARS.
cd "${SLURM_SUBMIT_DIR:-.}"
RUN_ID=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" run_ids.txt)
cd "runs/$RUN_ID"
if grep -q "^Total wall time" log.lammps 2>/dev/null; then exit 0; fi   # finished: skip
srun ${LMP:-lmp} -in deck.lmp -log log.lammps -screen none ${LMP_VARS:-}
"""

README = """# granwaves cluster bundle

Made by `granwaves deck` on {date} from `{source}`. Everything here runs with
plain LAMMPS (GRANULAR package, 2023 or newer); Python is not needed.

{body}

Physical parameters are LAMMPS index variables at the top of each `deck.lmp`, so
`lmp -in deck.lmp -var steps 200000 -var gamma_n 1000` works (geometry and
particles come from `particles.data`: change those with granwaves and re-bundle).
Each run leaves `log.lammps`, `bins.chunk` (the in-run bins) and, if enabled,
`dump.lammpstrj`. Back on a machine with granwaves:

    granwaves sweep --collect {collect_dir}

turns them into `fields.npz`, `manifest.json`, `analysis.json` and `results.csv`.
"""


def write_single_bundle(spec: dict, directory: Path, source: str) -> Path:
    from granwaves.runner import prepare
    from granwaves.scenario import to_toml

    _, _, deck = prepare(spec, "lammps")
    directory.mkdir(parents=True, exist_ok=True)
    deck.write(directory)
    atomic_write_text(directory / "spec.toml", to_toml(spec))
    atomic_write_text(directory / "job.sbatch", JOB_SCRIPT)
    (directory / "job.sbatch").chmod(0o755)
    body = "Run it:\n\n    sbatch job.sbatch            # or: mpirun -np 4 lmp -in deck.lmp"
    atomic_write_text(directory / "README.md", _readme(source, body, str(directory)))
    return directory


def write_sweep_bundle(points, directory: Path, source: str) -> Path:
    from granwaves.runner import prepare
    from granwaves.scenario import to_toml
    from granwaves.sweep.plan import write_plan

    decks = [(p, prepare(p.spec, "lammps")[2]) for p in points]  # all checked first
    for p, deck in decks:
        run_dir = directory / "runs" / p.run_id
        run_dir.mkdir(parents=True, exist_ok=True)
        deck.write(run_dir)
        atomic_write_text(run_dir / "spec.toml", to_toml(p.spec))
    atomic_write_text(directory / "run_ids.txt", "".join(f"{p.run_id}\n" for p in points))
    atomic_write_text(
        directory / "array.sbatch", ARRAY_SCRIPT.replace("@LAST@", str(len(points) - 1))
    )
    (directory / "array.sbatch").chmod(0o755)
    write_plan(directory, points, source)
    body = (
        f"{len(points)} runs, one per line of `run_ids.txt`. Submit them as one job array:"
        "\n\n    sbatch array.sbatch\n\nor run one by hand: `cd runs/<run_id> && lmp -in "
        "deck.lmp`. Re-submitting skips runs whose log is complete."
    )
    atomic_write_text(directory / "README.md", _readme(source, body, str(directory)))
    return directory


def _readme(source: str, body: str, collect_dir: str) -> str:
    date = datetime.now(UTC).strftime("%Y-%m-%d")
    return README.format(date=date, source=source, body=body, collect_dir=collect_dir)


def finalize_plain_run(run_dir: Path, spec: dict) -> bool:
    """Turn a plain-``lmp`` run (log + bins.chunk) into fields.npz and an ok manifest.

    Returns False (and writes nothing) while the log is missing or incomplete.
    A LIGGGHTS bundle run is finalized by :mod:`granwaves.liggghts.bundle`.
    """
    from granwaves.liggghts.bundle import finalize_liggghts_run, is_liggghts_run

    if is_liggghts_run(run_dir):
        return finalize_liggghts_run(run_dir, spec)
    from granwaves import __version__
    from granwaves.deck import contact_mapping
    from granwaves.fields import fields_from_chunks
    from granwaves.scenario import spec_hash

    log = run_dir / "log.lammps"
    bins = run_dir / "bins.chunk"
    if not (log.is_file() and bins.is_file()):
        return False
    text = log.read_text(errors="replace")
    errors = [ln for ln in text.splitlines() if ln.startswith("ERROR")]
    manifest = {
        "engine": "lammps (plain lmp)",
        "spec_hash": spec_hash(spec),
        "seed": spec["particles"]["seed"],
        "versions": {"granwaves": __version__, "lammps": _lammps_version(text)},
        "collected": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    if errors:
        atomic_write_json(
            run_dir / "manifest.json", {"status": "failed", "error": errors[-1], **manifest}
        )
        return True
    if "Total wall time" not in text:
        return False
    pair, wall = contact_mapping(spec)
    fields = fields_from_chunks(bins, spec)
    fields.save(run_dir / "fields.npz")
    loops = [float(m) for m in re.findall(r"^Loop time of ([0-9.eE+-]+) on", text, re.M)]
    wall_s = sum(loops) if loops else None
    steps = int(spec["run"]["steps"])
    manifest.update(
        status="ok",
        steps=steps,
        samples=len(fields.time),
        wall_s=wall_s,
        steps_per_s=steps / wall_s if wall_s else None,
        lammps_coefficients={"pair": pair.as_dict(), "wall": wall.as_dict()},
    )
    atomic_write_json(run_dir / "manifest.json", {"status": "ok", **manifest})
    return True


def _lammps_version(log_text: str) -> str:
    m = re.search(r"^LAMMPS \((.+?)\)", log_text, re.M)
    return m.group(1) if m else "?"
