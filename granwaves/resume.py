"""``granwaves run --resume DIR``: continue a killed or timed-out run from its checkpoint.

A run with ``run.checkpoint_every > 0`` leaves a checkpoint every so many steps
(:mod:`granwaves.checkpoint`). :func:`resume_run` continues from the last one with the
engine that made it, to the run's end, and finishes the directory as the uninterrupted
run would have (fields, pictures, manifest ``ok``). The numpy engine continues bit for
bit; LAMMPS to round-off (docs/checkpoints.md: the summation order of the re-built
neighbour lists; measured by tests/test_checkpoints.py).

Refused with exit 2: a directory without a run or without a checkpoint, one whose
files changed since the checkpoint, and a scenario (SPEC, ``--set``) other than the
one the directory ran. A finished run is not run again: :class:`Finished` says so.
"""

from __future__ import annotations

import sys
import time
import tomllib
from datetime import UTC, datetime
from pathlib import Path

from granwaves.checkpoint import load_start, read_state
from granwaves.engines import get_engine
from granwaves.errors import InputError, RunFailed
from granwaves.model import ScenarioModel
from granwaves.rundir import OK, RunDir, run_lock
from granwaves.runner import _os_reason, _progress_bar, finish_run
from granwaves.scenario import spec_hash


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


def resume_run(
    directory: str | Path, spec: dict | None = None, quiet: bool = False, plot: bool = True
) -> dict:
    """Continue the run in ``directory`` from its last checkpoint; the final manifest.

    ``spec``: the resolved scenario the caller means (refused unless it is the one the
    directory ran). Raises :class:`Finished` for a finished run, InputError (nothing
    written) for a directory that cannot be resumed, RunFailed after recording a failure.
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
    engine = get_engine(manifest.get("engine", "lammps"), 1)
    engine.check(scenario)
    packing = load_start(run.path)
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
