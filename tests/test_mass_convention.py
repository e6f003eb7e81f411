"""``particles.mass``: disc masses (rho pi r^2, the default) or sphere masses (4/3 rho pi r^3).

Against physics: the masses LAMMPS itself holds after the deck's ``set`` line, the numpy
engine against LAMMPS on a sphere-mass tube, a head-on collision and a wall bounce of
sphere-mass discs against the damped Hertz ODE with those masses, and the dt check and
``run.dt_from_contact`` scaling as the Hertz contact time (m / kn)^(2/5) v^(-1/5).
"""

from __future__ import annotations

import json
import math
import os
import subprocess

import numpy as np
import pytest
from conftest import granwaves

from granwaves import scenario
from granwaves.binsfile import read_chunk_file
from granwaves.contact import hertz_contact_time
from granwaves.deck import build_deck
from granwaves.deck.reader import parse
from granwaves.dumpbins import fields_from_dump
from granwaves.engines.lammps_engine import split_run
from granwaves.engines.lammps_session import new_lammps
from granwaves.engines.numpy_engine import NumpyEngine
from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.geometry import particle_mass
from granwaves.model import ScenarioModel
from granwaves.rundir import read_spec
from granwaves.runner import prepare, run_scenario
from granwaves.timestep import contact_times

SPHERE = 'particles.mass="sphere"'
#: sphere masses of rho = 1 in the paper's tube: the check allows dt <= 2.69e-5 (a tenth
#: of the wall contact time 2.69e-4 s); issue 15's sensitivity runs used 2.5e-5
SPHERE_DT = "run.dt=2.5e-5"


def test_particle_mass_closed_forms():
    r = np.array([0.05, 0.1, 0.137])
    # LAMMPS's density/disc order of operations, bit for bit
    assert np.array_equal(particle_mass(r, 2.5, "disc"), math.pi * r * r * 2.5)
    np.testing.assert_allclose(particle_mass(r, 2.5, "disc"), 2.5 * np.pi * r**2, rtol=1e-15)
    np.testing.assert_allclose(
        particle_mass(r, 2.5, "sphere"), 2.5 * 4.0 / 3.0 * np.pi * r**3, rtol=1e-15
    )
    # a sphere of radius 3/4 has the mass of the disc of the same radius (4/3 r = 1)
    assert particle_mass(0.75, 1.0, "sphere") == pytest.approx(particle_mass(0.75, 1.0, "disc"))
    with pytest.raises(ValueError, match="cube"):
        particle_mass(r, 1.0, "cube")


def _lammps_masses(deck, directory):
    """rmass and radius of every atom after the deck's set-up (no steps run)."""
    deck.write(directory)
    cwd = os.getcwd()
    os.chdir(directory)
    try:
        lmp = new_lammps()
        lmp.commands_string(split_run(deck.input_text))
        n = lmp.get_natoms()
        mass = np.array(lmp.numpy.extract_atom("rmass")[:n])
        radius = np.array(lmp.numpy.extract_atom("radius")[:n])
        lmp.close()
    finally:
        os.chdir(cwd)
    return mass, radius


@pytest.mark.parametrize(
    ("convention", "formula"),
    [
        ("sphere", lambda r, rho: 4.0 / 3.0 * rho * np.pi * r**3),
        ("disc", lambda r, rho: rho * np.pi * r**2),
    ],
)
def test_lammps_holds_the_masses_of_the_convention(tmp_path, convention, formula):
    """The masses read back from LAMMPS (``dimension 2``) are 4/3 rho pi r^3 for spheres
    and rho pi r^2 for discs, bit for bit those of the model the numpy engine runs."""
    rho = 2.5
    sets = [f'particles.mass="{convention}"', f"particles.density={rho}", SPHERE_DT]
    prepared = prepare(scenario.load(None, [*sets, "run.steps=0"]), "lammps")
    deck = build_deck(prepared.scenario, prepared.packing)
    model = deck.model
    mass, radius = _lammps_masses(deck, tmp_path)
    assert np.array_equal(radius, model.particles.radius)
    np.testing.assert_allclose(mass, formula(radius, rho), rtol=1e-15)
    assert np.array_equal(mass, model.particles.mass)  # the one mass function, bit for bit
    assert np.array_equal(mass, prepared.packing.mass)
    assert np.array_equal(NumpyEngine().build_dem(prepared.scenario, prepared.packing).mass, mass)
    got = parse(deck.input_text, deck.data_text)
    assert (got.mass_convention, got.density) == (convention, rho)


def test_sphere_deck_runs_with_plain_lmp(tmp_path, lmp_executable):
    """``lmp -in deck.lmp`` in the run directory (no Python), the sphere masses' set line."""
    spec = scenario.load(None, [SPHERE, SPHERE_DT, "run.steps=200", "run.sample_every=100"])
    prepared = prepare(spec, "lammps")
    deck = build_deck(prepared.scenario, prepared.packing)
    deck.write(tmp_path)
    assert "set             group all density ${density}" in deck.input_text
    proc = subprocess.run(
        [lmp_executable, "-in", "deck.lmp", "-log", "none"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    # bins.chunk, written by plain LAMMPS, holds the sphere masses per bin
    bins = read_chunk_file(tmp_path / "bins.chunk", spec["run"]["dt"])
    total = particle_mass(deck.model.particles.radius, 1.0, "sphere").sum()
    np.testing.assert_allclose(np.nansum(bins["mass"], axis=1), total, rtol=1e-12)


@pytest.fixture(scope="module")
def sphere_tube_runs(tmp_path_factory, tube_spec_file):
    """The paper's tube with sphere masses (rho = 1, dt = 2.5e-5), 4000 steps, both engines."""
    sets = [SPHERE, SPHERE_DT, "run.steps=4000", "run.sample_every=100", "run.dump=true"]
    spec = scenario.load(tube_spec_file, sets)
    root = tmp_path_factory.mktemp("sphere_tube")
    for engine in ("lammps", "numpy"):
        run_scenario(spec, root / engine, engine, quiet=True, plot=False)
    return root


def test_numpy_engine_and_lammps_agree_on_a_sphere_mass_tube(sphere_tube_runs):
    """Measured: the two dumps (10 digits) are the same text for all 41 frames of 4000
    steps (and of 6000); the bins' counts equal, their 17-digit means within 1e-9."""
    a, b = (sphere_tube_runs / e / "dump.lammpstrj" for e in ("lammps", "numpy"))
    fa, fb = (a.read_text().split("ITEM: TIMESTEP"), b.read_text().split("ITEM: TIMESTEP"))
    assert len(fa) == len(fb) == 41 + 1
    assert fa == fb
    bins = {e: Fields.load(sphere_tube_runs / e / "fields.npz") for e in ("lammps", "numpy")}
    assert np.array_equal(bins["lammps"].count, bins["numpy"].count)
    both = bins["lammps"].count > 0
    np.testing.assert_allclose(bins["numpy"].vy[both], bins["lammps"].vy[both], rtol=1e-9)
    np.testing.assert_allclose(bins["numpy"].mass, bins["lammps"].mass, rtol=1e-12)
    # the discs did move and collide: a fall over most of the tube in 0.1 s
    vy = bins["lammps"].vy[both]
    assert np.abs(vy).max() > 30.0


def test_bins_and_dump_binner_carry_the_sphere_masses(sphere_tube_runs):
    """Each bin's mass is the sum of 4/3 rho pi r^3 (in-run, from LAMMPS's rmass) and the
    dump binner computes the same from the radius column (8 printed digits)."""
    run = sphere_tube_runs / "lammps"
    spec = read_spec(run)
    assert spec["particles"]["mass"] == "sphere"  # the resolved spec carries the key
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["particle_mass"] == {
        "convention": "sphere",
        "mean_particle": pytest.approx(4.0 / 3.0 * math.pi * 0.1**3, rel=1e-15),
    }
    prepared = prepare(scenario.load(run / "spec.toml"), "lammps")
    sphere_total = particle_mass(prepared.packing.radius, 1.0, "sphere").sum()
    in_run = Fields.load(run / "fields.npz")
    np.testing.assert_allclose(in_run.mass.sum(axis=1), sphere_total, rtol=1e-12)
    dumped = fields_from_dump(run / "dump.lammpstrj", ScenarioModel.from_spec(spec))
    same = in_run.count == dumped.count
    assert same.mean() > 0.95
    np.testing.assert_allclose(dumped.mass[same], in_run.mass[same], rtol=1e-6)


@pytest.mark.parametrize("kind", ["pair", "wall"])
def test_sphere_mass_collision_follows_the_damped_hertz_ode(tmp_path, kind):
    """Head on (two mean discs) and onto a wall, sphere masses, both engines: restitution
    and contact time of ``m_eff d'' = -kn d^1.5 - gamma_n m_eff d'`` with m = 4/3 pi r^3
    within 1e-3 (measured: 4.7e-4 and 1.5e-4 for the pair at dt = 1e-6)."""
    from granwaves.validate.cases import COLLISION_TOL, collision

    sphere = collision(tmp_path, kind, mass="sphere", gear=False)
    disc = collision(tmp_path, kind, gear=False)
    r = 0.1
    m = 4.0 / 3.0 * math.pi * r**3
    assert sphere["reference"]["m_eff"] == pytest.approx(m / 2.0 if kind == "pair" else m)
    for label in ("lammps", "numpy"):
        got = sphere["engines"][label]
        assert got["restitution_rel_error"] <= COLLISION_TOL, label
        assert got["contact_time_rel_error"] <= COLLISION_TOL, label
    assert sphere["passed"]
    # lighter discs: a shorter, more elastic contact, far outside the tolerance
    assert sphere["reference"]["contact_time"] < 0.5 * disc["reference"]["contact_time"]
    assert sphere["reference"]["restitution"] > disc["reference"]["restitution"] + 0.05
    got_s, got_d = sphere["engines"]["lammps"], disc["engines"]["lammps"]
    assert got_s["contact_time"] < 0.5 * got_d["contact_time"]


def test_dt_check_scales_with_the_mass():
    """Hertz: t_c ~ (m / kn)^(2/5) v^(-1/5), so sphere masses (rho = 1) shorten the contact
    time by (4 r / 3)^(2/5) against discs, and the check refuses the paper's dt = 5e-5."""
    disc = scenario.load(None)
    sets = [SPHERE, SPHERE_DT]
    sphere = scenario.load(None, sets)
    ratio = (4.0 / 3.0 * 0.1) ** 0.4
    td, ts = (
        contact_times(ScenarioModel.from_spec(disc)),
        contact_times(ScenarioModel.from_spec(sphere)),
    )
    for side in ("contact", "wall"):
        assert ts[side] / td[side] == pytest.approx(ratio, rel=1e-12)
    m = 4.0 / 3.0 * math.pi * 0.1**3
    v = math.sqrt(2 * 981.0 * 15.0)
    assert ts["wall"] == pytest.approx(hertz_contact_time(5e6, m, v), rel=1e-14)
    with pytest.raises(InputError, match=r"particles.mass='sphere'.*try run.dt=2.6e-05"):
        scenario.load(None, [SPHERE])  # 5e-5 > a tenth of 2.69e-4 s
    scenario.load(None, [SPHERE, "run.dt=2.6e-05"])  # the suggestion passes
    # a denser sphere (rho^(2/5)) has the disc's contact time at rho = 1 / (4 r / 3)
    heavy = scenario.load(None, [SPHERE, f"particles.density={1.0 / (4.0 / 3.0 * 0.1)!r}"])
    assert contact_times(ScenarioModel.from_spec(heavy))["wall"] == pytest.approx(
        td["wall"], rel=1e-12
    )


def test_dt_from_contact_follows_the_mass():
    """Undamped (gamma_n = 0): dt = t_c / steps_per_contact scales exactly as m^(2/5)."""
    undamped = ["contact.gamma_n=0", "contact.gamma_t=0", "wall.gamma_n=0", "wall.gamma_t=0"]
    sets = [*undamped, "run.dt_from_contact=true"]
    disc = scenario.load(None, sets)["run"]["dt"]
    sphere = scenario.load(None, [*sets, SPHERE])["run"]["dt"]
    assert sphere / disc == pytest.approx((4.0 / 3.0 * 0.1) ** 0.4, rel=2e-6)  # dt at 6 digits
    # with the paper's damping the lighter discs still get a shorter step
    damped = scenario.load(None, [SPHERE, "run.dt_from_contact=true"])["run"]["dt"]
    assert damped < 0.5 * scenario.load(None, ["run.dt_from_contact=true"])["run"]["dt"]


@pytest.mark.parametrize("how", ["set", "file"])
def test_bad_mass_convention_exits_2_naming_the_key(tmp_path, tube_spec_file, how):
    out = tmp_path / "run"
    if how == "set":
        proc = granwaves("run", tube_spec_file, "-o", out, "--set", 'particles.mass="cube"')
    else:
        spec = tmp_path / "s.toml"
        spec.write_text('[particles]\nmass = "point"\n')
        proc = granwaves("run", spec, "-o", out)
    assert proc.returncode == 2, proc.stderr
    assert "particles.mass" in proc.stderr and "'disc', 'sphere'" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_sphere_masses_full_precision_snapshots_agree_with_lammps(tmp_path):
    """The same deck in a LAMMPS session and in the numpy engine, snapshots of the full
    doubles (no printing) every 50 steps for 1000 steps: measured bit for bit equal
    positions, velocities and wall forces with sphere masses."""
    from granwaves.validate.drivers import lammps_trajectory, numpy_trajectory

    spec = scenario.load(None, [SPHERE, SPHERE_DT, "run.steps=1000", "run.dump=false"])
    prepared = prepare(spec, "numpy")
    deck = build_deck(prepared.scenario, prepared.packing)
    a = lammps_trajectory(deck, 1000, 50, workdir=tmp_path).arrays()
    b = numpy_trajectory(deck, prepared.packing, 1000, 50, engine=NumpyEngine()).arrays()
    assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["v"], b["v"])
    assert np.array_equal(a["fwall"], b["fwall"])
    assert (a["fwall"] != 0).any()  # wall contacts happened
    # the same start with disc masses parts from the sphere-mass trajectory
    disc = prepare(scenario.load(None, [SPHERE_DT, "run.steps=1000", "run.dump=false"]), "numpy")
    disc_deck = build_deck(disc.scenario, disc.packing)
    c = numpy_trajectory(disc_deck, disc.packing, 1000, 50, engine=NumpyEngine()).arrays()
    assert np.abs(c["v"][-1] - b["v"][-1]).max() > 1.0
