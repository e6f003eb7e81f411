"""Real LIGGGHTS runs (skipped, with the reason, where the binary is not installed)."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
from conftest import granwaves

from granwaves.errors import RunFailed
from granwaves.fields import Fields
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
    b = fields_from_dump(lig_run / "dump.lammpstrj", spec)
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
