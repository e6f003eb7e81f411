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
from typing import Any

from granwaves import __version__
from granwaves.collection import (
    BundleKind,
    loop_times,
    record_collected,
    record_failed,
    spec_with_variables,
)
from granwaves.deck import build_deck, contact_mapping
from granwaves.engines.base import ENGINE_CAPABILITIES, check_capabilities
from granwaves.engines.start import make_start
from granwaves.errors import InputError
from granwaves.model import ScenarioModel
from granwaves.rundir import (
    BINS_FILE,
    LOG_FILE,
)
from granwaves.scenario import spec_hash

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


def _lammps_deck(spec: dict) -> tuple[Any, dict]:
    """Check the scenario as ``granwaves run --engine lammps`` would (the capabilities
    table), then render its deck from the start (a ``file`` start's count, a settled
    start's discs); the spec as run comes back beside the deck."""
    scenario = ScenarioModel.from_spec(spec)
    check_capabilities("lammps", ENGINE_CAPABILITIES["lammps"], scenario)
    if scenario.gas.enabled:  # the gas is a Python callback, not in deck.lmp
        raise InputError(
            "gas.enabled = true cannot be bundled: the gas is coupled through a Python "
            "callback (fix external), which plain lmp does not have; run it with "
            "granwaves run (one rank)"
        )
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


def _lammps_version(log_text: str) -> str:
    m = re.search(r"^LAMMPS \((.+?)\)", log_text, re.M)
    return m.group(1) if m else "?"
