"""Checkpoints of a run directory (``run.checkpoint_every``) and the files a resume joins.

A checkpoint is the engine's state at a step that is a multiple of
``run.checkpoint_every`` (LAMMPS: its restart file and the forces of that step,
:mod:`granwaves.engines.lammps_checkpoint`; the numpy engine: its whole DEM) and
``checkpoint.json``, written last and atomically: the step, the engine's state files
and the size of every output file at that step. The state files carry the step in their
names, so a run killed while writing one leaves the previous checkpoint whole
(``checkpoint.json`` names only complete files).

A resume cuts each output back to its size at the checkpoint; the numpy engine appends
to it, LAMMPS writes new files (its fixes and dumps open them afresh) that
:func:`join_outputs` appends to the cut ones, without what LAMMPS wrote again at or
before the checkpoint step (its set-up output at the checkpoint step). The running
extremes of ``overlaps.dat`` (``fix ave/histo ... ave running`` restarts from nothing)
are folded with the checkpoint's last line, so the joined files read as one run's.
"""

from __future__ import annotations

import json
import os
import pickle
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from granwaves.errors import InputError
from granwaves.rundir import BINS_FILE, DUMP_FILE, LOG_FILE, OUTFLOW_FILE, atomic_write_json

CHECKPOINT_FILE = "checkpoint.json"
#: the overlap record of the deck (flow.lmp's ``fix overlaps``: running extremes)
OVERLAPS_FILE = "overlaps.dat"
#: the outputs a checkpoint records and a resume cuts back and joins
OUTPUT_FILES = (BINS_FILE, DUMP_FILE, OUTFLOW_FILE, OVERLAPS_FILE)
#: the cut output beside the file a resumed LAMMPS writes anew
PART_SUFFIX = ".part"
#: every checkpoint file's name starts so (removed by a fresh run and a finished one)
CHECKPOINT_PREFIX = "checkpoint."
#: the start of a checkpointed run (its packing: the deck model of a resume is built
#: from it, whatever the start; a settled start is not settled again)
START_FILE = "checkpoint.start.pkl"
#: what a new checkpoint keeps of the older ones' files
KEEP = (CHECKPOINT_FILE, START_FILE)
#: the log of a resumed LAMMPS run (appended to log.lammps by :func:`join_log`)
RESUME_LOG = "log.resume.lammps"


def chunks_between(start: int, steps: int, size: int, every: int) -> list[int]:
    """``advance`` sizes from step ``start`` to ``steps``: at most ``size`` each, and
    ending on every multiple of ``every`` (a checkpoint step; 0: none) on the way."""
    out, step = [], start
    while step < steps:
        end = min(step + size, steps)
        if every > 0:
            end = min(end, (step // every + 1) * every)
        out.append(end - step)
        step = end
    return out or [0]


def save_start(directory: Path, packing) -> None:
    """The packing a checkpointed run starts from (:data:`START_FILE`, atomically)."""
    tmp = Path(directory) / f".{START_FILE}.tmp"
    with open(tmp, "wb") as fh:
        pickle.dump(packing, fh, pickle.HIGHEST_PROTOCOL)
    tmp.replace(Path(directory) / START_FILE)


def load_start(directory: Path):
    """The packing :func:`save_start` kept (InputError when it is missing)."""
    path = Path(directory) / START_FILE
    if not path.is_file():
        raise InputError(f"{path} is missing: the run cannot be resumed")
    with open(path, "rb") as fh:
        return pickle.load(fh)  # noqa: S301 - the run directory's own file


def output_sizes(directory: Path) -> dict[str, int]:
    """The size now of each output in ``directory`` that exists (bytes)."""
    return {n: (directory / n).stat().st_size for n in OUTPUT_FILES if (directory / n).exists()}


def write_state(directory: Path, state: dict) -> None:
    """``checkpoint.json`` (atomically: the last thing a checkpoint writes)."""
    atomic_write_json(Path(directory) / CHECKPOINT_FILE, state)


def read_state(directory: Path) -> dict | None:
    """The last complete checkpoint of ``directory``, None when it has none."""
    path = Path(directory) / CHECKPOINT_FILE
    if not path.is_file():
        return None
    try:
        state = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{path} cannot be read ({exc}); the run cannot be resumed") from None
    for name in state.get("files", []):
        if not (Path(directory) / name).is_file():
            raise InputError(f"{path} names {name}, which is missing: the run cannot be resumed")
    return state


def remove_checkpoints(directory: Path, keep: tuple[str, ...] = ()) -> None:
    """Every checkpoint file of ``directory`` but ``keep`` (and cut outputs left over)."""
    directory = Path(directory)
    for path in directory.glob(f"{CHECKPOINT_PREFIX}*"):
        if path.name not in keep:
            path.unlink(missing_ok=True)
    if not keep:
        for name in OUTPUT_FILES:
            (directory / (name + PART_SUFFIX)).unlink(missing_ok=True)


def check_outputs(directory: Path, sizes: dict[str, int]) -> None:
    """InputError unless every output is at least as long as at the checkpoint (a resume
    refuses a directory changed since, before it writes anything)."""
    for name, size in sizes.items():
        path, part = Path(directory) / name, Path(directory) / (name + PART_SUFFIX)
        source = part if part.exists() else path
        if not source.exists() or source.stat().st_size < size:
            raise InputError(
                f"{source} is shorter than at the checkpoint ({size} bytes): the run "
                "directory was changed since; it cannot be resumed"
            )


def cut_outputs(directory: Path, sizes: dict[str, int], aside: bool) -> None:
    """Cut each output back to its checkpoint size; ``aside``: move it to ``NAME.part``
    (LAMMPS writes ``NAME`` anew). A resume killed earlier left the cut file as
    ``NAME.part``; it is cut again, so a resume can itself be resumed."""
    directory = Path(directory)
    for name, size in sizes.items():
        path, part = directory / name, directory / (name + PART_SUFFIX)
        source = part if part.exists() else path
        if not source.exists() or source.stat().st_size < size:
            raise InputError(
                f"{source} is shorter than at the checkpoint ({size} bytes): the run "
                "directory was changed since; it cannot be resumed"
            )
        with open(source, "r+b") as fh:
            fh.truncate(size)
        target = part if aside else path
        if source != target:
            os.replace(source, target)


def join_outputs(directory: Path, step: int) -> None:
    """Append to each ``NAME.part`` what the resumed LAMMPS wrote in ``NAME`` after
    ``step`` and put the joined file in place (atomically, per file)."""
    directory = Path(directory)
    for name in OUTPUT_FILES:
        path, part = directory / name, directory / (name + PART_SUFFIX)
        if not part.exists():
            continue
        last = _last_line(part) if name == OVERLAPS_FILE else None
        with open(path) as new, open(part, "a") as out:
            for entry in _entries(name, new):
                entry_step = int(entry.split(None, 1)[0] if name != DUMP_FILE else entry.split()[2])
                if entry_step <= step:
                    continue
                out.write(_fold_extremes(entry, last) if last else entry)
            out.flush()
            os.fsync(out.fileno())
        os.replace(part, path)


def join_log(directory: Path, step: int) -> None:
    """Append the resumed run's LAMMPS log to log.lammps, under a line saying so."""
    directory = Path(directory)
    resumed = directory / RESUME_LOG
    if not resumed.exists():
        return
    with open(directory / LOG_FILE, "a") as out, open(resumed) as fh:
        out.write(f"\n# ---- granwaves run --resume: continued from step {step} ----\n")
        out.writelines(fh)
    resumed.unlink()


def _entries(name: str, fh: IO[str]) -> Iterator[str]:
    """The entries of one output after its header: a bins block (its step line and one
    line per bin), a dump frame, a line of outflow.dat or overlaps.dat."""
    if name == DUMP_FILE:
        frame: list[str] = []
        for line in fh:
            if line == "ITEM: TIMESTEP\n" and frame:
                yield "".join(frame)
                frame = []
            frame.append(line)
        if frame:
            yield "".join(frame)
        return
    lines = (line for line in fh if not line.startswith("#"))
    for line in lines:
        if name != BINS_FILE:
            yield line
            continue
        nbins = int(line.split()[1])
        yield line + "".join(next(lines) for _ in range(nbins))


def _last_line(path: Path) -> list[str] | None:
    """The words of the last data line of ``path`` (None without one)."""
    last = None
    with open(path) as fh:
        for line in fh:
            if line.strip() and not line.startswith("#"):
                last = line.split()
    return last


def _fold_extremes(line: str, last: list[str]) -> str:
    """An overlaps.dat line of the resumed run with the checkpoint's running extremes:
    columns 1 and 3 are running maxima, column 2 a running minimum (flow.lmp)."""
    words = line.split()
    values = [float(w) for w in words[1:]]
    before = [float(w) for w in last[1:]]
    folded = [max(values[0], before[0]), min(values[1], before[1]), max(values[2], before[2])]
    folded += values[3:]
    return words[0] + "".join(f" {v:.17g}" for v in folded) + "\n"
