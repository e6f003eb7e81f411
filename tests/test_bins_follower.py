"""The bins file read while it is written gives what the whole file gives, or hands over."""

from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest

from granwaves.bins_follower import BinsFollower
from granwaves.binsfile import read_chunk_file, regular_chunks
from granwaves.model import ScenarioModel


def _write_in_pieces(path, text: str, cuts: list[int], pause: float) -> threading.Thread:
    """Append ``text`` to ``path`` in pieces cut at ``cuts`` (mid-line too), as LAMMPS's
    buffered writes would, ``pause`` seconds apart."""

    def write() -> None:
        with open(path, "w") as fh:
            start = 0
            for cut in [*cuts, len(text)]:
                fh.write(text[start:cut])
                fh.flush()
                start = cut
                time.sleep(pause)

    thread = threading.Thread(target=write)
    thread.start()
    return thread


def _cuts(text: str, n: int) -> list[int]:
    return [len(text) * k // n + 7 for k in range(1, n)]  # +7: inside lines


def test_followed_while_written_equals_the_whole_file(tmp_path, short_tube_run):
    text = (short_tube_run / "bins.chunk").read_text()
    path = tmp_path / "bins.chunk"
    follower = BinsFollower(path, poll_s=0.005).start()
    _write_in_pieces(path, text, _cuts(text, 25), pause=0.01).join()
    got = follower.finish()
    assert got is not None
    assert len(follower._blocks) > 1  # it did read while the file grew
    steps, data = regular_chunks(text)
    assert got[0] == steps and np.array_equal(got[1], data)
    whole = read_chunk_file(path, dt=1e-4)
    fed = read_chunk_file(path, dt=1e-4, parsed=got)
    for key in whole:
        assert np.array_equal(whole[key], fed[key], equal_nan=True), key


@pytest.mark.parametrize("damage", ["cut_line", "garbled", "no_final_newline", "replaced"])
def test_anything_unusual_is_left_to_the_whole_file_reader(tmp_path, short_tube_run, damage):
    text = (short_tube_run / "bins.chunk").read_text()
    lines = text.splitlines(keepends=True)
    k = len(lines) // 2
    path = tmp_path / "bins.chunk"
    if damage == "cut_line":
        text = "".join(lines[:k] + [lines[k][:5] + "\n"] + lines[k + 1 :])
    elif damage == "garbled":
        text = "".join(lines[:k] + [lines[k].replace(" ", " x ", 1)] + lines[k + 1 :])
    elif damage == "no_final_newline":
        text = text.rstrip("\n")
    follower = BinsFollower(path, poll_s=0.005).start()
    _write_in_pieces(path, text, _cuts(text, 10), pause=0.01).join()
    if damage == "replaced":  # a writer that renames a new file over the old one
        other = tmp_path / "other.chunk"
        other.write_text(text)
        os.replace(other, path)
    assert follower.finish() is None


def test_a_file_that_never_appears_is_left_to_the_reader(tmp_path):
    follower = BinsFollower(tmp_path / "bins.chunk", poll_s=0.005).start()
    time.sleep(0.02)
    assert follower.finish() is None


def test_a_runs_fields_equal_the_finished_bins_file_read_whole(short_tube_run):
    """What the run saved (its bins followed during the run) is the file read after."""
    import tomllib

    from granwaves.binsfile import fields_from_chunks
    from granwaves.fields import Fields

    spec = tomllib.loads((short_tube_run / "spec.toml").read_text())
    saved = Fields.load(short_tube_run / "fields.npz").to_npz_dict()
    again = fields_from_chunks(
        short_tube_run / "bins.chunk", ScenarioModel.from_spec(spec)
    ).to_npz_dict()
    assert saved.keys() == again.keys()
    for key in saved:
        assert np.array_equal(saved[key], again[key], equal_nan=True), key
