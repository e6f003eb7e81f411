"""The 3-d pipe (issue 25), physics with known answers, each a few seconds of LAMMPS:
free fall down the cylinder (g t^2 / 2 to round-off), mass conserved in the periodic pipe,
every sphere inside the wall in every frame, the slices' packing fraction of a known
placement, the wall's R_eff (a flat-wall mapping fails the bounce), the shapes' volumes,
an end-to-end ``granwaves run`` + ``granwaves analyze``, and the refusals (exit 2)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import granwaves

from granwaves import scenario
from granwaves.dumpbins import read_dump
from granwaves.fields import Fields
from granwaves.model import ScenarioModel
from granwaves.model.shapes3d import Cone, Pipe
from granwaves.packing import make_packing, overlapping_pairs
from granwaves.validate import cases3d
from granwaves.validate.common import run_engine

#: the small pipe of the end-to-end run: 60 spheres, D = 1 cm, L = 3 cm, 161 samples
PIPE_FILE = Path(__file__).resolve().parent.parent / "workflows" / "pipe.toml"


@pytest.fixture(scope="module")
def pipe_run(tmp_path_factory):
    """``granwaves run`` (the CLI, LAMMPS) of the small pipe, then ``granwaves analyze``."""
    out = tmp_path_factory.mktemp("pipe") / "run"
    granwaves("run", PIPE_FILE, "-o", out, "--quiet", check=True)
    analyzed = granwaves("analyze", out)
    return out, analyzed


def test_run_and_analyze_end_to_end(pipe_run):
    out, analyzed = pipe_run
    assert analyzed.returncode == 0, analyzed.stderr
    for name in ("fields.npz", "density.png", "velocity.png", "dump.lammpstrj", "analysis.json"):
        assert (out / name).is_file(), name
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "ok"
    assert scenario.load(out / "spec.toml")["geometry"]["dimension"] == 3
    analysis = json.loads((out / "analysis.json").read_text())
    assert analysis["mean_density"] == pytest.approx(60 / (math.pi * 0.25 * 3.0), rel=1e-12)


def test_mass_is_conserved_and_every_sphere_stays_inside(pipe_run):
    """The periodic pipe: every sample's slices hold all 60 spheres and their whole mass;
    every sphere of every frame is inside the cylinder (its wall distance at least minus
    the run's wall-overlap bound) and the flow falls (mean vy < 0 at the end)."""
    out, _ = pipe_run
    f = Fields.load(out / "fields.npz")
    model = ScenarioModel.from_spec(scenario.load(out / "spec.toml"))
    packing = make_packing(model)
    total = float(np.sum(4.0 / 3.0 * np.pi * packing.radius**3 * 2.5))
    assert (f.count.sum(axis=1) == 60).all()
    np.testing.assert_allclose(f.mass.sum(axis=1), total, rtol=1e-12)
    d = read_dump(out / "dump.lammpstrj")
    record = json.loads((out / "manifest.json").read_text())["max_overlap_over_diameter"]
    bound = record["wall"] * 2 * model.particles.radius_mean
    g = model.geometry
    for k in range(len(d["step"])):
        x = np.column_stack([d["x"][k], d["y"][k], d["z"][k]])
        gap = g.wall_distance(x) - d["radius"][k]
        assert gap.min() >= -bound - 1e-9, (k, gap.min(), bound)
    assert f.cm_velocity()[-1] < -10.0


def test_slices_packing_fraction_of_the_start(pipe_run):
    """The fields' solid_fraction at t = 0 is the start's sum of 4/3 pi r^3 per slice over
    pi D^2 / 4 h, binned here from the packing itself."""
    out, _ = pipe_run
    f = Fields.load(out / "fields.npz")
    model = ScenarioModel.from_spec(scenario.load(out / "spec.toml"))
    p = make_packing(model)
    h = 0.3
    k = np.floor(p.x[:, 1] / h).astype(int)
    want = np.bincount(k, 4.0 / 3.0 * np.pi * p.radius**3, minlength=10) / (np.pi / 4 * h)
    np.testing.assert_allclose(f.extra["solid_fraction"][0], want, rtol=1e-12)
    np.testing.assert_allclose(f.area, np.pi / 4 * h, rtol=1e-15)


def test_a_frictionless_sphere_falls_as_g_t2_over_2(tmp_path):
    """One sphere off the axis, clear of the wall, dropped from rest: y(t) = y0 - g t^2 / 2
    and x, z unchanged, to the dump's 10 digits (velocity Verlet is exact under a
    constant force)."""
    dt, steps, g = 1e-5, 3000, 981.0
    x0, y0, z0 = 0.3, 2.5, 0.6
    csv = tmp_path / "start.csv"
    csv.write_text(f"x,y,z,vx,vy,vz,radius\n{x0},{y0},{z0},0.0,0.0,0.0,0.1\n")
    spec = cases3d.collision_spec3d(csv, 0.1, dt, steps)
    spec["run"].update(gravity=g, sample_every=100)
    spec["geometry"]["length"] = 3.0
    out = run_engine(spec, tmp_path / "fall", "lammps", "verlet")
    d = read_dump(out / "dump.lammpstrj")
    t = d["step"] * dt
    np.testing.assert_allclose(d["y"][:, 0], y0 - 0.5 * g * t**2, rtol=0, atol=2e-9)
    np.testing.assert_allclose(d["vy"][:, 0], -g * t, rtol=2e-8, atol=1e-12)
    assert (d["x"][:, 0] == x0).all() and (d["z"][:, 0] == z0).all()


def test_a_flat_wall_mapping_fails_the_3d_wall_bounce(tmp_path, monkeypatch):
    """The wall bounce can fail: mapped at the flat wall's R_eff = r instead of LAMMPS's
    concave r D / (D - r), the contact time is off by more than the tolerance."""
    good = cases3d.collision3d(tmp_path / "good", "wall")
    monkeypatch.setattr(Pipe, "wall_r_eff", lambda self, r: r)
    bad = cases3d.collision3d(tmp_path / "bad", "wall")
    assert good["passed"] and not bad["passed"]
    err = bad["engines"]["lammps"]["contact_time_rel_error"]
    # LAMMPS's force is then sqrt(D / (D - r)) = sqrt(10 / 9) too stiff: t_c ~ F^(-2/5)
    assert err == pytest.approx(1 - (10 / 9) ** -0.2, rel=0.1)


def test_pipe_and_cone_volumes_and_starts():
    """Slice volumes: the pipe's pi R^2 h; the cone's frustums against a numerical
    integral of pi R(y)^2; starts inside the wall without overlaps."""
    pipe = Pipe(3.0, 1.0)
    np.testing.assert_allclose(pipe.bin_areas(pipe.bin_edges(0.3)), np.pi * 0.25 * 0.3)
    cone = Cone(4.0, 1.0, False, 20.0)
    edges = cone.bin_edges(0.5)
    y = np.linspace(0.0, 4.0, 80001)
    dens = np.pi * cone.radius_at(y) ** 2
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(y))])
    np.testing.assert_allclose(cone.bin_areas(edges), np.diff(np.interp(edges, y, cum)), rtol=1e-8)
    for init in ("spaced", "lattice"):
        spec = scenario.load(PIPE_FILE, [f'particles.init="{init}"', "particles.count=90"])
        model = ScenarioModel.from_spec(spec)
        p = make_packing(model)
        assert p.x.shape == (90, 3)
        assert (model.geometry.wall_distance(p.x) >= p.radius).all()
        assert len(overlapping_pairs(p.x, p.radius, model.geometry)) == 0


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (["--engine", "numpy"], "geometry.dimension = 3 (geometry.kind = 'tube') is not"),
        (["--set", 'particles.mass="disc"'], "geometry.dimension = 3 needs particles.mass"),
        (["--set", "geometry.dimension=4"], "geometry.dimension must be one of 2, 3"),
        (["--set", "run.radius_classes=2"], "run.radius_classes >= 1 is not available"),
        (
            ["--set", 'geometry.kind="hopper"', "--set", "geometry.half_angle_deg=10.0"],
            'geometry.boundary = "periodic" is not available with geometry.kind = "hopper"',
        ),
    ],
)
def test_refusals_exit_2_naming_the_key(tmp_path, sets, message):
    proc = granwaves("run", PIPE_FILE, "-o", tmp_path / "r", "--quiet", *sets)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr


def test_a_settled_start_in_the_pipe(tmp_path):
    """``particles.init = "settled"`` in 3-d: the 60 spheres poured onto the temporary floor
    come to rest as a pile at the bottom (its top below the spaced start's 3 cm; its
    volume fraction up to the highest sphere's top 0.43, below random close packing
    0.64 and above 0.35: a narrow pipe, D/d = 5, packs loosely at its wall and its rough
    top), each inside the wall to within 2 % of a diameter."""
    from granwaves.runner import prepare

    spec = scenario.load(PIPE_FILE, ['particles.init="settled"', "run.steps=100"])
    start = prepare(spec, "lammps").start
    p, g = start.packing, start.scenario.geometry
    assert p.x.shape == (60, 3)
    assert (g.wall_distance(p.x) - p.radius).min() > -0.02 * 0.1
    top = float(np.max(p.x[:, 1] + p.radius))
    phi = g.covered_fraction(p.radius) * g.length / top
    assert top < 1.0 and 0.35 < phi < 0.64, (top, phi)
    assert np.abs(p.v).max() < 5.0  # cm/s: at rest against free fall's ~50 cm/s


def test_the_3d_pair_overlap_bound_covers_the_dumped_overlaps(pipe_run):
    """The deck's bound from the largest eigenvalue of the 3x3 pair virial (space3d.lmp),
    looked at in the very samples the dump holds, is at least every pair overlap of those
    frames, and not loose by more than 3x (a wrong eigenvalue would fail either way)."""
    out, _ = pipe_run
    model = ScenarioModel.from_spec(scenario.load(out / "spec.toml"))
    record = json.loads((out / "manifest.json").read_text())["max_overlap_over_diameter"]
    bound = record["pair"] * 2 * model.particles.radius_mean
    d = read_dump(out / "dump.lammpstrj")
    deepest = 0.0
    for k in range(len(d["step"])):
        x = np.column_stack([d["x"][k], d["y"][k], d["z"][k]])
        r = d["radius"][k]
        pairs = overlapping_pairs(x, r, model.geometry)
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            sep = x[i] - x[j]
            sep[:, 1] -= model.geometry.length * np.round(sep[:, 1] / model.geometry.length)
            deepest = max(deepest, float(np.max(r[i] + r[j] - np.linalg.norm(sep, axis=1))))
    assert 0.0 < deepest <= bound * (1 + 1e-6) and bound < 3.0 * deepest, (deepest, bound)
