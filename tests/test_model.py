"""The typed scenario model (granwaves.model): built once from the resolved spec, it holds
every key of the schema, and gives the spec back key for key (what spec.toml records)."""

from __future__ import annotations

from dataclasses import FrozenInstanceError

import pytest

from granwaves import scenario
from granwaves.model import ScenarioModel
from granwaves.model.schema import DEFAULTS

SETS = [
    [],
    ['geometry.kind="hopper"', "geometry.half_angle_deg=10.0", 'geometry.boundary="open"'],
    ['particles.mass="sphere"', "run.dt=2e-5", "run.radius_classes=3", "contact.mu=0.5"],
    ['wall.tangential="paper"', "run.dt_from_contact=true", "run.overlap_every=1"],
]


@pytest.mark.parametrize("sets", SETS)
def test_model_round_trips_the_resolved_spec(sets):
    spec = scenario.load(None, sets)
    model = ScenarioModel.from_spec(spec)
    back = model.to_spec()
    assert back == spec
    assert [list(t) for t in back.values()] == [list(t) for t in DEFAULTS.values()]
    assert scenario.spec_hash(back) == scenario.spec_hash(spec)
    assert model.defaulted == frozenset()  # a resolved spec has every key


def test_model_sections_are_the_schema_and_take_its_defaults():
    model = ScenarioModel.from_spec({})  # a spec.toml without any key: every default
    assert model.to_spec() == DEFAULTS
    assert model.geometry.periodic and model.particles.mass == "disc"
    assert len(model.defaulted) == sum(len(t) for t in DEFAULTS.values())
    assert type(model.geometry).__name__ == "Tube"
    hopper = ScenarioModel.from_spec({"geometry": {"kind": "hopper", "half_angle_deg": 10.0}})
    assert hopper.geometry.half_angle_deg == 10.0 and hopper.geometry.has_lid
    with pytest.raises(FrozenInstanceError):
        model.run.dt = 1.0  # type: ignore[misc]


def test_with_count_is_the_file_start_as_run():
    model = ScenarioModel.from_spec(scenario.load(None))
    assert model.with_count(225) is model
    fewer = model.with_count(100)
    assert fewer.particles.count == 100 and fewer.to_spec()["run"] == model.to_spec()["run"]
