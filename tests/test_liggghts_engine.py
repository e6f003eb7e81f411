"""Real LIGGGHTS runs (skipped, with the reason, where the binary is not installed)."""

from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pytest
from conftest import granwaves

from granwaves.errors import RunFailed
from granwaves.fields import Fields
from granwaves.model import ScenarioModel
from granwaves.validate import liggghts_cases

REASON = liggghts_cases.liggghts_available()
pytestmark = pytest.mark.skipif(REASON is not None, reason=f"LIGGGHTS not installed: {REASON}")


@pytest.fixture(scope="module")
def lig_run(tmp_path_factory, tube_spec_file):
    out = tmp_path_factory.mktemp("lig") / "run"
    proc = granwaves(
        "run",
        tube_spec_file,
        "-o",
        out,
        "--engine",
        "liggghts",
        "--quiet",
        "--set",
        "run.steps=20000",
    )
    assert proc.returncode == 0, proc.stderr
    return out


def test_run_directory_is_complete_and_like_lammps(lig_run):
    for name in (
        "deck.lmp",
        "particles.data",
        "log.lammps",
        "dump.lammpstrj",
        "bins.chunk",
        "fields.npz",
        "manifest.json",
        "density.png",
        "velocity.png",
        "spec.toml",
    ):
        assert (lig_run / name).is_file(), name
    m = json.loads((lig_run / "manifest.json").read_text())
    assert m["status"] == "ok" and m["engine"] == "liggghts"
    assert "LIGGGHTS" in m["versions"]["liggghts"]
    assert "1-1" in m["liggghts_coefficients"] and "1-2" in m["liggghts_coefficients"]
    header = (lig_run / "dump.lammpstrj").read_text().splitlines()[8]
    assert header.split()[2:] == "id type x y z vx vy vz radius f_walls[2] f_walls[3]".split()
    f = Fields.load(lig_run / "fields.npz")
    assert f.count.shape == (201, 15)
    assert (f.count.sum(axis=1) == 225).all()  # every disc in one bin, every sample
    assert f.has_forces
    # steady flow: the walls carry the weight (mean wall_fy ~ M g within 30 %)
    late = f.time > 0.5
    weight = f.mass[late].sum(axis=1).mean() * f.gravity
    assert f.wall_fy[late].sum(axis=1).mean() == pytest.approx(weight, rel=0.3)


def test_analyze_works_unchanged(lig_run):
    proc = granwaves("analyze", lig_run)
    assert proc.returncode == 0, proc.stderr
    assert (lig_run / "analysis.json").is_file()


def test_dump_bins_match_in_run_bins(lig_run):
    from granwaves.dumpbins import fields_from_dump
    from granwaves.scenario import load

    spec = load(lig_run / "spec.toml")
    a = Fields.load(lig_run / "fields.npz")
    b = fields_from_dump(lig_run / "dump.lammpstrj", ScenarioModel.from_spec(spec))
    assert np.array_equal(a.count, b.count)


def test_liggghts_error_is_run_failed(tmp_path, monkeypatch):
    from granwaves.liggghts import engine
    from granwaves.runner import run_scenario
    from granwaves.scenario import load

    real = engine.command
    monkeypatch.setattr(engine, "command", lambda b, n: [*real(b, n), "-var", "dt", "oops"])
    with pytest.raises(RunFailed, match="ERROR"):
        run_scenario(load(None, ["run.steps=100"]), tmp_path / "r", "liggghts", quiet=True)
    m = json.loads((tmp_path / "r" / "manifest.json").read_text())
    assert m["status"] == "failed" and "ERROR" in m["error"]


def test_gear5_refused_with_exit_2(tube_spec_file, tmp_path):
    proc = granwaves(
        "run",
        tube_spec_file,
        "--engine",
        "liggghts",
        "-o",
        tmp_path / "g",
        "--set",
        'run.integrator="gear5"',
    )
    assert proc.returncode == 2 and "run.integrator" in proc.stderr
    assert not (tmp_path / "g").exists()


@pytest.mark.parametrize("kind", ["pair", "wall"])
def test_collision_matches_hertz_stiffness_ode(tmp_path, kind):
    case = liggghts_cases.collision(tmp_path, kind, speeds=(3.0, 30.0))
    assert case["passed"], case
    for row in case["speeds"]:
        assert row["restitution_rel_error"] < 1e-3
        # and LIGGGHTS is NOT the paper's law away from the reference speed
        assert abs(row["mapping_restitution_error"]) > 0.02


def test_bundle_runs_with_plain_liggghts_and_collects(tmp_path, tube_spec_file):
    out = tmp_path / "bundle"
    proc = granwaves(
        "deck", tube_spec_file, "-o", out, "--engine", "liggghts", "--set", "run.dump=false"
    )
    assert proc.returncode == 0, proc.stderr
    assert "liggghts" in (out / "job.sbatch").read_text()
    subprocess.run(
        [
            shutil.which("liggghts"),
            "-in",
            "deck.lmp",
            "-var",
            "steps",
            "3000",
            "-log",
            "log.lammps",
            "-echo",
            "none",
            "-screen",
            "none",
        ],
        cwd=out,
        check=True,
    )
    proc = granwaves("sweep", "--collect", out)
    assert proc.returncode == 0, proc.stderr
    f = Fields.load(out / "fields.npz")
    assert len(f.time) == 31  # -var steps 3000 won over the deck's steps
    assert json.loads((out / "manifest.json").read_text())["status"] == "ok"


# ---- hoppers: mesh walls, the lid, the open bottom ---------------------------------

THETA_DEG, HOP_L, HOP_N = 5.0, 5.0, 40
HOP_SETS = [
    f"geometry.length={HOP_L}",
    f"geometry.half_angle_deg={THETA_DEG}",
    f"particles.count={HOP_N}",
    "run.steps=3000",
    "run.sample_every=100",
]


@pytest.fixture(scope="module", params=["periodic", "open"])
def hop_run(request, tmp_path_factory, repo_root):
    out = tmp_path_factory.mktemp(f"hop_{request.param}") / "run"
    sets = [*HOP_SETS, f'geometry.boundary="{request.param}"']
    args = [a for s in sets for a in ("--set", s)]
    proc = granwaves(
        "run", repo_root / "workflows" / "hopper.toml", "-o", out, "--engine", "liggghts",
        "--quiet", *args,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return request.param, out


def _wall_gaps(d):
    """Signed distance of each disc centre from the left and right wall lines."""
    t, c = math.tan(math.radians(THETA_DEG)), math.cos(math.radians(THETA_DEG))
    x, y = d["x"], d["y"]
    return (x + y * t) * c, (1.0 + y * t - x) * c  # W0 = 1 (workflows/hopper.toml)


def test_hopper_discs_stay_inside_the_inclined_walls(hop_run):
    from granwaves.dumpbins import read_dump

    _, out = hop_run
    d = read_dump(out / "dump.lammpstrj")
    assert d["x"].shape == (31, HOP_N)  # every frame keeps all N discs
    inside = (d["y"] >= 0.0) & (d["y"] < HOP_L)
    left, right = _wall_gaps(d)
    r = d["radius"]
    # a disc overlaps a wall by a few % of r at most (Hertz, wall kn = 5e6); through a
    # missing or misplaced wall it would cross it by far more
    assert ((left - r) / r)[inside].min() > -0.05
    assert ((right - r) / r)[inside].min() > -0.05
    assert inside.sum() >= 10 * HOP_N  # many disc-frames checked (the open one empties)


def test_hopper_wall_force_where_discs_touch_the_walls(hop_run):
    from granwaves.dumpbins import read_dump

    _, out = hop_run
    d = read_dump(out / "dump.lammpstrj")
    left, right = _wall_gaps(d)
    r, y = d["radius"], d["y"]
    fx, fy = d["f_walls[2]"], d["f_walls[3]"]
    s, c = math.sin(math.radians(THETA_DEG)), math.cos(math.radians(THETA_DEG))
    below_lid = (y >= 0.0) & (y < HOP_L - 2.5 * r)
    touch_l, touch_r = below_lid & (left < r), below_lid & (right < r)
    far = below_lid & (left > 1.02 * r) & (right > 1.02 * r)
    assert touch_l.sum() >= 5 and touch_r.sum() >= 5
    assert (np.hypot(fx, fy)[touch_l | touch_r] > 0).all()
    assert (fx[far] == 0).all() and (fy[far] == 0).all()
    # the walls push inward along their normals (cos, sin) and (-cos, sin)
    assert (fx * c + fy * s)[touch_l].mean() > 0
    assert (-fx * c + fy * s)[touch_r].mean() > 0


def test_hopper_conserves_discs_and_counts_the_outflow(hop_run):
    from granwaves.binsfile import read_outflow_file
    from granwaves.dumpbins import read_dump

    kind, out = hop_run
    f = Fields.load(out / "fields.npz")
    d = read_dump(out / "dump.lammpstrj")
    n_bins = f.count.sum(axis=1)
    if kind == "periodic":
        assert (n_bins == HOP_N).all()
        # mass in the bins = the discs' pi r^2 (density 1) at every sample, to the
        # 6 digits ave/spatial prints its per-atom means with
        exact = (np.pi * d["radius"][0] ** 2).sum()
        assert f.mass.sum(axis=1) == pytest.approx(np.full(len(f.time), exact), rel=1e-5)
        assert not (out / "outflow.dat").exists()
        return
    log = read_outflow_file(out / "outflow.dat")
    assert log["step"].tolist() == d["step"].tolist()
    assert (log["n_in"] + log["n_out"] == HOP_N).all()
    gone = ((d["y"] <= 0.0) | (d["y"] >= 2 * HOP_L)).sum(axis=1)  # y_out = 2 L
    assert gone.tolist() == log["n_out"].tolist()  # the outflow is the discs that left
    assert (np.diff(log["n_out"]) >= 0).all() and log["n_out"][-1] > HOP_N // 2
    assert n_bins.tolist() == log["n_in"].tolist()  # the bins see the discs still in
    assert np.load(out / "fields.npz")["outflow"].tolist() == log["n_out"].tolist()
    # parked discs sit on distinct slots and barely move: at most the free fall from
    # rest between two parkings, g * park_every * dt
    parked = d["y"][-1] > 2 * HOP_L
    xs, ys = np.round(d["x"][-1][parked], 9), np.round(d["y"][-1][parked], 9)
    slots = set(zip(xs, ys, strict=True))
    assert len(slots) == parked.sum() > 0
    assert np.abs(d["vy"][-1][parked]).max() <= 981.0 * 10 * 5e-5 + 1e-9


def test_paper_periodic_hopper_flows_like_lammps(tmp_path, repo_root):
    """The paper's periodic hopper (439 discs, theta = 1 deg) on both engines, 1.5 s:
    the mean flow after 0.5 s is downward and of the same order (measured over 5 s:
    LAMMPS -15.8 +- 0.5, LIGGGHTS -19.0 +- 0.3 cm/s; the damping law, README)."""
    flows = {}
    for engine in ("lammps", "liggghts"):
        out = tmp_path / engine
        proc = granwaves(
            "run", repo_root / "workflows" / "hopper.toml", "-o", out, "--engine", engine,
            "--quiet", "--set", "run.steps=30000", "--set", "run.dump=false",
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        f = Fields.load(out / "fields.npz")
        late = f.time >= 0.5
        count = f.count[late].astype(float)
        assert (f.count.sum(axis=1) == 439).all()
        flows[engine] = float((count * np.nan_to_num(f.vy[late])).sum() / count.sum())
    assert flows["lammps"] < -5.0 and flows["liggghts"] < -5.0
    assert 2.0 / 3.0 < flows["liggghts"] / flows["lammps"] < 1.5, flows
