"""The 3-d conical hopper (issue 25): one small open discharge through LAMMPS (300
spheres, D0 = 5 d, 0.24 s; about 2 s): every sphere of every frame inside the cone or
at rest on its own parking slot, the particles conserved between the slices and the
outflow, and a discharge rate that is steady and positive (its exponent is the
workflows' business: workflows/beverloo_cone.toml); the deck read back by its oracle,
and the periodic cone refused (exit 2)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import granwaves

from granwaves import scenario
from granwaves.analysis.beverloo import discharge_rate
from granwaves.binsfile import read_outflow_file
from granwaves.deck import build_model, render
from granwaves.deck.reader import parking_of, parse
from granwaves.dumpbins import read_dump
from granwaves.fields import Fields
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing

CONE = """
[geometry]
kind = "hopper"
dimension = 3
length = 3.0
width = 1.0
half_angle_deg = 20.0
boundary = "open"

[particles]
count = 300
radius_mean = 0.1
radius_sd = 0.005
density = 2.5
mass = "sphere"
init = "lattice"

[run]
dt = 2.0e-5
steps = 12000
sample_every = 200
bin_height = 0.3
dump = true
"""


@pytest.fixture(scope="module")
def cone_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("cone")
    (root / "cone.toml").write_text(CONE)
    out = root / "run"
    granwaves("run", root / "cone.toml", "-o", out, "--quiet", check=True)
    return out


def _model(out) -> tuple[ScenarioModel, object]:
    model = ScenarioModel.from_spec(scenario.load(out / "spec.toml"))
    return model, build_model(model, make_packing(model))


def test_every_sphere_is_in_the_cone_or_on_its_slot(cone_run):
    """In every frame a sphere is either inside the cone (0 < y < L, its wall distance at
    least minus the run's wall-overlap bound) or parked at rest on slot k = id - 1 of
    the 3-d lot (x, z layers above y_out); the parked ones are outflow.dat's n_out and
    the rest the slices' count."""
    model, deck = _model(cone_run)
    g, park = model.geometry, deck.parking
    d = read_dump(cone_run / "dump.lammpstrj")
    log = read_outflow_file(cone_run / "outflow.dat")
    f = Fields.load(cone_run / "fields.npz")
    record = json.loads((cone_run / "manifest.json").read_text())["max_overlap_over_diameter"]
    bound = record["wall"] * 2 * model.particles.radius_mean
    k = d["id"][0].astype(int) - 1
    slot = np.column_stack(
        [
            park.x0 + (k % park.cols) * park.pitch,
            park.y0 + (k // (park.cols * park.zcols)) * park.pitch,
            park.z0 + ((k // park.cols) % park.zcols) * park.pitch,
        ]
    )
    for i in range(len(d["step"])):
        x = np.column_stack([d["x"][i], d["y"][i], d["z"][i]])
        parked = x[:, 1] >= park.y_out
        np.testing.assert_allclose(x[parked], slot[parked], rtol=0, atol=1e-8)
        assert (d["vy"][i][parked] == 0).all()
        inside = x[~parked]
        assert ((inside[:, 1] > 0) & (inside[:, 1] < g.length)).all()
        gap = g.wall_distance(inside) - d["radius"][i][~parked]
        assert gap.min() >= -bound - 1e-9, (i, gap.min(), bound)
        assert parked.sum() == log["n_out"][i] == f.extra["outflow"][i]
        assert f.count[i].sum() + parked.sum() == 300
    assert log["n_out"][-1] > 100  # it discharged


def test_the_discharge_is_steady_and_positive(cone_run):
    """The outflow while 10-50 % have left grows linearly: the two halves' slopes agree
    with the window's to 25 %, and the rate is positive and not clogged."""
    f = Fields.load(cone_run / "fields.npz")
    rate = discharge_rate(f.time, f.extra["outflow"], 300)
    assert rate.usable and rate.steady, rate
    assert rate.rate > 100.0 and rate.samples >= 10  # spheres per second


def test_the_deck_oracle_reads_the_cone(cone_run):
    """parse(render(m)) finds the cone's wall (opening, angle), its bins over [0, L) and
    the 3-d parking rule of the model; the deck says what LAMMPS does for the contact
    radius."""
    model, deck = _model(cone_run)
    text = render(deck)
    got = parse(text.input_text, text.data_text)
    assert got.walls == deck.walls and got.walls.style == "cone"
    assert got.bins == deck.bins and got.bins.bound == (0.0, 3.0)
    assert got.parking == parking_of(deck.parking) and deck.parking.zcols > 1
    assert "contact radius -2 R(y_c)" in text.input_text
    assert model.geometry.wall_r_eff(0.1) == pytest.approx(0.1 / 0.9)


def test_a_periodic_cone_is_refused(tmp_path):
    path = tmp_path / "cone.toml"
    path.write_text(CONE.replace('"open"', '"periodic"'))
    proc = granwaves("run", path, "-o", tmp_path / "r", "--quiet")
    assert proc.returncode == 2, proc.stderr
    assert 'geometry.boundary = "periodic" is not available' in proc.stderr
    assert "Traceback" not in proc.stderr
