"""A run's ``dump.lammpstrj`` read in blocks of frames by pandas' C parser, for the
coarse-graining (issue 26, item 1: the coarse-graining's cost).

MDAnalysis's LAMMPSDUMP reader (:func:`granwaves.dumpbins.open_dump`, the reader every
other analysis uses) parses the text line by line in Python: 6 ms a frame of 225 discs,
5.7 s of the 7.5 s that coarse-graining the default run took. Here the whole block is one
``pandas.read_csv`` call (lines starting with ``I``, the ``ITEM:`` headers, skipped as
comments; only the columns asked for converted): 0.2 ms a frame, every column in double
precision and in the file's own coordinates (MDAnalysis keeps float32 and shifts x to the
box's origin). Each frame is 5 numeric header rows (timestep, atom count, the three box
bounds) and N atom rows, so a block of F frames is an (F, N + 5, columns) array; a
frame cut short or frames of other atom counts are InputErrors naming the file (as
:func:`granwaves.dumpbins.check_dump_complete` says them for MDAnalysis). Atoms stay in
the file's order (the coarse-grained sums do not depend on it). tests/test_coarse_lammps.py
checks the columns against MDAnalysis's float64 reading (:func:`granwaves.dumpbins.read_dump`)
number for number.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from granwaves.dumpbins import DUMP_HEADER_LINES
from granwaves.errors import InputError

#: numeric header rows of a frame once the ``ITEM:`` lines are dropped
NUMERIC_HEADER_ROWS = 5


@dataclass(frozen=True)
class DumpLayout:
    """The first frame's header: the atom columns and the atom count."""

    columns: tuple[str, ...]
    atoms: int


@dataclass(frozen=True)
class DumpBlock:
    """F consecutive frames: ``step`` (F,), the box's ``x_low`` (F,) and each asked-for
    column as an (F, N) float64 array."""

    step: np.ndarray
    x_low: np.ndarray
    columns: dict[str, np.ndarray]


def dump_layout(path: str | Path) -> DumpLayout:
    """The columns and atom count of the dump's first frame."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"dump file {path} does not exist")
    with path.open() as fh:
        head = [fh.readline() for _ in range(DUMP_HEADER_LINES)]
    if head[0].strip() != "ITEM: TIMESTEP" or not head[-1].startswith("ITEM: ATOMS"):
        raise InputError(f"dump file {path} is not a LAMMPS text dump")
    try:
        atoms = int(head[3])
    except ValueError:
        raise InputError(f"dump file {path}: no atom count on line 4") from None
    return DumpLayout(tuple(head[-1].split()[2:]), atoms)


def read_blocks(path: str | Path, wanted: Sequence[str], frames: int) -> Iterator[DumpBlock]:
    """The dump's frames, ``frames`` at a time, with the columns ``wanted``."""
    path = Path(path)
    layout = dump_layout(path)
    missing = [c for c in wanted if c not in layout.columns]
    if missing:
        raise InputError(f"dump file {path} has no column {', '.join(missing)}")
    _check_ends_with_newline(path)
    n, per_frame = layout.atoms, layout.atoms + NUMERIC_HEADER_ROWS
    index = [layout.columns.index(c) for c in wanted]
    usecols = sorted({0, 1, *index})  # 0, 1: the header rows' numbers (step, count, xlo)
    reader = pd.read_csv(
        path,
        sep=" ",
        header=None,
        names=range(len(layout.columns)),
        usecols=usecols,
        comment="I",
        dtype=np.float64,
        engine="c",
        chunksize=frames * per_frame,
    )
    done = 0
    try:
        for chunk in reader:
            table = chunk.to_numpy()
            counts = table[1::per_frame, 0]  # the count rows, while every frame holds n
            if np.any(counts != n):
                bad = int(np.argmax(counts != n))
                raise InputError(
                    f"dump file {path}: frame {done + bad + 1} holds {counts[bad]:.0f} atoms, "
                    f"the first {n}: coarse-graining needs a fixed atom count"
                )
            whole, rest = divmod(table.shape[0], per_frame)
            if rest:
                raise InputError(
                    f"dump file {path}: frame {done + whole + 1} is cut short ({rest} of "
                    f"its {per_frame} numeric lines; truncated?)"
                )
            table = table.reshape(whole, per_frame, len(usecols))
            atoms = table[:, NUMERIC_HEADER_ROWS:, :]
            yield DumpBlock(
                step=table[:, 0, 0].astype(np.int64),
                x_low=table[:, 2, 0].copy(),
                columns={
                    c: atoms[..., usecols.index(i)] for c, i in zip(wanted, index, strict=True)
                },
            )
            done += whole
    except (ValueError, pd.errors.ParserError) as exc:
        raise InputError(f"dump file {path} cannot be read after frame {done}: {exc}") from None


def _check_ends_with_newline(path: Path) -> None:
    """A dump whose last line is cut (no final newline) is an InputError."""
    with path.open("rb") as fh:
        fh.seek(0, 2)
        if fh.tell() == 0:
            raise InputError(f"dump file {path} is empty")
        fh.seek(-1, 2)
        if fh.read(1) != b"\n":
            raise InputError(f"dump file {path}: its last line is cut (truncated?)")
