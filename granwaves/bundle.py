"""Self-contained cluster bundles: decks that run with plain LAMMPS, no Python.

``granwaves deck SPEC -o DIR``  -> DIR/deck.lmp, particles.data, spec.toml, job.sbatch, README.md
``granwaves deck SWEEP -o DIR`` -> DIR/runs/<run_id>/{deck.lmp, particles.data, spec.toml},
                                  DIR/run_ids.txt, DIR/array.sbatch (a job array), README.md
Afterwards ``granwaves sweep --collect DIR`` (anywhere granwaves is installed) turns
what LAMMPS left (``bins.chunk``, ``log.lammps``) into fields, manifests and results.csv.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from granwaves import __version__
from granwaves.binsfile import fields_from_chunks
from granwaves.deck import build_deck, contact_mapping
from granwaves.engines.base import ENGINE_CAPABILITIES, check_capabilities
from granwaves.errors import InputError
from granwaves.fields_mean import fields_mean_vy
from granwaves.integrity import HASHES_KEY, output_hashes
from granwaves.model import ScenarioModel
from granwaves.rundir import (
    BINS_FILE,
    FIELDS_FILE,
    LOG_FILE,
    MANIFEST_FILE,
    SPEC_FILE,
    atomic_write_json,
    atomic_write_text,
)
from granwaves.scenario import spec_hash, to_toml
from granwaves.start import make_start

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


@dataclass(frozen=True)
class BundleKind:
    """What differs between a plain-LAMMPS and a plain-LIGGGHTS bundle: the job scripts,
    the README, the command a user types, and how a scenario becomes a deck (checked
    as ``granwaves run --engine ...`` would check it): ``decks(spec) -> (deck, spec)``."""

    job_script: str
    array_script: str
    readme: str
    single_hint: str
    run_hint: str
    decks: Callable[[dict], tuple[Any, dict]]


def _lammps_deck(spec: dict) -> tuple[Any, dict]:
    """Check the scenario as ``granwaves run --engine lammps`` would (the capabilities
    table), then render its deck from the start (a ``file`` start's count, a settled
    start's discs); the spec as run comes back beside the deck."""
    scenario = ScenarioModel.from_spec(spec)
    check_capabilities("lammps", ENGINE_CAPABILITIES["lammps"], scenario)
    start = make_start(spec, scenario, "lammps")
    return build_deck(start.scenario, start.packing), start.spec


LAMMPS_BUNDLE = BundleKind(
    JOB_SCRIPT,
    ARRAY_SCRIPT,
    README,
    "mpirun -np 4 lmp -in deck.lmp",
    "lmp -in deck.lmp",
    _lammps_deck,
)


#: deck index variable -> scenario key: what a ``lmp -in deck.lmp -var NAME VALUE`` changes
DECK_VARIABLES = {
    "steps": "run.steps",
    "dt": "run.dt",
    "gravity": "run.gravity",
    "sample_every": "run.sample_every",
    "density": "particles.density",
    "kn": "contact.kn",
    "kt": "contact.kt",
    "gamma_n": "contact.gamma_n",
    "gamma_t": "contact.gamma_t",
    "mu": "contact.mu",
    "wall_kn": "wall.kn",
    "wall_kt": "wall.kt",
    "wall_gamma_n": "wall.gamma_n",
    "wall_gamma_t": "wall.gamma_t",
    "wall_mu": "wall.mu",
}


def echoed_variables(log_text: str) -> dict[str, str]:
    """The values LAMMPS substituted for ``${name}``, read from its log.

    LAMMPS echoes each input line, and again after each substitution, so the line
    after one holding ``${name}`` shows the value it used: the deck's ``index``
    default, or the ``-var name value`` of the command line, which wins.
    """
    lines = log_text.splitlines()
    found: dict[str, str] = {}
    for line, after in zip(lines, lines[1:], strict=False):
        m = re.search(r"\$\{(\w+)\}", line)
        if m is None or m.group(1) in found:
            continue
        head, tail = line[: m.start()], line[m.end() :]
        got = re.fullmatch(re.escape(head) + r"(\S+?)" + re.escape(tail), after)
        if got:
            found[m.group(1)] = got.group(1)
    return found


def spec_as_run(spec: dict, log_text: str) -> tuple[dict, dict[str, list]]:
    """``spec`` with the values LAMMPS actually ran (:func:`echoed_variables`), and the
    keys that differ from the planned spec: ``{key: [planned, ran]}``."""
    return spec_with_variables(spec, echoed_variables(log_text))


def spec_with_variables(spec: dict, variables: dict[str, str]) -> tuple[dict, dict[str, list]]:
    """``spec`` with the deck variables' values (``{name: text}``, :data:`DECK_VARIABLES`)
    a run used, and the keys that differ from the planned spec: ``{key: [planned, ran]}``."""
    import copy

    from granwaves.scenario import value as spec_value

    ran = copy.deepcopy(spec)
    changed: dict[str, list] = {}
    for name, value in variables.items():
        key = DECK_VARIABLES.get(name)
        if key is None:
            continue
        section, field = key.split(".")
        planned = spec_value(spec, key)
        try:
            actual = type(planned)(float(value)) if not isinstance(planned, bool) else planned
        except ValueError:
            continue
        if actual != planned:
            ran[section][field] = actual
            changed[key] = [planned, actual]
    return ran, changed


def finalize_lammps_run(run_dir: Path, spec: dict) -> bool:
    """Turn a plain-``lmp`` run (log + bins.chunk) into fields.npz and an ok manifest.

    Returns False (and writes nothing) while the log is missing or incomplete.
    A LIGGGHTS bundle run is finalized by :mod:`granwaves.liggghts.bundle`; which of the
    two a run is decides :func:`granwaves.sweep.bundles.finalize_bundle_run`.
    """

    log = run_dir / LOG_FILE
    bins = run_dir / BINS_FILE
    if not (log.is_file() and bins.is_file()):
        return False
    text = log.read_text(errors="replace")
    errors = [ln for ln in text.splitlines() if ln.startswith("ERROR")]
    spec, changed = spec_as_run(spec, text)
    scenario = ScenarioModel.from_spec(spec)
    manifest = {
        "engine": "lammps (plain lmp)",
        "spec_hash": spec_hash(spec),
        "seed": scenario.particles.seed,
        "versions": {"granwaves": __version__, "lammps": _lammps_version(text)},
        "collected": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    if errors:
        return record_failed(run_dir, manifest, errors[-1])
    if "Total wall time" not in text:
        return False
    pair, wall = contact_mapping(scenario)
    coefficients = {"lammps_coefficients": {"pair": pair.as_dict(), "wall": wall.as_dict()}}
    return record_collected(run_dir, spec, changed, manifest, loop_times(text), coefficients)


def loop_times(log_text: str) -> list[float]:
    """The ``Loop time of T on ...`` seconds of every run in a LAMMPS/LIGGGHTS log."""
    return [float(m) for m in re.findall(r"^Loop time of ([0-9.eE+-]+) on", log_text, re.M)]


def record_failed(run_dir: Path, manifest: dict, error: str) -> bool:
    """A collected run that failed: its manifest with the reason (returns True: done)."""
    atomic_write_json(run_dir / MANIFEST_FILE, {"status": "failed", "error": error, **manifest})
    return True


def record_collected(
    run_dir: Path,
    spec: dict,
    changed: dict[str, list],
    manifest: dict,
    loops: list[float],
    extra: dict | None = None,
) -> bool:
    """The end of collecting a plain-``lmp`` or plain-``liggghts`` run: ``bins.chunk`` ->
    ``fields.npz`` (a damaged file makes the run failed), the spec as run when ``-var``
    changed it (``changed``), and the ``ok`` manifest with steps, samples, wall time."""

    scenario = ScenarioModel.from_spec(spec)
    try:
        fields = fields_from_chunks(run_dir / BINS_FILE, scenario)
    except InputError as exc:  # a damaged or cut bins file: the run failed
        return record_failed(run_dir, manifest, str(exc))
    if changed:  # -var on the command line: record what ran, not what was planned
        atomic_write_text(run_dir / SPEC_FILE, to_toml(spec))
        manifest["command_line_variables"] = changed
    fields.save(run_dir / FIELDS_FILE)
    wall_s = sum(loops) if loops else None
    steps = int(scenario.run.steps)
    manifest.update(
        steps=steps,
        samples=len(fields.time),
        wall_s=wall_s,
        steps_per_s=steps / wall_s if wall_s else None,
        **(extra or {}),
    )

    manifest.update(mean_vy=fields_mean_vy(fields))
    manifest[HASHES_KEY] = output_hashes(run_dir)  # what the collected manifest vouches for
    atomic_write_json(run_dir / MANIFEST_FILE, {"status": "ok", **manifest})
    return True


def _lammps_version(log_text: str) -> str:
    m = re.search(r"^LAMMPS \((.+?)\)", log_text, re.M)
    return m.group(1) if m else "?"
