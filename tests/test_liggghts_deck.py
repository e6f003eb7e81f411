"""LIGGGHTS decks, bins conversion and bad input; no LIGGGHTS binary needed."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from granwaves.binsfile import read_chunk_file
from granwaves.errors import InputError
from granwaves.liggghts.bins import spatial_to_chunk
from granwaves.liggghts.deck import render_liggghts_deck
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing
from granwaves.scenario import load


def _deck(sets):
    spec = load(None, sets)
    return spec, render_liggghts_deck(
        ScenarioModel.from_spec(spec), make_packing(ScenarioModel.from_spec(spec))
    )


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
    ],
)
def test_unsupported_is_input_error_naming_the_key(sets, key):
    with pytest.raises(InputError, match=key):
        _deck(sets)


def _stl_segments(text: str) -> list[float]:
    """The distinct (x, y) of an STL strip's vertices (they repeat over z), sorted and
    flattened: x0, y0, x1, y1."""
    pts = {
        (round(float(v[1]), 12), round(float(v[2]), 12))
        for v in (ln.split() for ln in text.splitlines())
        if v and v[0] == "vertex"
    }
    return [c for p in sorted(pts) for c in p]


HOPPER = ['geometry.kind="hopper"', "geometry.half_angle_deg=10", "geometry.length=6.0"]
HOPPER += ["particles.count=60", "run.steps=1000"]


def test_periodic_hopper_walls_and_lid_are_meshes_on_the_paper_lines():
    spec, deck = _deck(HOPPER)
    t, w0, length = math.tan(math.radians(10.0)), spec["geometry"]["width"], 6.0
    files = deck.extra_files
    assert set(files) == {"wall_left.stl", "wall_right.stl", "lid_left.stl", "lid_right.stl"}
    assert _stl_segments(files["wall_left.stl"]) == pytest.approx([-length * t, length, 0, 0])
    assert _stl_segments(files["wall_right.stl"]) == pytest.approx(
        [w0, 0.0, w0 + length * t, length]
    )
    xl, yl, xr, yr = _stl_segments(files["lid_left.stl"])
    assert yl == yr == length and xr == 0.0 and xl < -length * t  # over the shoulder
    xl, yl, xr, yr = _stl_segments(files["lid_right.stl"])
    assert yl == yr == length and xl == w0 and xr > w0 + length * t
    text = deck.input_text
    assert "mesh n_meshes 4 meshes wall_left wall_right lid_left lid_right" in text
    assert (
        "primitive type" not in text and "@{" not in text and "run             ${steps}\n" in text
    )
    # the mesh neighbour list needs a z box as thick as the box is long (L = 6 here)
    assert "-3.0 3.0 zlo zhi" in deck.data_text


def test_open_hopper_parks_every_few_steps_and_logs_outflow():
    spec, deck = _deck([*HOPPER, 'geometry.boundary="open"'])
    assert set(deck.extra_files) == {"wall_left.stl", "wall_right.stl"}  # no lid
    text = deck.input_text
    assert "file outflow.dat" in text
    assert 'set region gone x v_slot_x y v_slot_y vx 0.0 vy 0.0"' in text
    every = int(next(ln.split()[3] for ln in text.splitlines() if "park_every  " in ln))
    assert 1 <= every <= 10 and 1000 % every == 0 and spec["run"]["sample_every"] % every == 0
    # the box holds the hopper, the free space above it and the parking lot
    y_hi = float(next(ln.split()[1] for ln in deck.data_text.splitlines() if "ylo yhi" in ln))
    assert y_hi > 2 * 6.0


def test_park_every_keeps_the_fall_inside_the_empty_band():
    from granwaves.liggghts.deck import park_every

    table = {"steps": 1000, "sample_every": 100, "dt": 5e-5, "gravity": 981.0}
    run = ScenarioModel.from_spec({"run": table}).run
    m = park_every(run, fall_room=1.0, length=30.0)
    assert m == 10  # 2 sqrt(2 g L) * 10 dt = 0.24 cm < 0.5 cm
    assert park_every(run, fall_room=0.1, length=30.0) == 2  # 2 steps fall 0.049 cm
    assert park_every(replace(run, sample_every=7), fall_room=1.0, length=30.0) == 1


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


def test_progress_reads_the_last_thermo_line_of_a_growing_log(tmp_path):
    from granwaves.liggghts.engine import last_thermo_step

    log = tmp_path / "log.lammps"
    assert last_thermo_step(log) is None  # not written yet
    log.write_text("LIGGGHTS (Version x)\nStep Atoms KinEng \n       0      225    1.5e+05 \n")
    assert last_thermo_step(log) == 0
    with log.open("a") as fh:
        fh.write("   10000      225    3.25e+05 \n   20000      225    3.1e+05 \n")
        fh.write("Loop time of 4.7 on 1 procs for 20000 steps with 225 atoms\n")
    assert last_thermo_step(log) == 20000
