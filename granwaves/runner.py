"""One run: scenario -> packing -> deck model -> engine session -> run directory -> fields.

Bad input is found before anything is written (:func:`prepare`). The manifest is
written first with status ``running`` and last with ``ok`` or ``failed``
(:class:`granwaves.rundir.RunDir`); every file is written atomically, so a run
directory never claims a success it did not have.
"""

from __future__ import annotations

import platform
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from granwaves import __version__
from granwaves.bins_follower import BinsFollower
from granwaves.binsfile import fields_from_chunks
from granwaves.checkpoint import remove_checkpoints, save_start
from granwaves.engines import get_engine
from granwaves.engines.start import Start, make_start
from granwaves.errors import InputError, RunFailed
from granwaves.fields_mean import fields_mean_vy
from granwaves.integrity import HASHES_KEY, output_hashes
from granwaves.model import ScenarioModel
from granwaves.plot import plot_run, warm_up
from granwaves.rundir import RunDir
from granwaves.scenario import spec_hash, to_toml

if TYPE_CHECKING:
    from granwaves.engines.base import Engine
    from granwaves.packing import Packing

#: without a terminal (a SLURM log, nohup), a progress line every this many percent
PROGRESS_LINE_PERCENT = 5


def _progress_lines(total: int):
    """``granwaves run: 35% (35000/100000 steps, 1.2 s)`` lines for logs, every few percent."""
    t0 = time.perf_counter()
    state = {"next": PROGRESS_LINE_PERCENT}

    def update(done: int) -> None:
        percent = 100 * done // total
        if percent >= state["next"]:
            sys.stderr.write(
                f"granwaves run: {percent}% ({done}/{total} steps, "
                f"{time.perf_counter() - t0:.1f} s)\n"
            )
            sys.stderr.flush()
            state["next"] = (percent // PROGRESS_LINE_PERCENT + 1) * PROGRESS_LINE_PERCENT

    return update, (lambda: None)


def _progress_bar(total: int, quiet: bool):
    """A tqdm bar on a terminal, progress lines in a log, nothing when ``quiet``."""
    if quiet or total <= 0:
        return (lambda done: None), (lambda: None)
    if not sys.stderr.isatty():
        return _progress_lines(total)
    from tqdm import tqdm  # lazy: only on a terminal (48 ms, min of 5, numpy loaded)

    bar = tqdm(total=total, unit="step", unit_scale=True, file=sys.stderr, leave=False)

    def update(done: int) -> None:
        bar.update(done - bar.n)

    return update, bar.close


class BesideTheRun:
    """Work done on a second core while the engine integrates (LAMMPS lets go of the
    interpreter during a run): the bins file parsed as it is written
    (:class:`granwaves.bins_follower.BinsFollower`) and, with pictures, Pillow imported
    and its fonts loaded; what is left at the end is the last samples and the drawing.

    :meth:`progress` wraps the engine's progress callback and starts the work at the
    first report, when the integration is under way (earlier, the thread would compete
    with the main thread's set-up for the interpreter).
    """

    def __init__(self, bins: Path, pictures: bool) -> None:
        self._bins, self._pictures, self._follower = bins, pictures, None
        self._thread: threading.Thread | None = None

    def progress(self, update: Callable[[int], None]) -> Callable[[int], None]:
        def started_then(done: int) -> None:
            if self._thread is None:
                self._thread = threading.Thread(target=self._start, daemon=True)
                self._thread.start()
            update(done)

        return started_then

    def _start(self) -> None:
        self._follower = BinsFollower(self._bins).start()
        if self._pictures:
            warm_up()

    def finish(self) -> tuple[list[int], np.ndarray] | None:
        """The bins as read so far and to the end, (steps, data), or None: read the file."""
        if self._thread is not None:
            self._thread.join()
        return self._follower.finish() if self._follower is not None else None


@dataclass(frozen=True)
class Prepared:
    """What a run needs, all built before a file is written: the engine, the start (the
    scenario as run, ``particles.count`` from the packing: a ``file`` start decides it;
    its packing; its resolved spec, what ``spec.toml`` records and ``spec_hash`` hashes)
    and what the engine records of its inputs for the manifest (:meth:`Engine.describe`)."""

    engine: Engine
    start: Start
    facts: dict

    @property
    def scenario(self) -> ScenarioModel:
        return self.start.scenario

    @property
    def packing(self) -> Packing:
        return self.start.packing

    @property
    def spec(self) -> dict:
        return self.start.spec


def prepare(spec: dict, engine_name: str, ranks: int = 1, engine: Engine | None = None) -> Prepared:
    """Everything that can fail on bad input, before any file is written; ``spec`` (the
    resolved scenario) is not changed (the run's, with the packing's count, is
    ``Prepared.spec``); ``engine``: the engine called ``engine_name``, if already made."""
    scenario = ScenarioModel.from_spec(spec)
    engine = engine or get_engine(engine_name, ranks)
    engine.check(scenario)
    start = make_start(spec, scenario, engine.name)
    return Prepared(engine, start, engine.describe(start.scenario, start.packing))


def manifest_base(prepared: Prepared, engine_name: str) -> dict:
    return {
        "status": "running",
        "engine": engine_name,
        "spec_hash": spec_hash(prepared.spec),
        "seed": prepared.scenario.particles.seed,
        "versions": {"granwaves": __version__, "python": platform.python_version()},
        **prepared.facts,  # the engine's record of its inputs (Engine.describe)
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
    overwrite: bool = False,
) -> dict:
    """Run ``spec`` into ``directory``; return the final manifest.

    Raises InputError before writing anything for a bad scenario or a directory that
    holds another run (unless ``overwrite``), RunFailed (after writing a ``failed``
    manifest) when the run fails after starting: the engine, a damaged output, a
    file that cannot be written.
    """
    engine = get_engine(engine_name, ranks)
    engine.prepare()  # e.g. the LAMMPS worker beside the packing (granwaves run: earlier)
    prepared = prepare(spec, engine_name, ranks, engine)
    run = RunDir(directory)
    manifest = manifest_base(prepared, engine_name)
    run.claim(manifest["spec_hash"], overwrite)
    run.path.mkdir(parents=True, exist_ok=True)
    run.clear_stale_outputs()
    remove_checkpoints(run.path)  # an earlier run's: this run starts from step 0
    run.start(manifest)
    t0 = time.perf_counter()
    try:
        return _run_started(prepared, run, quiet, plot)
    except (RunFailed, InputError, OSError) as exc:
        reason = str(exc) if not isinstance(exc, OSError) else _os_reason(exc)
        recorded = engine.overlap_record(run.path, prepared.scenario, prepared.packing)
        extra = {} if recorded is None else {"max_overlap_over_diameter": recorded}
        run.fail(reason, wall_s=time.perf_counter() - t0, **extra)
        raise RunFailed(reason) from None
    except KeyboardInterrupt:
        run.fail("interrupted", wall_s=time.perf_counter() - t0)
        raise


def _os_reason(exc: OSError) -> str:
    """``cannot write PATH: No space left on device`` for an OSError of a started run."""
    return f"cannot write {exc.filename or 'an output file'}: {exc.strerror or exc}"


def _run_started(prepared: Prepared, run: RunDir, quiet: bool, plot: bool) -> dict:
    """The part of :func:`run_scenario` after the ``running`` manifest is written."""
    engine, start = prepared.engine, prepared.start
    run.write_text(run.spec.name, to_toml(start.spec))
    if start.settled is not None:  # particles.init = "settled": its record and log
        run.manifest["settled"] = start.settled
        if start.settle_log is not None and start.settle_log.exists():
            run.write_text("settle.log", start.settle_log.read_text())
    if start.scenario.run.checkpoint_every > 0:  # a resume's deck model is built from it
        save_start(run.path, start.packing)
    update, close = _progress_bar(start.scenario.run.steps, quiet)
    beside = BesideTheRun(run.bins, pictures=plot)
    try:
        result = engine.run(start.scenario, start.packing, run.path, beside.progress(update))
    finally:
        close()
        parsed = beside.finish()
    return finish_run(run, prepared.scenario, result, parsed, plot)


def finish_run(run: RunDir, scenario: ScenarioModel, result, parsed, plot: bool) -> dict:
    """After the engine: the fields, the pictures, the manifest's facts and status ``ok``
    (a run's and a resumed run's: :mod:`granwaves.resume`); ``parsed``: the bins read
    beside the run, or None (read the file)."""
    fields = fields_from_chunks(run.bins, scenario, parsed)
    saving = Concurrently(fields.save, run.fields)  # zlib lets go: the pictures meanwhile
    try:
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
            run.manifest.update(facts)  # the pictures read a complete manifest
            facts["warnings"] = draw_pictures(run.path, fields)
    finally:
        saving.wait()
    facts["mean_vy"] = fields_mean_vy(fields)  # the sweep's table reads it here, not the npz
    facts[HASHES_KEY] = output_hashes(run.path)  # what this manifest vouches for
    manifest = run.finish(**facts)
    remove_checkpoints(run.path)  # a finished run needs none
    return manifest


def draw_pictures(directory: Path, fields) -> list[str]:
    """density.png and velocity.png; they are secondary outputs: a picture that cannot
    be drawn or written is a warning naming the file (stderr and the manifest), and
    the run, whose physics outputs are complete, stays ``ok``."""
    try:
        plot_run(directory, fields)
    except Exception as exc:  # noqa: BLE001 - no picture may fail a complete run
        where = getattr(exc, "filename", None) or "density.png / velocity.png"
        reason = getattr(exc, "strerror", None) or f"{type(exc).__name__}: {exc}"
        warning = f"picture not written: {where}: {reason}"
        sys.stderr.write(f"granwaves run: warning: {warning}\n")
        return [warning]
    return []


class Concurrently:
    """``fn(*args)`` started in a thread; :meth:`wait` joins it and raises its error."""

    def __init__(self, fn: Callable[..., object], *args: object) -> None:
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._call, args=(fn, args), daemon=True)
        self._thread.start()

    def _call(self, fn: Callable[..., object], args: tuple) -> None:
        try:
            fn(*args)
        except BaseException as exc:  # handed to the waiting thread
            self._error = exc

    def wait(self) -> None:
        self._thread.join()
        if self._error is not None:
            raise self._error
