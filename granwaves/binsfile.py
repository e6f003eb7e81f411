"""The in-run files of a run: the bins file (``bins.chunk``, ``fix ave/chunk`` text written
*during* the run by LAMMPS, the numpy engine or, converted, LIGGGHTS) and the outflow log
(``outflow.dat`` of an open bottom), read into :class:`~granwaves.fields.Fields`
(:func:`fields_from_chunks`). Every problem with a file is an
:class:`~granwaves.errors.InputError` naming it.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.rundir import OUTFLOW_FILE

if TYPE_CHECKING:
    from granwaves.model import ScenarioModel


def read_chunk_file(
    path: str | Path, dt: float, parsed: tuple[list[int], np.ndarray] | None = None
) -> dict[str, np.ndarray]:
    """Parse a ``fix ave/chunk`` file with columns Chunk Coord1 Ncount vy f_walls[3] mass.

    Returns ``step`` (nt), ``count`` (nt, nb) and per-bin ``vy`` (mean, NaN if
    empty), ``wall_fy`` and ``mass`` (sums: the file holds per-atom means). A sample
    with a missing or cut bin line, or a value that is not a number, is an
    InputError naming the file and the line. ``parsed``: the file's (steps, data) as
    :func:`regular_chunks` reads them, when already read (by a
    :class:`~granwaves.bins_follower.BinsFollower` during the run).
    """
    if parsed is None:
        try:
            text = Path(path).read_text()
        except FileNotFoundError:
            raise InputError(f"bins file {path} does not exist") from None
        parsed = regular_chunks(text)
        if parsed is None:  # anything unusual: the line-by-line reader finds and names it
            parsed = _chunks_line_by_line(path, text)
    steps, data = parsed
    count = np.rint(data[..., 0]).astype(np.int64)
    with np.errstate(invalid="ignore"):
        vy = np.where(count > 0, data[..., 1], np.nan)
    return {
        "step": np.asarray(steps, dtype=np.int64),
        "time": np.asarray(steps, dtype=float) * dt,
        "count": count,
        "vy": vy,
        "wall_fy": data[..., 2] * count,
        "mass": data[..., 3] * count,
    }


def is_sample_line(line: str) -> bool:
    """A sample's header or bin line: what the fast reader keeps (not blank, no ``#``)."""
    return bool(line.strip()) and not line.startswith("#")


def regular_chunks(text: str) -> tuple[list[int], np.ndarray] | None:
    """The fast reading of a well-formed file (numpy parses the numbers), else None.

    Well-formed: every sample is a three-number header ``step nbins total`` and then
    ``nbins`` lines numbered 1..nbins, all of one width, the file ending in a newline.
    """
    body = [ln for ln in text.split("\n") if is_sample_line(ln)]
    if not body or not text.endswith("\n"):
        return None
    head = body[0].split()
    if len(head) != 3 or not head[1].isdigit() or int(head[1]) < 1:
        return None
    nbins = int(head[1])
    if len(body) % (nbins + 1):
        return None
    headers = [h.split() for h in body[:: nbins + 1]]
    del body[:: nbins + 1]
    if any(len(h) != 3 or h[1] != head[1] or not h[0].isdigit() for h in headers):
        return None
    width = len(body[0].split())
    try:  # a word that is not a number: ValueError (numpy 2), a short array (numpy 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            values = np.fromstring("\n".join(body), sep=" ")
    except ValueError:
        return None
    if width < 3 or values.size != len(body) * width:
        return None
    rows = values.reshape(len(headers), nbins, width)
    if not np.array_equal(rows[..., 0], np.broadcast_to(np.arange(1, nbins + 1), rows.shape[:2])):
        return None  # a line with a missing and one with an extra value
    return [int(h[0]) for h in headers], rows[..., 2:]


def _chunks_line_by_line(path: str | Path, text: str) -> tuple[list[int], np.ndarray]:
    """The careful reading: the first irregular line is an InputError naming it."""
    rows: list[list[float]] = []
    steps: list[int] = []
    nbins = None
    width = None
    lineno = 0
    for lineno, line in enumerate(text.splitlines(keepends=True), 1):
        if line.startswith("#"):
            continue
        parts = line.split()
        if not parts:
            continue
        try:
            if len(parts) == 3:
                _check_sample_complete(path, steps, len(rows), nbins, lineno)
                steps.append(int(parts[0]))
                nbins = int(parts[1])
                continue
            values = [float(v) for v in parts[2:]]
        except ValueError:
            raise InputError(
                f"bins file {path} line {lineno}: a value that is not a number (truncated?)"
            ) from None
        if nbins is None:
            raise InputError(f"bins file {path} line {lineno}: a bin line before any sample")
        width = len(values) if width is None else width
        if len(values) != width or not line.endswith("\n"):
            raise InputError(
                f"bins file {path} line {lineno}: a cut bin line "
                f"({len(values) + 2} columns, expected {width + 2}; truncated?)"
            )
        rows.append(values)
    if nbins is None:
        raise InputError(f"bins file {path} holds no samples")
    _check_sample_complete(path, steps, len(rows), nbins, lineno + 1)
    return steps, np.asarray(rows, dtype=float).reshape(len(steps), nbins, -1)


def _check_sample_complete(path, steps: list[int], nrows: int, nbins, lineno: int) -> None:
    """Every sample so far must have the bin lines its header announced."""
    if steps and nrows != len(steps) * nbins:
        have = nrows - (len(steps) - 1) * nbins
        raise InputError(
            f"bins file {path}: the sample at step {steps[-1]} (ending before line {lineno}) "
            f"has {have} of {nbins} bin lines (truncated?)"
        )


def read_outflow_file(path: str | Path) -> dict[str, np.ndarray]:
    """Parse ``outflow.dat`` (``fix ave/time``): ``step``, ``n_in``, ``n_out`` per sample."""
    rows = []
    try:
        with open(path) as fh:
            for line in fh:
                if line.startswith("#") or not line.strip():
                    continue
                rows.append([float(v) for v in line.split()[:3]])
    except FileNotFoundError:
        raise InputError(f"outflow file {path} does not exist") from None
    except ValueError:
        raise InputError(f"outflow file {path} has a value that is not a number") from None
    if any(len(r) != 3 for r in rows):
        raise InputError(f"outflow file {path} must have the columns step n_in n_out")
    data = np.asarray(rows, dtype=float).reshape(-1, 3)
    return {
        "step": data[:, 0].astype(np.int64),
        "n_in": np.rint(data[:, 1]).astype(np.int64),
        "n_out": np.rint(data[:, 2]).astype(np.int64),
    }


def outflow_at(steps: np.ndarray, directory: str | Path, periodic: bool) -> np.ndarray:
    """Cumulative outflow at each sampled step: zeros for a periodic run, else read
    from the run's ``outflow.dat``, which must hold every sampled step."""
    if periodic:
        return np.zeros(len(steps), dtype=np.int64)
    path = Path(directory) / OUTFLOW_FILE
    log = read_outflow_file(path)
    row = {int(s): k for k, s in enumerate(log["step"])}
    missing = [int(s) for s in steps if int(s) not in row]
    if missing:
        raise InputError(
            f"outflow file {path} lacks the samples at steps {missing[:3]}"
            f"{' ...' if len(missing) > 3 else ''}; an open-bottomed run logs every sample"
        )
    return log["n_out"][[row[int(s)] for s in steps]]


def fields_from_chunks(
    path: str | Path,
    scenario: ScenarioModel,
    parsed: tuple[list[int], np.ndarray] | None = None,
) -> Fields:
    """The run's ``fields.npz`` content from the in-run bins file (and, for an open
    bottom, from the outflow log next to it); ``parsed`` as in :func:`read_chunk_file`."""
    geom, run = scenario.geometry, scenario.run
    edges = geom.bin_edges(run.bin_height)
    chunks = read_chunk_file(path, run.dt, parsed)
    if chunks["count"].shape[1] != len(edges) - 1:
        raise InputError(
            f"bins file {path} has {chunks['count'].shape[1]} bins, the spec {len(edges) - 1}"
        )
    nt, promised = len(chunks["step"]), run.samples  # steps 0, sample_every, ... run.steps
    if nt != promised:
        last = int(chunks["step"][-1])
        raise InputError(
            f"bins file {path} has {nt} samples (last at step {last}), the deck writes "
            f"{promised} (run.steps={run.steps}, "
            f"sample_every={run.sample_every}): truncated or from another run"
        )
    return Fields(
        time=chunks["time"],
        edges=edges,
        count=chunks["count"],
        vy=chunks["vy"],
        area=geom.bin_areas(edges),
        length=geom.length,
        periodic=geom.periodic,
        wall_fy=chunks["wall_fy"],
        mass=chunks["mass"],
        gravity=float(run.gravity),
        source=str(path),
        extra={
            "step": chunks["step"],
            "outflow": outflow_at(chunks["step"], Path(path).parent, geom.periodic),
            **solid_fraction(chunks["mass"], geom.bin_areas(edges), scenario),
        },
    )


def solid_fraction(mass: np.ndarray, volumes: np.ndarray, scenario: ScenarioModel) -> dict:
    """3-d (spheres of m = 4/3 rho pi r^3): ``solid_fraction`` (nt, nb), the packing
    fraction of each slice, sum of 4/3 pi r^3 over the slice volume = mass / (rho V).
    Nothing in 2-d (there ``area`` is an area and count / area the paper's density)."""
    if scenario.geometry.dimension != 3:
        return {}
    return {"solid_fraction": mass / (scenario.particles.density * volumes[None, :])}
