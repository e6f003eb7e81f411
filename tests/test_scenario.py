"""Scenario schema: the paper's defaults, overrides and every kind of bad input."""

from __future__ import annotations

import math

import pytest
from conftest import granwaves

from granwaves import scenario
from granwaves.contact import hertz_contact_time
from granwaves.errors import InputError


def test_defaults_are_the_papers_tube():
    s = scenario.default_spec()
    assert s["geometry"] == {
        "kind": "tube",
        "length": 15.0,
        "width": 1.0,
        "half_angle_deg": 0.0,
        "boundary": "periodic",
        "dimension": 2,
    }
    p = s["particles"]
    assert (p["count"], p["radius_mean"], p["radius_sd"]) == (225, 0.1, 0.02)
    paper_law = {"kn": 1e6, "kt": 1e4, "gamma_n": 500.0, "gamma_t": 500.0, "mu": 0.0}
    # issue 21's key, issue 22's normal law (the paper's Hertz), issue 25's contact model
    assert s["contact"] == {
        **paper_law,
        "tangential": "lammps",
        "normal": "hertz",
        "model": "paper",
    }
    assert s["wall"]["kn"] == 5e6
    r = s["run"]
    assert (r["dt"], r["gravity"], r["sample_every"], r["bin_height"]) == (5e-5, 981.0, 100, 1.0)
    assert r["rotation"] is False
    scenario.validate(s)  # the paper's dt passes the contact-time check


def test_workflow_tube_equals_defaults(tube_spec_file):
    assert scenario.load(tube_spec_file) == scenario.load(None)


def test_set_overrides_any_key():
    s = scenario.load(None, ["particles.count=337", "run.dump=false", 'particles.init="lattice"'])
    assert s["particles"]["count"] == 337
    assert s["run"]["dump"] is False
    assert s["particles"]["init"] == "lattice"
    s = scenario.load(None, ["run.dt=2.5e-5", "geometry.length=30"])
    assert s["run"]["dt"] == 2.5e-5 and s["geometry"]["length"] == 30.0


@pytest.mark.parametrize(
    "sets, key",
    [
        (["particles.colour=3"], "particles.colour"),
        (["bogus.key=3"], "bogus"),
        (["particles.count=0"], "particles.count"),
        (["particles.count=2.5"], "particles.count"),
        (['particles.count="many"'], "particles.count"),
        (["particles.radius_sd=-0.01"], "particles.radius_sd"),
        (["contact.kn=0"], "contact.kn"),
        (["wall.mu=-1"], "wall.mu"),
        (["run.sample_every=0"], "run.sample_every"),
        (["run.dump=3"], "run.dump"),
        (['geometry.kind="sphere"'], "geometry.kind"),
        (["geometry.width=0.3"], "geometry.width"),
        (["geometry.half_angle_deg=5"], "geometry.half_angle_deg"),
        (['particles.init="file"'], "particles.init_file"),
        (['particles.init="file"', 'particles.init_file="/nonexistent.csv"'], "init_file"),
        (["run.bin_height=40"], "run.bin_height"),
        (["contact.gamma_n=0"], "contact.gamma_t"),
        (["run.dt=1e-3"], "run.dt"),
        (["nodot=1"], "section.key"),
    ],
)
def test_bad_values_name_the_key(sets, key):
    with pytest.raises(InputError, match=key.replace(".", r"\.")):
        scenario.load(None, sets)


def test_dt_check_uses_hertz_contact_time_and_suggests_a_value():
    with pytest.raises(InputError) as err:
        scenario.load(None, ["run.dt=2e-4"])
    msg = str(err.value)
    suggested = float(msg.rsplit("run.dt=", 1)[1])
    assert suggested < 2e-4
    scenario.load(None, [f"run.dt={suggested}"])  # the suggestion itself passes
    # The limit is a tenth of the wall contact time of a mean disc at free-fall speed.
    mass = math.pi * 0.1**2
    t_c = hertz_contact_time(5e6, mass, math.sqrt(2 * 981 * 15))
    assert 0.1 * t_c * 0.9 < suggested <= 0.1 * t_c


def test_malformed_and_missing_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[geometry\nlength = ")
    with pytest.raises(InputError, match="bad.toml"):
        scenario.load(bad)
    with pytest.raises(InputError, match="nope.toml"):
        scenario.load(tmp_path / "nope.toml")


def test_init_file_relative_to_scenario(tmp_path):
    (tmp_path / "start.csv").write_text("x,y,vx,vy,radius\n0.5,1.0,0,0,0.1\n")
    spec = tmp_path / "s.toml"
    spec.write_text('[particles]\ninit = "file"\ninit_file = "start.csv"\n')
    s = scenario.load(spec)
    assert s["particles"]["init_file"] == str(tmp_path / "start.csv")


def test_spec_hash_and_toml_round_trip(tmp_path):
    s = scenario.load(None, ["particles.seed=7"])
    path = tmp_path / "spec.toml"
    path.write_text(scenario.to_toml(s))
    again = scenario.load(path)
    assert again == s
    assert scenario.spec_hash(again) == scenario.spec_hash(s)
    assert scenario.spec_hash(scenario.load(None)) != scenario.spec_hash(s)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--set", "particles.count=-3"], "particles.count"),
        (["--set", "contact.bogus=1"], "contact.bogus"),
        (["--set", "run.dt=0.01"], "run.dt"),
        (["--engine", "gromacs"], "engine"),
    ],
)
def test_cli_bad_input_exit_2_no_traceback_no_run_dir(tmp_path, tube_spec_file, args, needle):
    out = tmp_path / "run"
    proc = granwaves("run", tube_spec_file, "-o", out, *args)
    assert proc.returncode == 2, proc.stderr
    assert needle in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()


def test_cli_missing_and_malformed_spec(tmp_path):
    proc = granwaves("run", tmp_path / "missing.toml")
    assert proc.returncode == 2 and "missing.toml" in proc.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("this is = = not toml")
    proc = granwaves("run", bad)
    assert proc.returncode == 2 and "bad.toml" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_dt_from_contact_gives_the_papers_dt_and_keeps_durations():
    base = scenario.load(None)
    auto = scenario.load(None, ["run.dt_from_contact=true"])
    assert auto["run"]["dt"] == pytest.approx(5e-5, rel=2e-3)  # gamma_n = 500: the paper's
    assert auto["run"]["dt_from_contact"] is False  # applied: the resolved spec is explicit
    hard = scenario.load(
        None, ["run.dt_from_contact=true", "contact.gamma_n=3000", "wall.gamma_n=3000"]
    )
    dt = hard["run"]["dt"]
    assert 5e-6 < dt < 2e-5  # the paper used 1e-5 at gamma_n = 3e3
    # the same flow time and sampling interval as the written dt = 5e-5 gives
    for s in (base, hard):
        assert s["run"]["steps"] * s["run"]["dt"] == pytest.approx(5.0, rel=0.02)
        assert s["run"]["sample_every"] * s["run"]["dt"] == pytest.approx(5e-3, rel=0.02)
    assert hard["run"]["steps"] % hard["run"]["sample_every"] == 0
    with pytest.raises(InputError, match="run.steps_per_contact"):
        scenario.load(None, ["run.dt_from_contact=true", "run.steps_per_contact=0"])


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (["geometry.half_angle_deg=5.0"], "must be 0 for a tube"),
        (['geometry.kind="hopper"', "geometry.half_angle_deg=90.0"], r"in \[0, 90\), got 90"),
        (['geometry.kind="hopper"', "geometry.half_angle_deg=-1.0"], r"in \[0, 90\), got -1"),
        (["geometry.width=0.3"], r"geometry.width=0.3 \(width\) is not wider"),
        (['geometry.kind="hopper"', "geometry.width=0.3"], r"\(bottom opening\) is not wider"),
    ],
)
def test_each_geometry_checks_its_own_numbers(sets, message):
    """The shape's rules (Geometry.check_section): a tube's angle is 0, a hopper's in
    [0, 90); the width (a hopper's bottom opening) wider than the largest particle,
    2 (0.1 + 3 * 0.02) = 0.32 cm."""
    with pytest.raises(InputError, match=message):
        scenario.load(None, sets)
    if any("width" in s for s in sets):  # just wide enough: accepted
        scenario.load(None, [s.replace("0.3", "0.33") for s in sets] + ["particles.count=50"])
