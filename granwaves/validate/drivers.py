"""Both engines on one scenario, in process, with full-precision snapshots.

:func:`lammps_trajectory` runs the deck ``granwaves.deck.build_deck`` renders (the
file LAMMPS actually runs: its contact words, walls, integrator, bins) in a LAMMPS
engine session, advancing ``every`` steps at a time (``run N pre no post no`` after
the first, the same integration as one ``run``) and copying x, v and the wall forces
in double precision from the session's snapshots. :func:`numpy_trajectory` does the
same with a numpy engine session. Extra LAMMPS commands (e.g. a ``fix addforce``
load) can be appended to the deck.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class Trajectory:
    """Snapshots at ``steps``: x, v, wall force (nt, N, 2), ordered by atom id."""

    steps: list[int] = field(default_factory=list)
    x: list[np.ndarray] = field(default_factory=list)
    v: list[np.ndarray] = field(default_factory=list)
    fwall: list[np.ndarray] = field(default_factory=list)

    def add(self, step: int, x, v, fwall) -> None:
        self.steps.append(int(step))
        self.x.append(np.array(x, dtype=float).copy())
        self.v.append(np.array(v, dtype=float).copy())
        self.fwall.append(np.array(fwall, dtype=float).copy())

    def add_snapshot(self, snap) -> None:
        """Add an engine :class:`~granwaves.engines.base.Snapshot`."""
        self.add(snap.step, snap.x, snap.v, snap.wall_force)

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            "steps": np.asarray(self.steps),
            "x": np.asarray(self.x),
            "v": np.asarray(self.v),
            "fwall": np.asarray(self.fwall),
        }


def prepare_both(spec: dict):
    """Packing and deck for ``spec``, checked by both engines (as ``granwaves run``)."""
    # lazy: granwaves.deck +59 ms, granwaves.runner +108 ms at import (bench_imports.py)
    from granwaves.deck import build_deck
    from granwaves.runner import prepare

    prepared = prepare(spec, "lammps")
    return prepared.packing, build_deck(prepared.scenario, prepared.packing)


def lammps_trajectory(
    deck,
    steps: int,
    every: int,
    extra_commands: list[str] | tuple[str, ...] = (),
    workdir: str | Path | None = None,
) -> Trajectory:
    """Run the deck in a LAMMPS session, snapshot at step 0 and every ``every`` steps."""
    # lazy: granwaves.engines.lammps_engine +78 ms, granwaves.packing +30 ms at import
    #   (bench_imports.py)
    from granwaves.engines.lammps_engine import LammpsEngine
    from granwaves.packing import Packing

    traj = Trajectory()
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        p = deck.model.particles  # the deck's start; the engine writes the deck itself
        start = Packing(p.x, p.v, p.radius, p.density, p.mass_convention)
        extra = tuple(extra_commands)
        with LammpsEngine().open(deck.model.scenario, start, Path(tmp), extra) as session:
            session.advance(0)  # setup only: forces at step 0
            traj.add_snapshot(session.snapshot())
            while session.step < steps:
                session.advance(min(every, steps - session.step))
                traj.add_snapshot(session.snapshot())
    return traj


def numpy_trajectory(
    deck, packing, steps: int, every: int, engine=None, scenario=None, **overrides
) -> Trajectory:
    """The numpy engine's session on the same deck, snapshots as above (no files);
    ``scenario``: the deck's scenario with another run section (e.g. the integrator)."""
    # lazy: granwaves.engines.numpy_engine +91 ms at import (bench_imports.py)
    from granwaves.engines.numpy_engine import NumpyEngine

    engine = engine or NumpyEngine()
    traj = Trajectory()
    scenario = scenario or deck.model.scenario
    with engine.open(scenario, packing, Path("."), write_files=False, **overrides) as session:
        traj.add_snapshot(session.snapshot())
        snap = lambda _dem: traj.add_snapshot(session.snapshot())  # noqa: E731
        session.advance(steps, callback=snap, every=every)
        if traj.steps[-1] != steps:
            traj.add_snapshot(session.snapshot())
    return traj
