"""``granwaves validate``: the quick suite passes with its figures within their
tolerances, the JSON has the DESIGN.md shape, and a broken mapping makes it fail."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import pytest
from conftest import granwaves

from granwaves.engines.numpy_engine import NumpyEngine
from granwaves.validate import cases, liggghts_cases
from granwaves.validate.suite import plan

QUICK_CASES = (
    "pair_collision",
    "wall_bounce",
    "pipe_pair_collision",
    "pipe_wall_bounce",
    "friction_sticking",
    "friction_sliding",
    "many_body",
    "many_body_friction",
    "hopper_open",
    "tube_225",
    # the Hertz-Mindlin material law (granwaves.validate.material_cases)
    "material_pair_collision_sphere",
    "material_wall_bounce_disc",
    "material_pair_collision_sphere_elastic",
    "material_rolling_sphere",
    "material_rolling_disc",
    "material_rolling_sphere_resisted",
    # the LIGGGHTS cases, where the binary is installed (granwaves.validate.liggghts_cases)
    *(
        ()
        if liggghts_cases.liggghts_available()
        else ("liggghts_pair_collision", "liggghts_wall_bounce", "liggghts_tube_225")
    ),
)


@pytest.fixture(scope="session")
def quick_suite():
    """``granwaves validate --quick --json`` through the command line, once."""
    proc = granwaves("validate", "--quick", "--json")
    assert proc.returncode in (0, 1), proc.stderr
    return proc


@pytest.fixture(scope="session")
def quick(quick_suite):
    return json.loads(quick_suite.stdout)


def _case(result, name):
    return next(c for c in result["cases"] if c["name"] == name)


def test_json_shape_and_stdout_holds_only_json(quick_suite, quick):
    assert quick_suite.stdout.count("\n") == 1  # one JSON object, nothing else
    assert set(quick) >= {"passed", "cases"} and isinstance(quick["passed"], bool)
    assert [c["name"] for c in quick["cases"]] == list(QUICK_CASES)
    for c in quick["cases"]:
        assert isinstance(c["name"], str) and isinstance(c["passed"], bool)
        assert "error" not in c, c.get("traceback")


def test_quick_suite_passes(quick_suite, quick):
    failed = [c["name"] for c in quick["cases"] if not c["passed"]]
    assert quick["passed"] and not failed, failed
    assert quick_suite.returncode == 0


@pytest.mark.parametrize("name", ["pair_collision", "wall_bounce"])
def test_collisions_within_tolerance_for_every_engine(quick, name):
    c = _case(quick, name)
    assert c["tolerance"] == 1e-3 and c["dt"] == 1e-6
    ref = c["reference"]
    assert 0.3 < ref["restitution"] < 0.95 and ref["contact_time"] > 100 * c["dt"]
    assert set(c["engines"]) == {"lammps", "numpy", "numpy-gear5"}
    for e in c["engines"].values():
        assert e["restitution_rel_error"] <= c["tolerance"]
        assert e["contact_time_rel_error"] <= c["tolerance"]
        assert e["restitution"] == pytest.approx(ref["restitution"], rel=c["tolerance"])
    # the same deck and the same Verlet step: lammps and numpy agree far below the tolerance
    lmp, npy = c["engines"]["lammps"], c["engines"]["numpy"]
    assert abs(lmp["restitution"] - npy["restitution"]) < 1e-7
    assert abs(lmp["contact_time"] - npy["contact_time"]) < 1e-9


@pytest.mark.parametrize("name", ["material_pair_collision_sphere", "material_wall_bounce_disc"])
def test_material_collisions_against_their_ode(quick, name):
    """Hertz-Mindlin (glass, e = 0.9): LAMMPS's restitution, contact time and deepest
    overlap against the collision ODE; the damped contact is shorter than Hertz's
    undamped one and shallower, and its restitution is the e asked for."""
    c = _case(quick, name)
    ref, got = c["reference"], c["engines"]["lammps"]
    assert ref["restitution"] == pytest.approx(0.9, abs=1e-8)  # coeff_restitution: exact
    assert ref["contact_time"] > 300 * c["dt"]
    undamped = ref["undamped_hertz"]
    assert 0.9 < ref["contact_time"] / undamped["contact_time"] < 1.05
    assert 0.9 < ref["max_overlap"] / undamped["max_overlap"] < 1.0
    for key in ("restitution", "contact_time", "max_overlap"):
        assert got[f"{key}_rel_error"] <= c["tolerance"] == 1e-3


def test_material_elastic_collision_conserves_energy(quick):
    """e = 1, no friction: the collision is elastic to velocity Verlet's error, and its
    contact time and overlap are Hertz's closed forms with E* = E / (2 (1 - nu^2))."""
    c = _case(quick, "material_pair_collision_sphere_elastic")
    got, ref = c["engines"]["lammps"], c["reference"]
    assert abs(1.0 - got["restitution"]) < 1e-6
    hertz = ref["undamped_hertz"]
    assert ref["contact_time"] == pytest.approx(hertz["contact_time"], rel=1e-8)
    e_star = 6.3e11 / (2.0 * (1.0 - 0.23**2))
    closed = 2.868 * (ref["m_eff"] ** 2 / (ref["r_eff"] * e_star**2 * 100.0)) ** 0.2
    assert hertz["contact_time"] == pytest.approx(closed, rel=1e-3)  # 2.868: 4 digits
    assert got["contact_time"] == pytest.approx(hertz["contact_time"], rel=1e-3)
    assert got["max_overlap"] == pytest.approx(hertz["max_overlap"], rel=1e-3)


@pytest.mark.parametrize(
    ("name", "ratio"),
    [("material_rolling_sphere", 5.0 / 7.0), ("material_rolling_disc", 2.0 / 3.0)],
)
def test_material_sliding_grain_rolls_at_its_known_speed(quick, name, ratio):
    """Launched sliding with no spin: Coulomb deceleration mu g until it rolls at 5/7 v0
    (sphere) or 2/3 v0 (disc), after 2 v0 / (7 mu g) or v0 / (3 mu g)."""
    c = _case(quick, name)
    h, got = c["hand"], c["engines"]["lammps"]
    assert h["v_roll"] == pytest.approx(ratio * h["v0"])
    k = {5.0 / 7.0: 2.0 / 7.0, 2.0 / 3.0: 1.0 / 3.0}[ratio]
    assert h["slip_time"] == pytest.approx(k * h["v0"] / (h["mu"] * h["g"]))
    assert got["v_roll"] == pytest.approx(h["v_roll"], rel=1e-4)
    assert got["sliding_deceleration"] == pytest.approx(h["mu"] * h["g"], rel=1e-4)
    assert got["slip_time"] == pytest.approx(h["slip_time"], rel=c["tolerance"])
    assert got["max_slip_after"] < 1e-4  # it rolls without slipping after


def test_material_rolling_friction_slows_the_rolling_sphere(quick):
    """With rolling friction mu_r the rolling sphere slows (the sign) at 5/7 mu_r g (the
    sds torque at its cap mu_r m g r, the size)."""
    c = _case(quick, "material_rolling_sphere_resisted")
    got = c["engines"]["lammps"]
    assert got["rolling_deceleration"] > 0
    assert got["rolling_deceleration"] == pytest.approx(5.0 / 7.0 * 0.05 * 981.0, rel=1e-4)
    assert got["max_slip_after"] < 1e-4


@pytest.mark.parametrize("name", ["pipe_pair_collision", "pipe_wall_bounce"])
def test_3d_collisions_within_tolerance(quick, name):
    """Spheres in the pipe (issue 25): restitution, contact time and peak overlap of LAMMPS
    against the contact ODE within the 2-d cases' tolerance."""
    c = _case(quick, name)
    assert c["passed"] and c["tolerance"] == 1e-3 and c["dt"] == 1e-6
    assert set(c["engines"]) == {"lammps"}
    e, ref = c["engines"]["lammps"], c["reference"]
    assert 0.3 < ref["restitution"] < 0.95 and ref["contact_time"] > 100 * c["dt"]
    for key in ("restitution", "contact_time", "max_overlap"):
        assert e[key] == pytest.approx(ref[key], rel=c["tolerance"])


def test_friction_against_coulomb_by_hand(quick):
    stick, slide = _case(quick, "friction_sticking"), _case(quick, "friction_sliding")
    tol = stick["tolerance"]
    assert stick["hand"]["peak_force"] < stick["hand"]["coulomb_limit"]  # below the limit
    assert slide["hand"]["push"] > slide["hand"]["coulomb_limit"]  # above it
    for e in stick["engines"].values():
        assert e["peak_force_rel_error"] <= tol and e["peak_drop_rel_error"] <= tol
        assert e["force_curve_error"] <= tol and e["max_force_over_coulomb"] < 1.0
    for e in slide["engines"].values():
        assert e["sliding_force_rel_error"] <= tol and e["acceleration_rel_error"] <= tol
        assert e["slid_cm"] > 0.0
    # with gamma_t = 0 the mapping is exact: Verlet on the wall's spring is ~1e-7 off
    assert stick["engines"]["lammps"]["peak_force_rel_error"] < 1e-5


@pytest.mark.parametrize("name", ["many_body", "many_body_friction"])
def test_many_body_divergence_measured_and_within_tolerance(quick, name):
    c = _case(quick, name)
    assert c["horizon_steps"] == 2000 and c["position_tolerance"] == 1e-9
    assert c["max_position_difference_to_horizon"] <= c["position_tolerance"]
    assert c["max_velocity_difference_to_horizon"] <= c["velocity_tolerance"]
    # the growth of a seeded difference is measured; it justifies the tolerance
    assert 10.0 < c["seeded_growth_rate_per_s"] < 1000.0
    assert c["tolerance_justified"]
    assert c["worst_case_roundoff_at_horizon"] <= c["position_tolerance"]
    steps = [d["step"] for d in c["divergence"]]
    assert steps[0] == 0 and steps == sorted(steps)
    assert c["divergence"][-1]["dx_seeded"] > 1e3 * c["seed_cm"]  # chaos did amplify it


def test_open_hopper_engines_agree_per_disc(quick):
    """Inclined walls (fix wall/gran/region on two planes) and the open bottom (parking):
    the engines agree per disc to the horizon; discs leave in both at the same steps."""
    c = _case(quick, "hopper_open")
    assert c["passed"] and c["tolerance_justified"]
    assert c["max_position_difference_to_horizon"] <= c["position_tolerance"]
    assert c["max_velocity_difference_to_horizon"] <= c["velocity_tolerance"]
    assert math.isfinite(c["saturated_difference"])  # no disc left in one engine only
    assert c["seeded_growth_rate_per_s"] > 0


def test_many_body_round_off_grows_exponentially(quick):
    """Where the engines part (the order of force sums), the difference grows at the rate
    this system amplifies any difference (measured here: 145 /s against 111 /s seeded)."""
    c = _case(quick, "many_body")
    assert c["bit_identical_until_step"] >= 100
    if math.isnan(c["growth_rate_per_s"] or math.nan):  # never parted: equal to the end
        assert c["saturated_difference"] == 0.0
        return
    assert c["growth_rate_per_s"] == pytest.approx(c["seeded_growth_rate_per_s"], rel=1.0)
    assert c["saturated_difference"] > 1e3 * c["max_position_difference_to_horizon"]


def test_tube_statistics_agree_within_standard_errors(quick):
    c = _case(quick, "tube_225")
    assert set(c["comparison"]) == {
        "flow_velocity",
        "flow_fluctuation",
        "density_profile",
        "velocity_fluctuation",
        "transverse_profile",
    }
    for cmp in c["comparison"].values():
        assert cmp["max_abs_z"] <= cmp["critical_z"] and cmp["passed"]
    for s in c["statistics"].values():
        u = s["flow_velocity"]
        assert u["mean"] < -5.0 and 0 < u["stderr"] < 0.2 * abs(u["mean"])  # flows down
        assert len(s["density_profile"]["mean"]) == 15
        assert sum(s["density_profile"]["mean"]) == pytest.approx(225.0)


def _broken_contacts(self, deck):
    """A 1 % error in the mapped normal stiffness."""
    from granwaves.engines.numpy_engine import deck_contacts

    pair, wall = deck_contacts(deck)
    return replace(pair, k_N=1.01 * pair.k_N), replace(wall, k_N=1.01 * wall.k_N)


def test_broken_mapping_fails_the_collision_case(monkeypatch, tmp_path):
    monkeypatch.setattr(NumpyEngine, "contacts", _broken_contacts)
    res = cases.collision(tmp_path, "pair", gear=False)
    assert not res["passed"]
    assert res["engines"]["lammps"]["passed"] and not res["engines"]["numpy"]["passed"]
    # Hertz: t_c ~ k**-0.4, so a 1 % stiffer contact is ~0.4 % shorter
    assert res["engines"]["numpy"]["contact_time_rel_error"] > 3e-3


def test_broken_mapping_fails_the_many_body_case(monkeypatch, tmp_path):
    monkeypatch.setattr(NumpyEngine, "contacts", _broken_contacts)
    res = cases.many_body(tmp_path, 0.0, steps=1000)
    assert not res["passed"]
    assert res["max_position_difference_to_horizon"] > 1e3 * res["position_tolerance"]


def test_a_case_that_raises_is_a_failed_case(monkeypatch, tmp_path):
    from granwaves.validate import suite

    def boom(*args, **kwargs):
        raise RuntimeError("no contact")

    monkeypatch.setattr(cases, "collision", boom)
    result = suite.run_suite(quick=True, workdir=tmp_path, only=["pair_collision"])
    assert not result["passed"] and "no contact" in result["cases"][0]["error"]


#: the full set's LIGGGHTS pipe collisions (granwaves.validate.liggghts_cases3d)
LIGGGHTS_PIPE_CASES = ("liggghts_pipe_pair_collision", "liggghts_pipe_wall_bounce")


def test_full_plan_adds_the_integrator_case_and_longer_runs():
    assert [n for n, _ in plan(True)] == list(QUICK_CASES)
    pipe = () if liggghts_cases.liggghts_available() else LIGGGHTS_PIPE_CASES
    assert [n for n, _ in plan(False)] == [*QUICK_CASES, *pipe, "gear5_integrator"]


def test_unknown_case_exit_2():
    proc = granwaves("validate", "--quick", "--case", "nonsense")
    assert proc.returncode == 2 and "nonsense" in proc.stderr and "Traceback" not in proc.stderr


def test_tolerances_are_the_documented_ones():
    assert cases.COLLISION_TOL == 1e-3 and cases.COLLISION_DT == 1e-6
    # the worst case round-off growth behind the many-body tolerance (module docstring)
    assert 1e-16 * math.exp(130.0 * cases.HORIZON_S) < 0.1 * cases.POSITION_TOL


def test_trajectory_drivers_sum_the_class_wall_fixes():
    """With radius classes each class has its own wall fix; the drivers sum them, and the
    engines agree on the per-disc wall force as on the positions."""
    import tempfile

    import numpy as np

    from granwaves.validate.drivers import lammps_trajectory, numpy_trajectory, prepare_both

    spec = cases._load(
        [
            "particles.count=30",
            "geometry.length=2.0",
            "run.dump=false",
            "run.radius_classes=3",
            "run.steps=400",
        ]
    )
    packing, deck = prepare_both(spec)
    a = lammps_trajectory(deck, 400, 20, workdir=tempfile.mkdtemp()).arrays()
    b = numpy_trajectory(deck, packing, 400, 20).arrays()
    assert np.abs(a["fwall"]).max() > 100.0  # discs did hit the walls
    assert np.abs(a["fwall"] - b["fwall"]).max() <= 1e-9 * np.abs(a["fwall"]).max()
    assert np.abs(a["x"] - b["x"]).max() <= 1e-12


def test_numpy_trajectory_runs_the_scenario_it_is_given():
    """The drivers' numpy session integrates the scenario passed (here the paper's
    fifth-order Gear), not the deck's: validate's numpy-gear5 column once ran Verlet."""
    import numpy as np

    from granwaves.model import ScenarioModel
    from granwaves.validate.common import with_run
    from granwaves.validate.drivers import numpy_trajectory, prepare_both

    spec = cases._load(["particles.count=30", "geometry.length=2.0", "run.steps=200"])
    packing, deck = prepare_both(spec)
    gear = ScenarioModel.from_spec(with_run(spec, integrator="gear5"))
    verlet = numpy_trajectory(deck, packing, 200, 50).arrays()
    again = numpy_trajectory(deck, packing, 200, 50, scenario=deck.model.scenario).arrays()
    gear5 = numpy_trajectory(deck, packing, 200, 50, scenario=gear).arrays()
    assert np.array_equal(verlet["x"], again["x"])
    # two integrators of the same ODE: close, but not the same numbers
    assert 0.0 < np.abs(gear5["x"] - verlet["x"]).max() < 1e-3
