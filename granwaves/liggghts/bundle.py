"""Cluster bundles with LIGGGHTS decks (``granwaves deck ... --engine liggghts``).

Same layout as the LAMMPS bundles of :mod:`granwaves.bundle` (``deck.lmp``,
``particles.data``, ``spec.toml`` per run; ``job.sbatch`` or ``run_ids.txt`` +
``array.sbatch``), with LIGGGHTS on the cluster: ``liggghts -in deck.lmp`` writes
``log.lammps``, ``bins.spatial`` and the dump. ``granwaves sweep --collect DIR``
turns ``bins.spatial`` into ``bins.chunk`` and then fields, manifests and results.csv
(:func:`finalize_liggghts_run`).
"""

from __future__ import annotations

import re
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from granwaves.bundle import BundleKind
from granwaves.model import ScenarioModel
from granwaves.rundir import (
    LOG_FILE,
)

JOB_SCRIPT = """#!/bin/bash
#SBATCH --job-name=granwaves-liggghts
#SBATCH --ntasks=1
#SBATCH --output=slurm-%j.out
# One granwaves scenario with plain LIGGGHTS. More ranks: sbatch --ntasks=2 job.sbatch
# LIGGGHTS names the executable (default: liggghts); extra -var overrides go in LIG_VARS.
cd "${SLURM_SUBMIT_DIR:-.}"
srun ${LIGGGHTS:-liggghts} -in deck.lmp -log log.lammps -echo none \\
    -screen liggghts.screen ${LIG_VARS:-}
"""

ARRAY_SCRIPT = """#!/bin/bash
#SBATCH --job-name=granwaves-liggghts-sweep
#SBATCH --array=0-@LAST@
#SBATCH --ntasks=1
#SBATCH --output=slurm-%A_%a.out
# One sweep point per array task, with plain LIGGGHTS (no Python on the cluster).
# LIGGGHTS names the executable (default: liggghts); extra -var overrides go in LIG_VARS.
cd "${SLURM_SUBMIT_DIR:-.}"
RUN_ID=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" run_ids.txt)
cd "runs/$RUN_ID"
if grep -q "^Loop time of" log.lammps 2>/dev/null; then exit 0; fi   # finished: skip
srun ${LIGGGHTS:-liggghts} -in deck.lmp -log log.lammps -echo none \\
    -screen liggghts.screen ${LIG_VARS:-}
"""

README = """# granwaves cluster bundle (LIGGGHTS)

Made by `granwaves deck --engine liggghts` on {date} from `{source}`. Everything
here runs with plain LIGGGHTS-PUBLIC 3.8 (`apt-get install liggghts`); Python is
not needed.

{body}

Run parameters are index variables at the top of each `deck.lmp`, so
`liggghts -in deck.lmp -var steps 200000` works. The contact coefficients are the
hertz/stiffness values granwaves mapped from the paper's law (see the comments in
`deck.lmp`): change those with granwaves and re-bundle. Each run leaves
`log.lammps`, `bins.spatial` (the in-run bins) and, if enabled, `dump.lammpstrj`.
Back on a machine with granwaves:

    granwaves sweep --collect {collect_dir}

turns them into `fields.npz`, `manifest.json`, `analysis.json` and `results.csv`.
"""


def _deck(spec: dict) -> tuple[Any, dict]:
    """Check the scenario as ``granwaves run --engine liggghts`` would (the capabilities
    table and the LIGGGHTS decks' own limits; no binary needed here), then render it;
    the spec as run (a ``file`` start's count) comes back beside the deck."""
    from granwaves.engines.base import ENGINE_CAPABILITIES, check_capabilities
    from granwaves.liggghts.deck import check_supported, render_liggghts_deck
    from granwaves.packing import make_packing

    scenario = ScenarioModel.from_spec(spec)
    check_capabilities("liggghts", ENGINE_CAPABILITIES["liggghts"], scenario)
    check_supported(scenario)
    packing = make_packing(scenario)
    as_run = scenario.with_count(packing.count)  # init = "file": the file decides
    run_spec = spec if as_run is scenario else as_run.to_spec()
    return render_liggghts_deck(as_run, packing), run_spec


LIGGGHTS_BUNDLE = BundleKind(
    JOB_SCRIPT, ARRAY_SCRIPT, README, "liggghts -in deck.lmp", "liggghts -in deck.lmp", _deck
)


def is_liggghts_run(run_dir: Path) -> bool:
    """A bundle run made for LIGGGHTS (its deck says so)."""
    deck = run_dir / "deck.lmp"
    return deck.is_file() and "LIGGGHTS" in deck.read_text(errors="replace")[:400]


def printed_variables(log_text: str) -> dict[str, str]:
    """The ``granwaves variables: name=value ...`` line the LIGGGHTS decks print: the
    values the run used (a ``-var`` on the command line wins over the deck's)."""
    found: dict[str, str] = {}
    for m in re.finditer(r"^granwaves variables: (.+)$", log_text, re.M):
        for item in m.group(1).split():
            name, _, value = item.partition("=")
            found[name] = value
    return found


def finalize_liggghts_run(run_dir: Path, spec: dict) -> bool:
    """Turn a plain-``liggghts`` run (log + bins.spatial) into fields.npz and a manifest.

    Returns False (and writes nothing) while the log is missing or incomplete.
    """
    from granwaves import __version__
    from granwaves.bundle import loop_times, record_collected, record_failed, spec_with_variables
    from granwaves.liggghts.bins import SPATIAL_FILE, spatial_to_chunk
    from granwaves.liggghts.engine import liggghts_version
    from granwaves.rundir import BINS_FILE
    from granwaves.scenario import spec_hash

    log = run_dir / LOG_FILE
    if not log.is_file():
        return False
    text = log.read_text(errors="replace")
    errors = [ln for ln in text.splitlines() if ln.startswith("ERROR")]
    spec, changed = spec_with_variables(spec, printed_variables(text))
    scenario = ScenarioModel.from_spec(spec)
    manifest = {
        "engine": "liggghts (plain liggghts)",
        "spec_hash": spec_hash(spec),
        "seed": scenario.particles.seed,
        "versions": {"granwaves": __version__, "liggghts": liggghts_version(text)},
        "collected": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    if errors:
        return record_failed(run_dir, manifest, errors[-1])
    loops = loop_times(text)
    if not loops or not (run_dir / SPATIAL_FILE).is_file():
        return False
    length = scenario.geometry.length
    spatial_to_chunk(run_dir / SPATIAL_FILE, run_dir / BINS_FILE, length, scenario.nbins)
    return record_collected(run_dir, spec, changed, manifest, loops)
