"""The Hertz-Mindlin material law (contact.model = "hertz_mindlin", granwaves.material_law):
its damping against the restitution it promises, its closed forms, its SI keys, its deck
words and its refusals. LAMMPS's own collisions and rolling are validate's cases
(tests/test_validate.py reads them from the quick suite)."""

from __future__ import annotations

import math

import pytest
from conftest import granwaves

from granwaves import scenario
from granwaves.deck import build_deck
from granwaves.engines.base import ENGINE_CAPABILITIES, check_capabilities
from granwaves.errors import InputError
from granwaves.material_law import (
    HertzMindlin,
    MaterialSettings,
    hertz_restitution,
    restitution_damping,
    rolling_deceleration,
    rolling_speed,
    slip_time,
    tsuji_restitution,
)
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing

GLASS = MaterialSettings(6.3e10, 0.23, 0.9, 0.3, 0.0, 1.0e3, 0.05, 0.8, 0.5, 0.0)
HM = ['contact.model="hertz_mindlin"', "run.dt=1e-7"]


def _model(*sets: str) -> ScenarioModel:
    return ScenarioModel.from_spec(scenario.load(None, [*HM, *sets]))


@pytest.mark.parametrize("e", [0.1, 0.5, 0.9, 0.99])
def test_coeff_restitution_damping_gives_the_restitution_at_every_speed(e):
    """The damped Hertz ODE is scale-free: its restitution is e for any mass, stiffness and
    speed (checked at two speeds 1e4 apart and two radii), to the integrator's 1e-8."""
    assert hertz_restitution(restitution_damping(e)) == pytest.approx(e, abs=1e-8)
    law = HertzMindlin.from_settings(GLASS)
    for v, r in ((1.0, 0.05), (1.0e4, 0.5)):
        assert law.collision(1e-3, r, v).restitution == pytest.approx(0.9, abs=1e-8)
        assert law.collision(1e-3, r, v, wall=True).restitution == pytest.approx(0.8, abs=1e-8)


def test_tsuji_damping_misses_the_restitution_by_a_known_amount():
    """LAMMPS's tsuji polynomial as installed (20250722): 0.928 for e = 0.9 (LAMMPS itself
    measured 0.92838 in a pair collision); with later LAMMPS's sqrt(2), 1.8e-4 high at
    e = 0.9 and not elastic at e = 1 (6e-4 lost): why the law uses coeff_restitution."""
    assert tsuji_restitution(0.9) == pytest.approx(0.92836, abs=1e-4)
    assert tsuji_restitution(0.9, sqrt2=True) - 0.9 == pytest.approx(1.78e-4, rel=0.02)
    assert 1.0 - tsuji_restitution(1.0, sqrt2=True) == pytest.approx(5.96e-4, rel=0.02)
    assert restitution_damping(1.0) == 0.0


def test_undamped_contact_is_hertz_closed_form():
    """e = 1: the ODE's contact time and overlap are Hertz's, with E* = E / (2 (1 - nu^2))."""
    elastic = MaterialSettings(6.3e10, 0.23, 1.0, 0.0, 0.0, 1.0e3, 0.05, 1.0, 0.0, 0.0)
    law = HertzMindlin.from_settings(elastic)
    m, r, v = 4.0 / 3.0 * math.pi * 2.5e-3 / 2.0, 0.05, 100.0
    e_star = 6.3e11 / (2.0 * (1.0 - 0.23**2))
    assert law.effective_modulus == pytest.approx(e_star, rel=1e-15)
    c = law.collision(m, r, v)
    assert c.restitution == pytest.approx(1.0, abs=1e-9)
    assert c.duration == pytest.approx(law.contact_time(m, r, v), rel=1e-8)
    assert c.duration == pytest.approx(2.868 * (m * m / (r * e_star**2 * v)) ** 0.2, rel=1e-3)
    d = (15.0 * m * v * v / (16.0 * e_star * math.sqrt(r))) ** 0.4
    assert c.max_overlap == pytest.approx(d, rel=1e-8)
    assert c.t_peak == pytest.approx(c.duration / 2.0, rel=1e-8)  # symmetric when elastic


def test_si_keys_convert_once_into_the_deck_words():
    """E in Pa -> dyn/cm^2 (x10), rolling sds in N/m and N s/m -> cgs (x1e3); Tsuji's
    tangential damping ratio sqrt(2 (1 - nu) / (2 - nu)); rolling words only when asked."""
    law = HertzMindlin.from_settings(GLASS)
    assert law.E == 6.3e11 and law.k_roll == 1.0e6 and law.gamma_roll == 50.0
    assert law.x_gammat == pytest.approx(math.sqrt(2 * 0.77 / 1.77), rel=1e-15)
    assert law.k_N == pytest.approx(4.0 / 3.0 * law.effective_modulus, rel=1e-15)
    assert law.lammps_args() == (
        "hertz/material 630000000000.0 0.9 0.23 damping coeff_restitution "
        f"tangential mindlin NULL {law.x_gammat!r} 0.3"
    )
    assert law.lammps_args(wall=True).endswith(" 0.5") and " 0.8 " in law.lammps_args(True)
    rolling = HertzMindlin.from_settings(
        MaterialSettings(**{**GLASS.__dict__, "rolling_friction": 0.02})
    )
    assert rolling.lammps_args().endswith("rolling sds 1000000.0 50.0 0.02")
    assert "rolling" not in rolling.lammps_args(wall=True)


def test_rolling_closed_forms():
    assert rolling_speed(7.0, "sphere") == pytest.approx(5.0)
    assert rolling_speed(3.0, "disc") == pytest.approx(2.0)
    assert slip_time(7.0, 0.5, 2.0, "sphere") == pytest.approx(2 * 7.0 / (7 * 0.5 * 2.0))
    assert slip_time(3.0, 0.5, 2.0, "disc") == pytest.approx(3.0 / (3 * 0.5 * 2.0))
    assert rolling_deceleration(0.1, 10.0, "sphere") == pytest.approx(5.0 / 7.0)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("youngs_modulus", 0.0),
        ("youngs_modulus", -1e9),
        ("poisson_ratio", 0.5),
        ("poisson_ratio", -1.0),
        ("restitution", 0.0),
        ("restitution", 1.01),
        ("wall_restitution", -0.1),
        ("friction", -0.1),
        ("rolling_friction", -0.01),
    ],
)
def test_impossible_material_is_refused_naming_the_key(key, value):
    with pytest.raises(InputError, match=f"material.{key}"):
        scenario.load(None, [*HM, f"material.{key}={value!r}"])


def test_bad_material_key_exits_2_without_traceback(tmp_path, repo_root):
    spec = repo_root / "workflows" / "glass_beads_tube.toml"
    proc = granwaves("deck", spec, "--set", "material.poisson_ratio=0.6", "-o", tmp_path / "d")
    assert proc.returncode == 2
    assert "material.poisson_ratio" in proc.stderr and "Traceback" not in proc.stderr


def test_keys_the_material_law_cannot_go_with_are_refused():
    with pytest.raises(InputError, match="run.radius_classes"):
        scenario.load(None, [*HM, "run.radius_classes=2"])
    with pytest.raises(InputError, match="particles.init"):
        scenario.load(None, [*HM, 'particles.init="settled"'])
    with pytest.raises(InputError, match="material.youngs_modulus"):  # the dt check
        scenario.load(None, ['contact.model="hertz_mindlin"'])


@pytest.mark.parametrize("engine", ["numpy", "liggghts"])
def test_engines_without_the_law_refuse_naming_the_key(engine):
    with pytest.raises(InputError, match="contact.model = 'hertz_mindlin'.*--engine lammps"):
        check_capabilities(engine, ENGINE_CAPABILITIES[engine], _model())


def test_default_scenario_hash_and_spec_unchanged_by_the_new_keys():
    """The paper's scenario hashes as before the [material] section existed."""
    spec = scenario.default_spec()
    old = {s: dict(t) for s, t in spec.items() if s != "material"}
    del old["contact"]["model"]
    assert scenario.spec_hash(spec) == scenario.spec_hash(old)
    changed = scenario.load(None, [*HM])
    assert scenario.spec_hash(changed) != scenario.spec_hash(spec)


@pytest.mark.parametrize(
    ("mass", "integrator"), [("disc", "nve/sphere disc"), ("sphere", "nve/sphere")]
)
def test_deck_says_the_law_at_pairs_and_walls_and_rotates(mass, integrator):
    model = _model(f'particles.mass="{mass}"', "particles.count=40")
    deck = build_deck(model, make_packing(model))
    text = deck.input_text
    law = model.material_law
    assert f"pair_coeff      * * {law.lammps_args()}\n" in text
    assert f"wall/gran granular {law.lammps_args(wall=True)} &" in text
    assert f"fix             integrate all {integrator}\n" in text
    assert "damping mass_velocity" not in text and "linear_history" not in text
    # the overlap record's Hertz k_N is 4/3 E* (exact at every radius)
    assert deck.pair.k_N == pytest.approx(law.k_N) and deck.wall.k_N == pytest.approx(law.k_N)


def test_timestep_check_and_inferred_overlap_use_the_material_law():
    from granwaves.timestep import contact_times

    model = _model()
    law, m, r = model.material_law, model.particles.mean_mass, model.particles.radius_mean
    times = contact_times(model)
    assert times["wall"] == pytest.approx(law.contact_time(m, r, model.impact_speed))
    assert times["contact"] == pytest.approx(law.contact_time(m / 2, r / 2, model.impact_speed))
    assert law.equivalent_kn(r / 2) == pytest.approx(law.k_N * math.sqrt(r / 2))


def test_run_on_the_glass_beads_workflow(tmp_path, repo_root):
    """The example scenario runs through LAMMPS for a few hundred steps: a complete run
    directory, every bead inside the tube, the law's words in its deck."""
    import numpy as np

    from granwaves.dumpbins import read_dump

    out = tmp_path / "glass"
    spec = repo_root / "workflows" / "glass_beads_tube.toml"
    proc = granwaves(
        "run", spec, "-o", out, "--set", "run.steps=400", "--set", "run.sample_every=100"
    )
    assert proc.returncode == 0, proc.stderr
    assert "hertz/material 63000000000" in (out / "deck.lmp").read_text()
    d = read_dump(out / "dump.lammpstrj")
    r = d["radius"]
    assert np.all(d["x"] >= r - 1e-3) and np.all(d["x"] <= 1.0 - r + 1e-3)
    assert (out / "fields.npz").exists()
    import json

    facts = json.loads((out / "manifest.json").read_text())["material_law"]
    assert facts["E_star"] == pytest.approx(6.3e11 / (2 * (1 - 0.23**2)))
    assert facts["lammps_pair"] in (out / "deck.lmp").read_text()
