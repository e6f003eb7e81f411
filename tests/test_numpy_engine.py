"""The numpy engine through the command line: the same scenario, deck, data file and
outputs as the lammps engine, number for number until round-off parts them."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import SHORT_TUBE, granwaves

from granwaves import scenario
from granwaves.deck import build_deck, lammps_equal
from granwaves.deck.reader import DeckOutputs
from granwaves.dumpbins import fields_from_dump, open_dump, read_dump
from granwaves.engines.numpy_engine import NumpyEngine, deck_contacts
from granwaves.fields import Fields
from granwaves.model import ScenarioModel
from granwaves.rundir import read_spec

#: DESIGN.md "Run directory" (log.lammps is the lammps engine's own) plus the pictures.
RUN_FILES = (
    "spec.toml",
    "deck.lmp",
    "particles.data",
    "dump.lammpstrj",
    "fields.npz",
    "manifest.json",
    "density.png",
    "velocity.png",
)

#: Steps up to which the dumps of both engines must agree to the printed digits. Measured
#: on this tube (seed 1): the dumps are byte for byte equal up to step 2500, the largest
#: position difference in double precision is 7e-15 cm at step 1600 and 4e-13 cm at 2400,
#: growing ~1e2 per 800 steps (round-off in the force sums of discs with 3+ contacts);
#: at 2000 steps it is ~1e-3 of the last printed digit (1e-10 cm for x ~ 0.5).
HORIZON_STEPS = 2000


@pytest.fixture(scope="session")
def numpy_run(tmp_path_factory, tube_spec_file):
    """The short tube of conftest (4000 steps, dump on) with --engine numpy."""
    out = tmp_path_factory.mktemp("numpy_tube") / "run"
    sets = [a for s in SHORT_TUBE for a in ("--set", s)]
    granwaves("run", tube_spec_file, "-o", out, "--engine", "numpy", "--quiet", *sets, check=True)
    return out


def test_run_directory_has_every_design_file(numpy_run):
    for name in RUN_FILES:
        assert (numpy_run / name).is_file(), name
    assert not (numpy_run / "log.lammps").exists()
    manifest = json.loads((numpy_run / "manifest.json").read_text())
    assert manifest["status"] == "ok" and manifest["engine"] == "numpy"
    assert manifest["steps"] == 4000 and manifest["steps_per_s"] > 0
    assert manifest["integrator"] == "verlet"
    assert {"numpy", "granwaves_dem", "granwaves", "python"} <= set(manifest["versions"])
    assert manifest["spec_hash"] == scenario.spec_hash(read_spec(numpy_run))
    assert read_spec(numpy_run)["run"]["integrator"] == "verlet"


def test_same_deck_and_data_file_as_lammps(numpy_run, short_tube_run):
    for name in ("deck.lmp", "particles.data", "spec.toml"):
        assert (numpy_run / name).read_text() == (short_tube_run / name).read_text(), name


def test_fields_and_dump_readable_count_conserved(numpy_run):
    f = Fields.load(numpy_run / "fields.npz")
    nt, nb = f.count.shape
    assert nt == 4000 // 100 + 1 and nb == 15
    assert (f.count.sum(axis=1) == 225).all()
    assert np.allclose(f.time, np.arange(nt) * 100 * 5e-5)
    assert np.isnan(f.vy[f.count == 0]).all() and np.isfinite(f.vy[f.count > 0]).all()
    assert f.wall_fy.shape == (nt, nb) and f.mass.shape == (nt, nb) and f.gravity == 981.0
    universe = open_dump(numpy_run / "dump.lammpstrj", dt=5e-3)
    assert universe.trajectory.n_frames == nt
    for ts in universe.trajectory:
        assert ts.n_atoms == 225
        assert set(ts.data) >= {"radius", "f_walls[2]", "f_walls[3]"}


def test_in_run_bins_equal_dump_bins(numpy_run):
    in_run = Fields.load(numpy_run / "fields.npz")
    dumped = fields_from_dump(
        numpy_run / "dump.lammpstrj", ScenarioModel.from_spec(read_spec(numpy_run))
    )
    assert np.array_equal(in_run.count, dumped.count)
    both = in_run.count > 0
    assert np.allclose(in_run.vy[both], dumped.vy[both], rtol=1e-5, atol=1e-4)


def test_bins_file_has_lammps_layout(numpy_run, short_tube_run):
    ours = (numpy_run / "bins.chunk").read_text().splitlines()
    theirs = (short_tube_run / "bins.chunk").read_text().splitlines()
    assert len(ours) == len(theirs)
    # header and the step-0 block (the data file's state) are the same text
    assert ours[: 3 + 16] == theirs[: 3 + 16]


def _last_digit(values: np.ndarray, digits: int) -> np.ndarray:
    """One unit in the last of ``digits`` significant digits (what %.{digits}g prints)."""
    mag = np.abs(values)
    with np.errstate(divide="ignore"):
        exp = np.floor(np.log10(np.where(mag > 0, mag, 1.0)))
    return np.where(mag > 0, 10.0 ** (exp - (digits - 1)), 0.0)


def test_number_for_number_with_lammps_until_round_off_grows(numpy_run, short_tube_run):
    ours, theirs = (
        read_dump(numpy_run / "dump.lammpstrj"),
        read_dump(short_tube_run / "dump.lammpstrj"),
    )
    assert np.array_equal(ours["step"], theirs["step"])
    frames = ours["step"] <= HORIZON_STEPS
    assert frames.sum() == HORIZON_STEPS // 100 + 1
    assert np.array_equal(ours["id"], theirs["id"])
    assert np.array_equal(ours["radius"][frames], theirs["radius"][frames])
    digits = {"x": 10, "y": 10, "vx": 8, "vy": 8, "f_walls[2]": 8, "f_walls[3]": 8}
    moved = 0.0
    for name, d in digits.items():
        a, b = ours[name][frames], theirs[name][frames]
        unit = _last_digit(np.maximum(np.abs(a), np.abs(b)), d)
        assert np.all(np.abs(a - b) <= unit), name
        moved = max(moved, float(np.abs(a - a[:1]).max()))
    assert moved > 1.0  # the discs did move and collide (not a trivially equal start)
    assert (ours["f_walls[3]"][frames] != 0).any()  # wall contacts are compared too


def test_engine_uses_lammps_rounding_of_equal_style_variables():
    """The deck computes k_N = kn/sqrt(r_ref) inside LAMMPS and substitutes it with %.15g."""
    spec = scenario.load(None, ["contact.gamma_t=250.0"])
    from granwaves.runner import prepare

    prepared = prepare(spec, "numpy")
    deck = build_deck(prepared.scenario, prepared.packing)
    pair, wall = deck_contacts(deck)
    assert pair.k_N == float(f"{1e6 / math.sqrt(0.05):.15g}") != 1e6 / math.sqrt(0.05)
    assert wall.k_N == lammps_equal(5e6 / math.sqrt(0.1))
    assert pair.x_gammat == 0.5 and wall.x_gammat == 1.0
    out = DeckOutputs.parse(deck.input_text)
    assert out.chunk_values == ("vy", "f_walls[3]", "mass") and out.chunk_format == " %.17g"
    assert out.dump_columns[:3] == ("id", "type", "x") and out.boundary == "ff pp pp"


def test_numpy_engine_matches_lammps_bit_for_bit_on_a_short_run(tmp_path):
    """20 steps of the tube: no disc has three contacts yet, so the force sums have the
    same order and the two engines agree exactly (the %.15g coefficients included)."""
    from granwaves.runner import prepare
    from granwaves.validate.drivers import lammps_trajectory, numpy_trajectory

    spec = scenario.load(None, ["run.steps=20", "run.dump=false"])
    prepared = prepare(spec, "numpy")
    packing, deck = prepared.packing, build_deck(prepared.scenario, prepared.packing)
    a = lammps_trajectory(deck, 20, 5, workdir=tmp_path).arrays()
    b = numpy_trajectory(deck, packing, 20, 5, engine=NumpyEngine()).arrays()
    assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["v"], b["v"])
    assert np.array_equal(a["fwall"], b["fwall"])


@pytest.mark.parametrize(
    ("sets", "key"),
    [
        (["run.rotation=true"], "run.rotation"),
        # the periodic hopper's top is closed by a block-region lid: no DEM model for it
        (['geometry.kind="hopper"', "geometry.half_angle_deg=10"], "geometry.half_angle_deg"),
    ],
)
def test_numpy_engine_refuses_what_it_cannot_do(tmp_path, tube_spec_file, sets, key):
    out = tmp_path / "r"
    args = [a for s in sets for a in ("--set", s)]
    proc = granwaves("run", tube_spec_file, "-o", out, "--engine", "numpy", "--quiet", *args)
    assert proc.returncode == 2, proc.stderr
    assert key in proc.stderr and "numpy engine" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()


def test_unknown_engine_and_gear5_on_lammps_exit_2(tmp_path, tube_spec_file):
    proc = granwaves("run", tube_spec_file, "-o", tmp_path / "a", "--engine", "gromacs")
    assert proc.returncode == 2 and "unknown engine 'gromacs'" in proc.stderr
    assert "lammps, numpy" in proc.stderr and "Traceback" not in proc.stderr
    proc = granwaves("run", tube_spec_file, "-o", tmp_path / "b", "--set", 'run.integrator="gear5"')
    assert proc.returncode == 2 and "run.integrator" in proc.stderr and "numpy" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "b").exists()
    proc = granwaves(
        "run", tube_spec_file, "-o", tmp_path / "c", "--set", 'run.integrator="leapfrog"'
    )
    assert proc.returncode == 2 and "run.integrator" in proc.stderr


def test_gear5_agrees_with_verlet_on_a_collision_within_discretisation_error(tmp_path):
    """Two mean discs head on at 100 cm/s through the numpy engine with either integrator.

    The damping term -gamma_n m_eff d' switches on at first touch with d' = v (and off
    at separation with d' = -e v): the force jumps, and any one-step scheme misplaces up
    to one step of that jump, a velocity error of gamma_n v dt at each end. So both
    integrators, and hence their difference, stay within gamma_n dt (1 + e) of the
    exact restitution (the error does not shrink smoothly: it depends on where the
    touch falls in a step); the contact time within one step."""
    from granwaves.validate.cases import collision

    for dt in (2e-6, 1e-6, 5e-7):
        res = collision(tmp_path, "pair", dt=dt, labels=("numpy", "numpy-gear5"), tol=1.0)
        ref = res["reference"]
        bound = ref["gamma_n"] * dt * (1.0 + ref["restitution"])
        verlet, gear = res["engines"]["numpy"], res["engines"]["numpy-gear5"]
        for e in (verlet, gear):
            assert abs(e["restitution"] - ref["restitution"]) <= bound
            assert abs(e["contact_time"] - ref["contact_time"]) <= dt
        assert abs(gear["restitution"] - verlet["restitution"]) <= bound
        assert abs(gear["contact_time"] - verlet["contact_time"]) <= dt
        assert gear["restitution"] != verlet["restitution"]  # two integrators indeed


def test_gear5_run_through_the_cli(tmp_path, tube_spec_file):
    out = tmp_path / "gear"
    granwaves(
        "run",
        tube_spec_file,
        "-o",
        out,
        "--engine",
        "numpy",
        "--quiet",
        "--no-plot",
        "--set",
        'run.integrator="gear5"',
        "--set",
        "run.steps=500",
        "--set",
        "run.dump=false",
        check=True,
    )
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["integrator"] == "gear5" and manifest["status"] == "ok"
    f = Fields.load(out / "fields.npz")
    assert (f.count.sum(axis=1) == 225).all() and not (out / "dump.lammpstrj").exists()


def _frames(path):
    return path.read_text().split("ITEM: TIMESTEP")


@pytest.mark.parametrize(
    ("sets", "identical_frames"),
    [
        # an open tube (hopper.lmp, theta = 0): discs leave, are parked, counted in outflow.dat
        (['geometry.boundary="open"', "particles.count=60", "run.steps=3000"], 31),
        # an open hopper, theta = 10 degrees: wall/gran/region on two inclined planes
        (
            [
                'geometry.kind="hopper"',
                'geometry.boundary="open"',
                "geometry.half_angle_deg=10",
                "geometry.length=10",
                "particles.count=300",
                "run.steps=1000",
            ],
            11,
        ),
    ],
)
def test_open_bottom_and_hopper_decks_number_for_number(
    tmp_path, tube_spec_file, sets, identical_frames
):
    """The hopper deck's walls, parking, bounded bins and outflow log, mirrored: the dump
    frames (10 digits) are the same text (measured: all 31 of the open tube over 3000
    steps, the first 12 of the hopper, whose dense bottom has many 3-contact discs), and
    so are the outflow log and the bin counts; the bins' 17-digit means agree to 1e-9."""
    args = [a for s in sets for a in ("--set", s)]
    runs = {}
    for engine in ("lammps", "numpy"):
        out = tmp_path / engine
        granwaves(
            "run",
            tube_spec_file,
            "-o",
            out,
            "--engine",
            engine,
            "--quiet",
            "--no-plot",
            *args,
            check=True,
        )
        runs[engine] = out
    a, b = (_frames(runs[e] / "dump.lammpstrj") for e in ("lammps", "numpy"))
    assert len(a) == len(b) == identical_frames + 1
    assert a[: identical_frames + 1] == b[: identical_frames + 1]
    la, lb = ((runs[e] / "outflow.dat").read_text() for e in ("lammps", "numpy"))
    assert la == lb
    fa, fb = (Fields.load(runs[e] / "fields.npz") for e in ("lammps", "numpy"))
    assert np.array_equal(fa.count, fb.count)
    # 17 printed digits: the round-off of discs with 3+ contacts shows there first
    both = fa.count > 0
    np.testing.assert_allclose(fb.vy[both], fa.vy[both], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fb.wall_fy, fa.wall_fy, rtol=1e-9, atol=1e-9)
    flow = np.loadtxt(runs["numpy"] / "outflow.dat")
    assert flow[0, 2] == 0 and flow[-1, 2] > 0  # discs did leave
    assert (flow[:, 1] + flow[:, 2] == flow[0, 1]).all()
    f = Fields.load(runs["numpy"] / "fields.npz")
    assert (f.count.sum(axis=1) == flow[:, 1]).all()  # parked discs are in no bin


def test_disc_lost_through_a_wall_fails_the_run_exit_1(tmp_path, tube_spec_file):
    """As LAMMPS stops with 'Lost atoms' (the same start as tests/test_lammps_run.py)."""
    start = tmp_path / "start.csv"
    start.write_text("x,y,vx,vy,radius\n0.5,5.0,3000.0,0.0,0.1\n0.5,10.0,-3000.0,0.0,0.1\n")
    out = tmp_path / "lost"
    sets = [
        'particles.init="file"',
        f'particles.init_file="{start}"',
        "wall.kn=1.0",
        "run.steps=2000",
    ]
    args = [a for s in sets for a in ("--set", s)]
    proc = granwaves("run", tube_spec_file, "-o", out, "--engine", "numpy", "--quiet", *args)
    assert proc.returncode == 1, proc.stderr
    assert "Lost atoms" in proc.stderr and "Traceback" not in proc.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "failed" and "Lost atoms" in manifest["error"]
    assert not (out / "fields.npz").exists()


@pytest.mark.parametrize("dim", [2, 3])
def test_per_atom_columns_follow_the_dimension(dim):
    """The dump's / bins' per-atom columns of (N, dimension) arrays: x, y (and z) and the
    wall force's components from the arrays, the components beyond the dimension 0 (2-d:
    z = vz = 0 as fix enforce2d keeps them); radius classes mask the force by type."""
    from types import SimpleNamespace

    from granwaves.deck.model import Walls
    from granwaves.engines.lammps_files import per_atom

    rng = np.random.default_rng(3)
    n = 5
    x, v, wf = (rng.normal(size=(n, dim)) for _ in range(3))
    types = np.array([1, 2, 1, 2, 2])
    dem = SimpleNamespace(
        n=n, positions=x, velocities=v, wall_forces=wf, ids=np.arange(1, n + 1),
        types=types, radius=np.full(n, 0.1), mass=np.ones(n),
    )  # fmt: skip
    walls = Walls("xplane", lo=0.0, hi=1.0, fixes=(("walls_1", 1), ("walls_2", 2)))
    q = per_atom(dem, walls)
    for k, axis in enumerate("xyz"):
        want_x = x[:, k] if k < dim else np.zeros(n)
        want_v = v[:, k] if k < dim else np.zeros(n)
        assert np.array_equal(q[axis], want_x) and np.array_equal(q[f"v{axis}"], want_v)
        force = wf[:, k] if k < dim else np.zeros(n)
        for fix, t in walls.fixes:
            assert np.array_equal(q[f"f_{fix}[{k + 2}]"], np.where(types == t, force, 0.0))
    assert np.array_equal(q["v_wall_fx"], wf[:, 0]) and np.array_equal(q["v_wall_fy"], wf[:, 1])


def test_a_3d_geometry_is_refused_by_the_numpy_engine_naming_the_key():
    """The 3-d pipe (geometry.dimension = 3) passes the LAMMPS and LIGGGHTS engines'
    capabilities and is refused by the numpy engine (2-d only), the message naming
    geometry.dimension and the engine that can run it (before any other key: the 3-d
    scenario's spheres would otherwise be blamed on particles.mass)."""
    from granwaves.engines.base import ENGINE_CAPABILITIES, check_capabilities
    from granwaves.errors import InputError

    model = ScenarioModel.from_spec(scenario.load(None, []))
    sets = ["geometry.dimension=3", 'particles.mass="sphere"', "particles.count=40"]
    pipe = ScenarioModel.from_spec(scenario.load(None, [*sets, "run.dt=2e-5"]))
    assert pipe.geometry.dimension == 3 and pipe.geometry.label == "pipe"
    for name in ("lammps", "liggghts"):
        check_capabilities(name, ENGINE_CAPABILITIES[name], pipe)
    check_capabilities("numpy", ENGINE_CAPABILITIES["numpy"], model)  # the 2-d tube runs
    with pytest.raises(InputError, match=r"geometry.dimension = 3 .* numpy engine"):
        check_capabilities("numpy", ENGINE_CAPABILITIES["numpy"], pipe)
    with pytest.raises(InputError, match="use --engine lammps or liggghts$"):
        check_capabilities("numpy", ENGINE_CAPABILITIES["numpy"], pipe)
