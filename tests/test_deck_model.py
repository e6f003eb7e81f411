"""The deck model against its rendering: ``parse(render(m)) == m`` on every workflow.

The reader (:mod:`granwaves.deck.reader`) reads ``deck.lmp`` and ``particles.data`` with
LAMMPS's own rules; what it finds must be the model both engines run, for every
workflow's base scenario and every point of every sweep file.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from granwaves import scenario
from granwaves.deck import build_model, render
from granwaves.deck.reader import parking_of, parse
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing
from granwaves.runner import prepare
from granwaves.sweep.plan import load_plan

WORKFLOWS = Path(__file__).resolve().parent.parent / "workflows"


def _deck_shape(spec: dict) -> str:
    """What decides a deck's structure: every key but the seed, the start's agitation, the
    density, the width (the Beverloo sweeps' openings) and the time step it sets
    (run.dt_from_contact: dt, steps, sample_every), which change numbers in the deck,
    never its commands or layout."""
    import json

    p = {k: v for k, v in spec["particles"].items() if k not in ("seed", "init_velocity_sd")}
    p.pop("density")
    run = {k: v for k, v in spec["run"].items() if k not in ("dt", "steps", "sample_every")}
    g = {k: v for k, v in spec["geometry"].items() if k != "width"}
    return json.dumps(
        {**spec, "geometry": g, "particles": p, "run": run}, sort_keys=True, default=str
    )


def _specs():
    for path in sorted(WORKFLOWS.glob("*.toml")):
        table = scenario.read_toml(path)
        if "target" in table:  # a calibration targets file (granwaves calibrate), no scenario
            continue
        if "base" in table:
            seen = set()
            for k, point in enumerate(load_plan(path)):
                shape = _deck_shape(point.spec)
                if shape not in seen:  # the calibration grids repeat a deck ~100 times
                    seen.add(shape)
                    yield f"{path.stem}[{k}]", point.spec
        else:
            yield path.stem, scenario.load(path)
    for k in (1, 3):  # radius classes on the tube and on the lid of the periodic hopper
        yield (
            f"tube_classes{k}",
            scenario.load(WORKFLOWS / "tube.toml", [f"run.radius_classes={k}"]),
        )
        hopper = scenario.load(WORKFLOWS / "hopper.toml", [f"run.radius_classes={k}"])
        yield f"hopper_classes{k}", hopper
    sphere = ['particles.mass="sphere"', "particles.density=2.5", "run.dt=2e-5"]
    yield "tube_sphere", scenario.load(WORKFLOWS / "tube.toml", sphere)
    yield "open_hopper_sphere", scenario.load(WORKFLOWS / "open_hopper.toml", sphere)
    linear = ['contact.normal="linear"', "contact.kn=1e5", "wall.kn=1e5", "run.radius_classes=3"]
    yield "hopper_linear_classes3", scenario.load(WORKFLOWS / "hopper.toml", linear)
    pipe = ["geometry.dimension=3", "particles.count=60", "run.dump=true", "run.dt=2e-5"]
    yield "pipe3d", scenario.load(WORKFLOWS / "tube.toml", [*pipe, *sphere])


CASES = dict(_specs())


@pytest.mark.parametrize("name", list(CASES))
def test_reader_finds_the_model_in_its_rendering(name):
    spec = CASES[name]
    model = build_model(ScenarioModel.from_spec(spec), make_packing(ScenarioModel.from_spec(spec)))
    deck = render(model)
    got = parse(deck.input_text, deck.data_text)
    assert got.box == model.box
    assert got.walls == model.walls
    assert got.bins == model.bins
    assert got.dump == model.dump
    assert got.parking == parking_of(model.parking)
    assert np.array_equal(got.types, model.particles.types)
    assert got.pair_k_N == model.contacts.pair_k_N
    assert got.wall_k_N == model.contacts.wall_k_N
    assert got.mass_convention == model.particles.mass_convention == spec["particles"]["mass"]
    assert got.density == model.particles.density


def test_prepare_does_not_change_the_spec(tmp_path):
    """A ``file`` start decides the count: the run's spec records it, the caller's is kept."""
    spec = scenario.load(WORKFLOWS / "tube.toml", ["run.steps=10"])
    packing = make_packing(ScenarioModel.from_spec(spec))
    csv = tmp_path / "start.csv"
    table = np.column_stack([packing.x, packing.v, packing.radius])[:100]
    rows = ["x,y,vx,vy,radius"] + [",".join(repr(float(c)) for c in row) for row in table]
    csv.write_text("\n".join(rows) + "\n")
    spec = scenario.load(
        WORKFLOWS / "tube.toml", ['particles.init="file"', f'particles.init_file="{csv}"']
    )
    before = copy.deepcopy(spec)
    prepared = prepare(spec, "lammps")
    assert spec == before
    assert prepared.spec["particles"]["count"] == prepared.packing.count == 100
    assert build_model(prepared.scenario, prepared.packing).particles.count == 100


def test_the_decks_dimension_lines_come_from_the_geometry():
    """``dimension``, the ``boundary`` flags (deck line and the box's dump form), the 2-d
    commands and the overlap record's eigenvalue are the geometry's space template's:
    the 2-d tube has plane.lmp's, the 3-d pipe space3d.lmp's (no enforce2d, the 3x3
    eigenvalue of the pair virial, z padded like x in the data file's box)."""
    model = ScenarioModel.from_spec(scenario.load(WORKFLOWS / "tube.toml"))
    text = render(build_model(model, make_packing(model))).input_text
    assert "\ndimension       2\n" in text and "\nfix             plane all enforce2d\n" in text
    assert "\nboundary        f p p           # x bounded by walls" in text
    assert "c_pair_virial[5]" not in text
    sets = ["geometry.dimension=3", 'particles.mass="sphere"', "particles.count=40"]
    pipe = ScenarioModel.from_spec(scenario.load(None, [*sets, "run.dt=2e-5"]))
    deck = build_model(pipe, make_packing(pipe))
    other = render(deck).input_text
    assert deck.box.boundary == "ff pp ff" and deck.box.z == deck.box.x
    assert "\ndimension       3\n" in other and "fix             plane" not in other
    assert "\nboundary        f p f  " in other
    assert "region          pipe cylinder y " in other and "c_pair_virial[6]" in other
