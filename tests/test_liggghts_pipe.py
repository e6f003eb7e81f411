"""The 3-d pipe with ``--engine liggghts`` (issue 25, items 5 and 7).

``granwaves run`` of workflows/pipe.toml makes a complete run directory (fields, space-time
pictures, dump); every sphere stays inside the cylinder in every frame (within the Hertz
overlap of the fastest impact the run holds, and some do touch it; the wall's axial force
is the shear against the fall); LIGGGHTS gives the spheres 4/3 rho pi r^3 and moves them in
3-d; and ``granwaves export --vtk`` of the same run reads back with meshio."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import meshio
import numpy as np
import pytest

from granwaves import scenario
from granwaves.cli import main
from granwaves.dumpbins import read_dump
from granwaves.fields import Fields
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing
from granwaves.validate import liggghts_cases

REASON = liggghts_cases.liggghts_available()
pytestmark = pytest.mark.skipif(REASON is not None, reason=f"LIGGGHTS not installed: {REASON}")

PIPE_FILE = Path(__file__).resolve().parent.parent / "workflows" / "pipe.toml"


@pytest.fixture(scope="module")
def lig_pipe(tmp_path_factory):
    """The small pipe (60 spheres, D = 1, L = 3, 8000 steps) on LIGGGHTS and exported (one
    run, about 1 s of LIGGGHTS), each through the command line's main in this process
    (a subprocess's imports would double the time). ``granwaves analyze`` reads the fields
    of any engine alike; it is run on the LAMMPS pipe (tests/test_pipe3d.py)."""
    out = tmp_path_factory.mktemp("lig_pipe") / "run"
    assert main(["run", str(PIPE_FILE), "-o", str(out), "--engine", "liggghts", "--quiet"]) == 0
    return out, main(["export", str(out), "--vtk", "--every", "20"])


def _model(out: Path) -> ScenarioModel:
    return ScenarioModel.from_spec(scenario.load(out / "spec.toml"))


def test_complete_run_directory(lig_pipe):
    out, _ = lig_pipe
    for name in ("fields.npz", "density.png", "velocity.png", "dump.lammpstrj", "bins.chunk"):
        assert (out / name).is_file(), name
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "ok" and manifest["engine"].startswith("liggghts")
    assert "ycylinder" in (out / "deck.lmp").read_text()


def test_every_sphere_inside_the_cylinder_in_every_frame(lig_pipe):
    """Gap to the wall >= minus the elastic Hertz overlap of the fastest sphere of the run
    head on, (5 m v^2 / 4 kn)^(2/5) (damping only shortens it); some sphere does reach
    the wall (a wall of the wrong radius would leave every gap positive), the dumped axial
    wall force acts only on touching spheres and opposes their axial velocity (the viscous
    shear eq:fshear), and the slices hold all 60 spheres."""
    out, _ = lig_pipe
    model, d = _model(out), read_dump(out / "dump.lammpstrj")
    g, p = model.geometry, model.particles
    assert d["x"].shape == (161, 60)
    speed = np.sqrt(d["vx"] ** 2 + d["vy"] ** 2 + d["vz"] ** 2).max()
    m = 4.0 / 3.0 * math.pi * d["radius"].max() ** 3 * p.density
    bound = (1.25 * m * speed**2 / model.wall.kn) ** 0.4
    deepest = 0.0
    for k in range(len(d["step"])):
        x = np.column_stack([d["x"][k], d["y"][k], d["z"][k]])
        gap = g.wall_distance(x) - d["radius"][k]
        assert gap.min() >= -bound, (k, gap.min(), bound)
        deepest = max(deepest, -gap.min())
        # the wall's axial force is the viscous shear, against the sphere's axial velocity
        assert (d["f_walls[3]"][k] * d["vy"][k] <= 0.0).all()
        assert ((d["f_walls[3]"][k] != 0) <= (gap <= 0)).all()  # only where it touches
    assert 0.1 * bound < deepest < bound
    f = Fields.load(out / "fields.npz")
    assert (f.count.sum(axis=1) == 60).all()


def test_spheres_have_sphere_masses_and_move_in_3d(lig_pipe):
    """LIGGGHTS with dimension 3: the slices' mass is sum 4/3 rho pi r^3 (the disc mass
    would be 3/(4 r) ~ 7.5 times it; to the 6 digits LIGGGHTS's ave/spatial prints), and
    z, vz change (no enforce2d)."""
    out, _ = lig_pipe
    model, f = _model(out), Fields.load(out / "fields.npz")
    r = make_packing(model).radius
    # rtol 1e-5: ave/spatial prints the per-atom mean mass to 6 digits
    np.testing.assert_allclose(f.mass.sum(axis=1), np.sum(4 / 3 * np.pi * r**3 * 2.5), rtol=1e-5)
    d = read_dump(out / "dump.lammpstrj")
    assert np.abs(d["z"][-1] - d["z"][0]).max() > 0.05 and np.abs(d["vz"]).max() > 1.0


def test_vtk_export_reads_back(lig_pipe):
    """Every 20th of the 161 frames (9 files), each with the dump's 60 spheres, their
    radii, ids and velocities; nothing parked in a periodic pipe; the wall surface is the
    cylinder: every point D/2 from the axis, y spanning [0, L]; the .pvd lists the frames
    at t = step dt."""
    out, exported = lig_pipe
    assert exported == 0
    model, d = _model(out), read_dump(out / "dump.lammpstrj")
    vtk = out / "vtk"
    files = sorted(vtk.glob("particles_*.vtu"))
    assert len(files) == 9
    for k, path in zip(range(0, 161, 20), files, strict=True):
        mesh = meshio.read(path)
        assert mesh.points.shape == (60, 3)
        np.testing.assert_allclose(mesh.points[:, 2], d["z"][k])
        np.testing.assert_array_equal(mesh.point_data["id"], d["id"][k])
        np.testing.assert_allclose(mesh.point_data["radius"], d["radius"][k])
        np.testing.assert_allclose(mesh.point_data["velocity"][:, 2], d["vz"][k])
        assert not mesh.point_data["parked"].any()
    walls = meshio.read(vtk / "walls.vtu")
    g = model.geometry
    rho = np.hypot(walls.points[:, 0] - g.centre, walls.points[:, 2] - g.centre)
    np.testing.assert_allclose(rho, 0.5 * g.width, rtol=1e-12)
    assert walls.points[:, 1].min() == 0.0 and walls.points[:, 1].max() == g.length
    assert walls.cells_dict["quad"].shape == (64, 4)
    times = [
        float(t) for t in re.findall(r'timestep="([^"]+)"', (vtk / "particles.pvd").read_text())
    ]
    np.testing.assert_allclose(times, d["step"][::20] * model.run.dt)


def test_refusals_exit_2(tmp_path, capsys):
    """2-d LIGGGHTS gives discs the disc mass: spheres there are refused, naming the key."""
    sets = ["--set", "geometry.dimension=2", "--set", 'particles.mass="sphere"']
    args = ["run", str(PIPE_FILE), "-o", str(tmp_path / "r"), "--engine", "liggghts", *sets]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "particles.mass = 'sphere' is not available with the liggghts engine in 2-d" in err


def test_export_refuses_a_run_without_a_dump(tmp_path, capsys):
    (tmp_path / "spec.toml").write_text("")
    assert main(["export", str(tmp_path), "--vtk"]) == 2
    assert "dump.lammpstrj does not exist" in capsys.readouterr().err
    assert main(["export", str(tmp_path)]) == 2
    assert "--vtk" in capsys.readouterr().err
