"""LIGGGHTS decks, bins conversion and bad input; no LIGGGHTS binary needed."""

from __future__ import annotations

import pytest

from granwaves.errors import InputError
from granwaves.fields import read_chunk_file
from granwaves.liggghts.bins import spatial_to_chunk
from granwaves.liggghts.deck import render_liggghts_deck
from granwaves.packing import make_packing
from granwaves.scenario import load


def _deck(sets):
    spec = load(None, sets)
    return spec, render_liggghts_deck(spec, make_packing(spec))


def test_tube_deck_has_mapped_type_pair_matrices():
    spec, deck = _deck(["run.steps=10"])
    text = deck.input_text
    assert "pair_style      gran model hertz/stiffness tangential no_history" in text
    assert "peratomtypepair 2" in text  # disc type 1, wall type 2
    assert "xplane 0.0" in text and "store_force yes" in text
    assert "@{" not in text
    kn_line = next(ln for ln in text.splitlines() if "property/global kn " in ln)
    vals = [float(v) for v in kn_line.split()[7:]]
    assert vals[0] == pytest.approx(spec["contact"]["kn"] / (0.05**0.5))
    assert vals[1] == pytest.approx(spec["wall"]["kn"] / (0.1**0.5))
    assert "2 atom types" in deck.data_text


def test_radius_classes_give_one_type_per_class():
    _, deck = _deck(["run.radius_classes=3"])
    assert "peratomtypepair 4" in deck.input_text
    assert set(deck.pairs) >= {"1-1", "1-3", "3-3", "1-4", "3-4"}


@pytest.mark.parametrize(
    "sets, key",
    [
        (['run.integrator="gear5"'], "run.integrator"),
        (['geometry.kind="hopper"', "geometry.half_angle_deg=10"], "geometry.kind"),
        (['geometry.boundary="open"'], "geometry.kind"),
    ],
)
def test_unsupported_is_input_error_naming_the_key(sets, key):
    with pytest.raises(InputError, match=key):
        _deck(sets)


def test_spatial_to_chunk_keeps_bins_of_the_tube(tmp_path):
    src = tmp_path / "bins.spatial"
    src.write_text(
        "# Spatial-averaged data\n# Timestep Number-of-bins\n# Bin Coord Ncount vy f m\n"
        "100 3\n 1 0.5 2 -1.5 0.25 0.03\n 2 1.5 0 0 0 0\n 3 2.5 1 4 0 0.02\n"
        "200 3\n 1 0.5 1 -2 0.5 0.03\n 2 1.5 2 3 0 0.03\n 3 2.5 0 0 0 0\n"
    )
    dst = tmp_path / "bins.chunk"
    assert spatial_to_chunk(src, dst, length=2.0, nbins=2) == 2
    got = read_chunk_file(dst, dt=1e-3)
    assert got["count"].tolist() == [[2, 0], [1, 2]]
    assert got["wall_fy"][0, 0] == pytest.approx(0.5)  # per-atom mean x count
    assert got["mass"][1, 1] == pytest.approx(0.06)
    assert got["time"].tolist() == pytest.approx([0.1, 0.2])


def test_missing_binary_is_input_error_with_install_line(monkeypatch, tmp_path):
    from granwaves.engines import get_engine

    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("GRANWAVES_LIGGGHTS", raising=False)
    with pytest.raises(InputError, match="apt-get install liggghts"):
        get_engine("liggghts")
    monkeypatch.setenv("GRANWAVES_LIGGGHTS", str(tmp_path / "nope"))
    with pytest.raises(InputError, match="GRANWAVES_LIGGGHTS"):
        get_engine("liggghts")
