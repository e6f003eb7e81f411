"""What the plain-LAMMPS and the plain-LIGGGHTS cluster bundles share
(:mod:`granwaves.bundle`, :mod:`granwaves.liggghts.bundle`): the bundle kind, the deck
variables a ``-var`` may change, and turning a finished run's in-run bins into
``fields.npz`` and an ``ok`` (or ``failed``) manifest.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from granwaves.binsfile import fields_from_chunks
from granwaves.errors import InputError
from granwaves.fields_mean import fields_mean_vy
from granwaves.integrity import HASHES_KEY, output_hashes
from granwaves.model import ScenarioModel
from granwaves.rundir import (
    BINS_FILE,
    FIELDS_FILE,
    MANIFEST_FILE,
    SPEC_FILE,
    atomic_write_json,
    atomic_write_text,
)
from granwaves.scenario import to_toml
from granwaves.scenario import value as spec_value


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


def spec_with_variables(spec: dict, variables: dict[str, str]) -> tuple[dict, dict[str, list]]:
    """``spec`` with the deck variables' values (``{name: text}``, :data:`DECK_VARIABLES`)
    a run used, and the keys that differ from the planned spec: ``{key: [planned, ran]}``."""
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
