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
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from granwaves import __version__
from granwaves.bins_follower import BinsFollower
from granwaves.binsfile import fields_from_chunks
from granwaves.checkpoint import (
    CHECKPOINT_FILE,
    check_outputs,
    load_start,
    read_state,
    remove_checkpoints,
    save_start,
)
from granwaves.engines import get_engine
from granwaves.engines.start import Start, make_start
from granwaves.errors import InputError, RunFailed
from granwaves.fields_mean import fields_mean_vy
from granwaves.integrity import HASHES_KEY, output_hashes
from granwaves.model import ScenarioModel
from granwaves.plot import plot_run, warm_up
from granwaves.rundir import OK, RunDir, read_manifest, run_lock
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
    (a run's and a resumed run's: :func:`resume_run`); ``parsed``: the bins read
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


# ---- granwaves run --resume DIR (docs/checkpoints.md) -------------------------------------
class Finished(Exception):
    """The run directory holds a finished run: nothing to resume (``manifest``: its)."""

    def __init__(self, directory: Path, manifest: dict) -> None:
        self.manifest = manifest
        super().__init__(
            f"{directory} is a finished run (status ok, {manifest.get('steps', '?')} steps): "
            "nothing to resume"
        )


def differing_keys(given: dict, ran: dict) -> list[str]:
    """``section.key`` of every resolved value of ``given`` that ``ran`` lacks or holds
    otherwise (``particles.count`` aside where the run's file start decided it)."""
    out = []
    for section in sorted(set(given) | set(ran)):
        a, b = given.get(section, {}), ran.get(section, {})
        if not isinstance(a, dict) or not isinstance(b, dict):
            out += [section] if a != b else []
            continue
        for key in sorted(set(a) | set(b)):
            if section == "particles" and key == "count" and b.get("init") == "file":
                continue
            if a.get(key) != b.get(key):
                out.append(f"{section}.{key}")
    return out


def resumable(directory: str | Path, spec: dict) -> bool:
    """Whether ``directory`` holds an unfinished run of ``spec`` with a checkpoint (a
    sweep's point killed or timed out: its resume continues it, :func:`resume_run`)."""
    directory = Path(directory)
    manifest = read_manifest(directory)
    if not isinstance(manifest, dict) or manifest.get("status") == OK:
        return False
    if manifest.get("spec_hash") != spec_hash(spec):
        return False
    return (directory / CHECKPOINT_FILE).is_file()


def resume_run(
    directory: str | Path,
    spec: dict | None = None,
    quiet: bool = False,
    plot: bool = True,
    lock: bool = True,
) -> dict:
    """Continue the run in ``directory`` from its last checkpoint; the final manifest.

    ``spec``: the resolved scenario the caller means (refused unless it is the one the
    directory ran); ``lock``: take the directory's lock (False: the caller holds it, as
    a sweep's point does). Raises :class:`Finished` for a finished run, InputError
    (nothing written) for a directory that cannot be resumed, RunFailed after recording
    a failure.
    """
    run = RunDir(directory)
    manifest = run.read_manifest()
    if not manifest:
        raise InputError(f"{run.path} holds no run (no manifest.json): nothing to resume")
    if manifest.get("status") == OK:
        raise Finished(run.path, manifest)
    try:
        ran = tomllib.loads(run.spec.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{run.spec} cannot be read ({exc}): the run cannot be resumed") from None
    if spec_hash(ran) != manifest.get("spec_hash"):
        raise InputError(f"{run.spec} is not the scenario manifest.json records: not resumed")
    if spec is not None and (keys := differing_keys(spec, ran)):
        raise InputError(
            f"the scenario given differs from the one {run.path} ran ({', '.join(keys[:6])}"
            f"{' ...' if len(keys) > 6 else ''}): a resume continues the same run; run the "
            "new scenario into another directory"
        )
    scenario = ScenarioModel.from_spec(ran)
    state = read_state(run.path)
    if state is None:
        every = scenario.run.checkpoint_every
        why = (
            "run.checkpoint_every = 0"
            if every == 0
            else f"it was stopped before its first checkpoint (step {every})"
        )
        raise InputError(
            f"{run.path} has no checkpoint (checkpoint.json): {why}; run it again with "
            f"granwaves run SPEC -o {run.path}"
        )
    check_outputs(run.path, state.get("outputs", {}))
    engine = get_engine(manifest.get("engine", "lammps"), 1)
    engine.check(scenario)
    packing = load_start(run.path)
    if not lock:
        return _resume(run, manifest, scenario, packing, engine, state, quiet, plot)
    with run_lock(run.path) as mine:
        if not mine:
            raise InputError(f"{run.path} is being written by another granwaves process")
        return _resume(run, manifest, scenario, packing, engine, state, quiet, plot)


def _resume(run, manifest, scenario, packing, engine, state, quiet, plot) -> dict:
    """The resume after its refusals: the manifest ``running`` again, the engine from the
    checkpoint, the finish of :func:`granwaves.runner.finish_run`."""
    step = int(state["step"])
    resumed = [*manifest.get("resumed", []), {"from_step": step, "at": _now()}]
    manifest.pop("error", None)
    run.start({**manifest, "resumed": resumed, "command": " ".join(sys.argv)})
    t0 = time.perf_counter()
    update, close = _progress_bar(scenario.run.steps, quiet)
    try:
        try:
            result = engine.resume(scenario, packing, run.path, state, update)
        finally:
            close()
        return finish_run(run, scenario, result, None, plot)
    except (RunFailed, InputError, OSError) as exc:
        reason = str(exc) if not isinstance(exc, OSError) else _os_reason(exc)
        run.fail(reason, wall_s=float(state.get("wall_s", 0.0)) + time.perf_counter() - t0)
        raise RunFailed(reason) from None
    except KeyboardInterrupt:
        run.fail("interrupted", wall_s=float(state.get("wall_s", 0.0)) + time.perf_counter() - t0)
        raise


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")
