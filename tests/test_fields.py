"""fields.npz round trip, bad files, and the bin rule shared by both binning routes."""

from __future__ import annotations

import numpy as np
import pytest

from granwaves.binsfile import read_chunk_file
from granwaves.errors import InputError
from granwaves.fields import Fields, bin_index


def _fields():
    rng = np.random.default_rng(0)
    count = rng.integers(0, 30, (20, 15))
    vy = np.where(count > 0, rng.normal(-30, 5, count.shape), np.nan)
    return Fields(
        np.arange(20) * 5e-3,
        np.linspace(0, 15, 16),
        count,
        vy,
        np.ones(15),
        15.0,
        True,
        gravity=981.0,
    )


def test_round_trip(tmp_path):
    f = _fields()
    f.save(tmp_path / "fields.npz")
    g = Fields.load(tmp_path / "fields.npz")
    assert np.array_equal(f.count, g.count) and np.array_equal(f.vy, g.vy, equal_nan=True)
    assert g.length == 15.0 and g.periodic is True and g.gravity == 981.0
    assert np.array_equal(g.density, f.count)


def test_missing_key_truncated_and_absent(tmp_path):
    np.savez(tmp_path / "partial.npz", time=np.zeros(3))
    with pytest.raises(InputError, match="missing key.*edges"):
        Fields.load(tmp_path / "partial.npz")
    _fields().save(tmp_path / "f.npz")
    data = (tmp_path / "f.npz").read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="cut.npz"):
        Fields.load(tmp_path / "cut.npz")
    with pytest.raises(InputError, match="none.npz"):
        Fields.load(tmp_path / "none.npz")


def test_bin_index_wraps_periodic_and_flags_outside():
    edges = np.linspace(0, 15, 16)
    y = np.array([-0.25, 0.0, 0.999, 1.0, 14.999, 15.0, 15.5])
    assert bin_index(y, edges, 15.0, True).tolist() == [14, 0, 0, 1, 14, 0, 0]
    assert bin_index(y, edges, 15.0, False).tolist() == [-1, 0, 0, 1, 14, -1, -1]


def test_chunk_file_sums_and_empty_bins(tmp_path):
    path = tmp_path / "bins.chunk"
    path.write_text(
        "# header\n# Timestep Number-of-chunks Total-count\n# Chunk Coord1 Ncount vy f m\n"
        "0 2 3\n  1 0.5 2 -10 4 0.5\n  2 1.5 1 -20 1 0.25\n"
        "100 2 3\n  1 0.5 3 -5 2 0.5\n  2 1.5 0 0 0 0\n"
    )
    c = read_chunk_file(path, dt=1e-4)
    assert c["count"].tolist() == [[2, 1], [3, 0]]
    assert c["time"].tolist() == [0.0, 0.01]
    assert np.isnan(c["vy"][1, 1]) and c["vy"][0, 0] == -10
    assert c["wall_fy"].tolist() == [[8, 1], [6, 0]]
    assert c["mass"].tolist() == [[1.0, 0.25], [1.5, 0.0]]
