"""The start of a run, whatever runs it: the scenario as run and the discs it starts from.

``particles.init`` decides the packing (:func:`granwaves.packing.make_packing`: spaced,
lattice, a file) or settles one (``"settled"``, :mod:`granwaves.engines.settle`: with the
run's own engine and deck, which is why the start sits with the engines); a ``file`` start
decides ``particles.count``. The runner (:func:`granwaves.runner.prepare`) and the cluster
bundles (:mod:`granwaves.bundle`) both begin here, before any file is written.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from granwaves.engines.settle import settled_packing
from granwaves.model import ScenarioModel
from granwaves.packing import Packing, make_packing


@dataclass(frozen=True)
class Start:
    """The scenario as run (``particles.count`` from the packing), its packing, its
    resolved spec (what ``spec.toml`` records), and for a settled start the manifest's
    ``settled`` record and the settling's log."""

    scenario: ScenarioModel
    packing: Packing
    spec: dict
    settled: dict | None = None
    settle_log: Path | None = None


def make_start(spec: dict, scenario: ScenarioModel, engine: str) -> Start:
    """The start of ``scenario`` (built from the resolved ``spec``, which is not changed)
    for the engine called ``engine`` (a settled start settles with that engine)."""
    warn_if_never_touching(scenario)
    packing = make_packing(scenario)
    settled, settle_log = None, None
    if scenario.particles.init == "settled":
        packing, settled, settle_log = settled_packing(scenario, engine, packing)
    as_run = scenario.with_count(packing.count)  # init = "file": the file decides
    run_spec = spec if as_run is scenario else as_run.to_spec()
    return Start(as_run, packing, run_spec, settled, settle_log)


def warn_if_never_touching(scenario: ScenarioModel) -> None:
    """A periodic tube started with no agitation never has a contact: every disc falls
    freely side by side (-g t exactly). Say so on stderr."""
    p, geom = scenario.particles, scenario.geometry
    if (
        geom.periodic
        and geom.parallel_walls
        and p.init in ("spaced", "lattice")
        and p.init_velocity_sd == 0
    ):
        sys.stderr.write(
            "granwaves: warning: particles.init_velocity_sd = 0 in a periodic tube: the "
            f"{p.init} start has no contacts and none will ever form (every disc falls "
            "freely, v = -g t); give the discs some agitation or use particles.init = "
            '"settled"\n'
        )
