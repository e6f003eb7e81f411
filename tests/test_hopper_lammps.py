"""Real LAMMPS runs of hoppers (and an open tube) through the command line.

Periodic hopper: every disc inside the walls (and below the lid over the top's
shoulders) in every frame, the count conserved, no energy from nowhere. Open
bottom: the hopper drains monotonically and the logged outflow accounts for every
disc that left; an emptied hopper keeps running. Bins have the trapezoid areas;
the deck reproduces the in-process run bit for bit under plain ``lmp``; bad input
exits 2 naming the key.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pytest
from conftest import granwaves

from granwaves import scenario
from granwaves.binsfile import read_outflow_file
from granwaves.deck import build_deck
from granwaves.deck.reader import data_box
from granwaves.dumpbins import fields_from_dump, open_dump
from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing
from granwaves.rundir import OUTFLOW_FILE, read_spec

STEPS, EVERY = 3000, 100
DT = 5e-5


def _sets(*assignments: str) -> list[str]:
    return [a for s in assignments for a in ("--set", s)]


def _run(spec_file, out, *assignments: str):
    granwaves("run", spec_file, "-o", out, "--quiet", "--no-plot", *_sets(*assignments), check=True)
    return out


@pytest.fixture(scope="module")
def hopper_file(repo_root):
    return repo_root / "workflows" / "hopper.toml"


@pytest.fixture(scope="module")
def open_hopper_file(repo_root):
    return repo_root / "workflows" / "open_hopper.toml"


@pytest.fixture(scope="module")
def periodic_run(tmp_path_factory, hopper_file):
    """theta = 4 degrees, L = 15, W0 = 1, a full lattice (732 sites), periodic."""
    out = tmp_path_factory.mktemp("hopper") / "run"
    return _run(
        hopper_file,
        out,
        "geometry.half_angle_deg=4.0",
        "particles.count=732",
        f"run.steps={STEPS}",
        f"run.sample_every={EVERY}",
    )


@pytest.fixture(scope="module")
def open_run(tmp_path_factory, open_hopper_file):
    """theta = 5 degrees, L = 10 (shorter than the paper's 30, to be quick), open."""
    out = tmp_path_factory.mktemp("open_hopper") / "run"
    return _run(
        open_hopper_file,
        out,
        "geometry.length=10.0",
        "geometry.half_angle_deg=5.0",
        "particles.count=400",
        "run.steps=4000",
        f"run.sample_every={EVERY}",
    )


@pytest.fixture(scope="module")
def emptied_run(tmp_path_factory, repo_root):
    """An open tube short enough to empty: 40 discs in L = 3 fall out within the run."""
    out = tmp_path_factory.mktemp("open_tube") / "run"
    return _run(
        repo_root / "workflows" / "tube.toml",
        out,
        'geometry.boundary="open"',
        "geometry.length=3.0",
        "particles.count=40",
        f"run.steps={STEPS}",
        f"run.sample_every={EVERY}",
    )


def _frames(run_dir):
    """(step, x, y, v, radius, wall_fy) per dump frame, x back in the deck's coordinates."""
    xlo = data_box((run_dir / "particles.data").read_text())["x"][0]
    universe = open_dump(run_dir / "dump.lammpstrj")
    for ts in universe.trajectory:
        # MDAnalysis shifts coordinates so the box starts at 0: undo it in x (y starts at 0)
        x = ts.positions[:, 0].astype(float) + xlo
        y = ts.positions[:, 1].astype(float)
        v = ts.velocities[:, :2].astype(float)
        yield ts.data["step"], x, y, v, ts.data["radius"], ts.data["wall_fy"]


def _deck_value(run_dir, name: str) -> float:
    """The default of index variable ``name`` in the run's deck.lmp."""
    for line in (run_dir / "deck.lmp").read_text().splitlines():
        words = line.split()
        if words[:3] == ["variable", name, "index"]:
            return float(words[3])
    raise AssertionError(f"no variable {name} in deck.lmp")


def _weight_overlap(spec: dict, radius: np.ndarray) -> float:
    """Hertz overlap of one wall contact carrying the weight of every disc,
    kn_wall delta^1.5 = M g: a disc pressed further than this went through the wall."""
    mass = spec["particles"]["density"] * math.pi * (radius**2).sum()
    return (mass * spec["run"]["gravity"] / spec["wall"]["kn"]) ** (2.0 / 3.0)


# ---- periodic hopper ---------------------------------------------------------------


def test_periodic_hopper_keeps_every_disc_inside_in_every_frame(periodic_run):
    spec = read_spec(periodic_run)
    geom = ScenarioModel.from_spec(spec).geometry
    n = spec["particles"]["count"]
    frames = list(_frames(periodic_run))
    assert len(frames) == STEPS // EVERY + 1
    radius = frames[0][4]
    limit = _weight_overlap(spec, radius)
    assert limit < 0.3 * radius.mean()  # the bound means something at this size
    for _, x, y, _, r, _ in frames:
        assert len(x) == n
        y = np.mod(y, geom.length)  # between neighbour-list builds y may be just outside
        left, right = geom.wall_distances(x, y)
        assert np.all(left > 0) and np.all(right > 0)  # centres inside both walls
        assert np.all(r - np.minimum(left, right) < limit)
        assert np.all(geom.lid_clearance(x, y) > 0)  # and below the lid


def test_periodic_hopper_conserves_count_and_energy_bound(periodic_run):
    spec = read_spec(periodic_run)
    n = spec["particles"]["count"]
    f = Fields.load(periodic_run / "fields.npz")
    assert (f.count.sum(axis=1) == n).all()
    assert (f.extra["outflow"] == 0).all()
    assert not f.translation_invariant  # a hopper: bins of growing area
    g = spec["run"]["gravity"]
    kinetic = []
    for _, _, _, v, r, _ in _frames(periodic_run):
        mass = math.pi * r**2
        kinetic.append(0.5 * (mass * (v**2).sum(axis=1)).sum())
    kinetic = np.array(kinetic)
    total = math.pi * (r**2).sum()
    t = np.arange(len(kinetic)) * EVERY * DT
    # overlap-free start, static walls, dissipative contacts: the kinetic energy can
    # only come from gravity, whose work is M g (centre-of-mass drop) <= M g^2 t^2 / 2
    bound = kinetic[0] + 0.5 * total * g**2 * t**2
    assert np.all(kinetic <= bound * (1 + 1e-6))
    assert np.all(np.isfinite(kinetic))
    vy = np.nanmean(f.vy[1:], axis=1)
    assert (vy < 0).all()  # the hopper flows down from the first sample on


def test_bin_areas_are_the_trapezoids(periodic_run):
    spec = read_spec(periodic_run)
    f = Fields.load(periodic_run / "fields.npz")
    tan = math.tan(math.radians(4.0))
    lo, hi = f.edges[:-1], f.edges[1:]
    # by hand: height times the mean of the widths W0 + 2 y tan(theta) at its edges
    trapezoid = (hi - lo) * 0.5 * ((1.0 + 2 * lo * tan) + (1.0 + 2 * hi * tan))
    assert f.edges[0] == 0.0 and f.edges[-1] == 15.0 and len(f.area) == 15
    assert np.allclose(f.area, trapezoid, rtol=1e-12)
    assert f.area.sum() == pytest.approx(15.0 * 1.0 + 15.0**2 * tan, rel=1e-12)
    assert np.allclose(f.density, f.count / trapezoid[None, :])
    assert spec["geometry"]["kind"] == "hopper"


def test_in_run_bins_equal_dump_bins(periodic_run, open_run):
    for run_dir in (periodic_run, open_run):
        spec = read_spec(run_dir)
        in_run = Fields.load(run_dir / "fields.npz")
        dumped = fields_from_dump(run_dir / "dump.lammpstrj", ScenarioModel.from_spec(spec))
        assert np.array_equal(in_run.count, dumped.count)
        both = in_run.count > 0
        assert np.allclose(in_run.vy[both], dumped.vy[both], rtol=1e-5, atol=1e-4)


def test_lid_stops_a_disc_rising_through_the_top_of_a_shoulder(tmp_path, hopper_file):
    # the brief's case: a disc near the left wall at the top (x = -0.2, where the
    # bottom opening starts at x = 0) moving up; without the lid it would wrap to
    # y = 0 outside the wall
    start = tmp_path / "shot.csv"
    start.write_text("x,y,vx,vy,radius\n-0.2,14.7,0.0,150.0,0.1\n0.5,5.0,0.0,0.0,0.1\n")
    out = _run(
        hopper_file,
        tmp_path / "shot",
        "geometry.half_angle_deg=4.0",
        'particles.init="file"',
        f'particles.init_file="{start}"',
        "run.steps=2000",
        "run.sample_every=10",
    )
    geom = ScenarioModel.from_spec(read_spec(out)).geometry
    ys, pushed_down = [], False
    for _, x, y, _, _, wall_fy in _frames(out):
        left, right = geom.wall_distances(x, np.mod(y, 15.0))
        assert np.all(left > 0) and np.all(right > 0)
        assert np.all(geom.lid_clearance(x, np.mod(y, 15.0)) > 0)
        ys.append(y[0])
        pushed_down |= bool(wall_fy[0] < 0)
    ys = np.array(ys)
    assert ys.max() > 14.9  # it reached the lid (radius 0.1 below y = 15) ...
    assert pushed_down  # ... which pushed it down ...
    assert ys[-1] < 12.0  # ... and it fell back into the hopper


# ---- open bottom -------------------------------------------------------------------


def test_open_hopper_drains_and_outflow_accounts_for_every_disc(open_run):
    spec = read_spec(open_run)
    n = spec["particles"]["count"]
    log = read_outflow_file(open_run / OUTFLOW_FILE)
    assert np.array_equal(log["step"], np.arange(0, 4000 + 1, EVERY))
    assert (np.diff(log["n_in"]) <= 0).all()  # drains monotonically
    assert (log["n_in"] + log["n_out"] == n).all()
    assert log["n_out"][0] == 0 and log["n_out"][-1] > 50
    f = Fields.load(open_run / "fields.npz")
    assert not f.periodic
    assert np.array_equal(f.extra["outflow"], log["n_out"])
    # every disc still in the hopper is in a bin (none rose above its open top)
    assert np.array_equal(f.count.sum(axis=1) + f.extra["outflow"], np.full(f.nt, n))


def test_open_hopper_dump_keeps_all_discs_and_parks_the_outflow(open_run):
    spec = read_spec(open_run)
    geom = ScenarioModel.from_spec(spec).geometry
    n, length = spec["particles"]["count"], geom.length
    f = Fields.load(open_run / "fields.npz")
    y_out = _deck_value(open_run, "y_out")  # parked discs sit above this height
    assert y_out > length
    for k, (step, x, y, v, r, _) in enumerate(_frames(open_run)):
        assert step == f.extra["step"][k] and len(x) == n
        inside = (y >= 0) & (y < length)
        parked = y >= y_out
        assert (inside | parked).all()  # nowhere else: not below y = 0, not in between
        assert parked.sum() == f.extra["outflow"][k]
        assert inside.sum() == f.count[k].sum()
        left, right = geom.wall_distances(x[inside], y[inside])
        assert np.all(left > 0) and np.all(right > 0)
        assert np.all(v[parked] == 0)
        if parked.sum() > 1:  # each on its own slot, touching nothing
            p = np.column_stack([x[parked], y[parked]])
            gaps = np.linalg.norm(p[:, None] - p[None, :], axis=-1) + np.eye(len(p)) * 1e9
            assert gaps.min() > 2 * r.max()


def test_emptied_open_tube_keeps_running(emptied_run):
    manifest = json.loads((emptied_run / "manifest.json").read_text())
    assert manifest["status"] == "ok" and manifest["steps"] == STEPS
    f = Fields.load(emptied_run / "fields.npz")
    assert f.nt == STEPS // EVERY + 1  # every sample, after the last disc left too
    empty = f.count.sum(axis=1) == 0
    assert empty[-1] and not empty[0]
    first = int(np.argmax(empty))
    assert empty[first:].all()  # nothing comes back
    assert np.isnan(f.vy[first:]).all()
    assert (f.extra["outflow"][first:] == 40).all()
    assert (f.count.sum(axis=1) + f.extra["outflow"] == 40).all()
    log = read_outflow_file(emptied_run / OUTFLOW_FILE)
    assert log["n_in"][-1] == 0 and log["n_out"][-1] == 40


# ---- the deck ----------------------------------------------------------------------


@pytest.mark.parametrize("which", ["periodic_run", "open_run"])
def test_standalone_deck_reproduces_in_process_run(which, request, tmp_path, lmp_executable):
    run_dir = request.getfixturevalue(which)
    for name in ("deck.lmp", "particles.data"):
        shutil.copy(run_dir / name, tmp_path / name)
    subprocess.run(
        [lmp_executable, "-in", "deck.lmp", "-log", "log.lammps", "-screen", "none"],
        cwd=tmp_path,
        check=True,
    )
    names = ["dump.lammpstrj", "bins.chunk"] + ([OUTFLOW_FILE] if which == "open_run" else [])
    for name in names:
        assert (tmp_path / name).read_text() == (run_dir / name).read_text(), name
    assert (which == "open_run") == (run_dir / OUTFLOW_FILE).exists()


def test_deck_templates(hopper_file):
    hopper = scenario.load(hopper_file, ["run.steps=0"])
    text = build_deck(
        ScenarioModel.from_spec(hopper), make_packing(ScenarioModel.from_spec(hopper))
    ).input_text
    assert "region          hopper intersect 2 left_wall right_wall" in text
    assert "variable        open          index 0" in text
    assert "variable        half_angle    index 1.0" in text
    tube = scenario.load(None, ["run.steps=0"])
    tube_text = build_deck(
        ScenarioModel.from_spec(tube), make_packing(ScenarioModel.from_spec(tube))
    ).input_text
    assert "xplane 0.0 ${width}" in tube_text and "wall/gran/region" not in tube_text
    open_tube = scenario.load(None, ["run.steps=0", 'geometry.boundary="open"'])
    assert (
        "variable        open          index 1"
        in build_deck(
            ScenarioModel.from_spec(open_tube), make_packing(ScenarioModel.from_spec(open_tube))
        ).input_text
    )


def test_paper_hopper_lattice_has_439_sites(hopper_file):
    spec = scenario.load(hopper_file)
    assert spec["particles"]["count"] == 439
    packing = make_packing(ScenarioModel.from_spec(spec))
    assert packing.count == 439
    with pytest.raises(InputError, match=r"particles\.count=440 .* 439 sites"):
        make_packing(ScenarioModel.from_spec(scenario.load(hopper_file, ["particles.count=440"])))


@pytest.mark.parametrize(
    ("assignment", "key"),
    [
        ("geometry.half_angle_deg=-1.0", "geometry.half_angle_deg"),
        ("geometry.half_angle_deg=90.0", "geometry.half_angle_deg"),
        ("geometry.width=0.3", "geometry.width"),
        ("particles.count=440", "particles.count"),
    ],
)
def test_bad_hopper_input_exit_2_naming_the_key(assignment, key, tmp_path, hopper_file):
    out = tmp_path / "bad"
    proc = granwaves("run", hopper_file, "-o", out, "--quiet", "--set", assignment)
    assert proc.returncode == 2, proc.stderr
    assert key in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists()


def test_vtk_export_flags_the_parked_discs(open_run, tmp_path):
    """``granwaves export --vtk`` of the open hopper: every frame holds all N discs, the
    ``parked`` flag counts exactly the deck's outflow (outflow.dat, counted by LAMMPS), and
    the walls are the two wedge planes x = -y tan(theta), x = W0 + y tan(theta) over
    0 <= y <= L, as strips one largest diameter thick around z = 0 (no lid: open)."""
    import meshio

    from granwaves.export.vtk import export_vtk

    spec = read_spec(open_run)
    geom = ScenarioModel.from_spec(spec).geometry
    done = export_vtk(open_run, tmp_path / "vtk")
    log = read_outflow_file(open_run / OUTFLOW_FILE)
    assert len(done.frames) == len(log["step"])
    for path, n_out in zip(done.frames, log["n_out"], strict=True):
        mesh = meshio.read(path)
        assert mesh.points.shape == (spec["particles"]["count"], 3)
        assert not mesh.points[:, 2].any()
        assert int(mesh.point_data["parked"].sum()) == n_out
    assert n_out > 50
    walls = meshio.read(done.walls)
    x, y, z = walls.points.T
    assert y.min() == 0.0 and y.max() == geom.length
    left = walls.cell_data["wall"][0] == 0  # "left" sorts before "right"
    on_left = np.unique(walls.cells_dict["quad"][left])
    np.testing.assert_allclose(x[on_left], -y[on_left] * geom.tan_theta, atol=1e-12)
    others = np.setdiff1d(np.arange(len(x)), on_left)
    np.testing.assert_allclose(x[others], geom.width + y[others] * geom.tan_theta, atol=1e-12)
    np.testing.assert_allclose(np.abs(z), 1.0 * float(meshio.read(path).point_data["radius"].max()))
