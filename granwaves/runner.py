"""One run: scenario -> packing -> deck model -> engine session -> run directory -> fields.

Bad input is found before anything is written (:func:`prepare`). The manifest is
written first with status ``running`` and last with ``ok`` or ``failed``
(:class:`granwaves.rundir.RunDir`); every file is written atomically, so a run
directory never claims a success it did not have.
"""

from __future__ import annotations

import platform
import sys
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from granwaves import __version__
from granwaves.errors import InputError, RunFailed
from granwaves.rundir import RunDir


def _progress_bar(total: int, quiet: bool):
    """A tqdm bar on a terminal, a no-op callback otherwise."""
    if quiet or not sys.stderr.isatty() or total <= 0:
        return (lambda done: None), (lambda: None)
    from tqdm import tqdm

    bar = tqdm(total=total, unit="step", unit_scale=True, file=sys.stderr, leave=False)

    def update(done: int) -> None:
        bar.update(done - bar.n)

    return update, bar.close


@dataclass(frozen=True)
class Prepared:
    """What a run needs, all built before a file is written: engine, packing, deck, and
    the spec as run (``particles.count`` from the packing: a ``file`` start decides it)."""

    engine: object
    packing: object
    deck: object
    spec: dict

    def __iter__(self):  # engine, packing, deck = prepare(...)
        return iter((self.engine, self.packing, self.deck))


def prepare(spec: dict, engine_name: str, ranks: int = 1) -> Prepared:
    """Everything that can fail on bad input, before any file is written; ``spec`` is
    not changed (the run's spec, with the packing's count, is ``Prepared.spec``)."""
    from granwaves.deck import build_deck
    from granwaves.engines import get_engine
    from granwaves.geometry import Geometry
    from granwaves.packing import make_packing

    engine = get_engine(engine_name, ranks)
    engine.check(spec)
    geom = Geometry.from_spec(spec)
    packing = make_packing(spec, geom)
    run_spec = spec
    if spec["particles"]["count"] != packing.count:  # init = "file": the file decides
        run_spec = {**spec, "particles": {**spec["particles"], "count": packing.count}}
    return Prepared(engine, packing, build_deck(run_spec, packing, geom), run_spec)


def manifest_base(spec: dict, engine_name: str, deck) -> dict:
    from granwaves.scenario import spec_hash

    return {
        "status": "running",
        "engine": engine_name,
        "spec_hash": spec_hash(spec),
        "seed": spec["particles"]["seed"],
        "versions": {"granwaves": __version__, "python": platform.python_version()},
        "lammps_coefficients": {"pair": deck.pair.as_dict(), "wall": deck.wall.as_dict()},
        "contact_classes": deck.contact_classes,  # run.radius_classes: largest force errors
        "command": " ".join(sys.argv),
        "started": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def run_scenario(
    spec: dict,
    directory: str | Path,
    engine_name: str = "lammps",
    quiet: bool = False,
    plot: bool = True,
    ranks: int = 1,
) -> dict:
    """Run ``spec`` into ``directory``; return the final manifest.

    Raises InputError before writing anything for a bad scenario, RunFailed
    (after writing a ``failed`` manifest) when the engine fails.
    """
    import numpy as np

    from granwaves.fields import fields_from_chunks
    from granwaves.scenario import to_toml

    prepared = prepare(spec, engine_name, ranks)
    engine, deck, spec = prepared.engine, prepared.deck, prepared.spec
    run = RunDir(directory)
    if run.path.exists() and not run.path.is_dir():
        raise InputError(f"output {run.path} exists and is not a directory")
    run.path.mkdir(parents=True, exist_ok=True)
    for stale in RunDir.OUTPUTS:
        (run / stale).unlink(missing_ok=True)
    run.start(manifest_base(spec, engine_name, deck))
    run.write_text(run.spec.name, to_toml(spec))
    deck.write(run.path)

    update, close = _progress_bar(deck.model.run.steps, quiet)
    t0 = time.perf_counter()
    try:
        result = engine.run(run.path, deck, update)
    except RunFailed as exc:
        run.fail(str(exc), wall_s=time.perf_counter() - t0)
        raise
    finally:
        close()
    fields = fields_from_chunks(run.bins, spec)
    fields.save(run.fields)
    run.manifest["versions"].update(result.versions)
    run.manifest["versions"]["numpy"] = np.__version__
    steps_per_s = result.steps / result.wall_s if result.wall_s > 0 else None
    facts = dict(
        steps=result.steps,
        samples=len(fields.time),
        wall_s=result.wall_s,
        steps_per_s=steps_per_s,
        finished=datetime.now(UTC).isoformat(timespec="seconds"),
        **result.info,
    )
    if plot:
        from granwaves.plot import plot_run

        run.manifest.update(facts)  # the pictures read a complete manifest
        plot_run(run.path)
    return run.finish(**facts)
