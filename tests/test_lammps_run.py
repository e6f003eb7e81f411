"""Real LAMMPS runs of the paper's tube: conservation, walls, bins, standalone deck, errors."""

from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pytest
from conftest import granwaves

from granwaves import scenario
from granwaves.deck import build_deck, contact_mapping
from granwaves.deck.reader import data_box
from granwaves.dumpbins import fields_from_dump, open_dump, read_dump
from granwaves.engines.lammps_engine import split_run
from granwaves.engines.lammps_session import new_lammps
from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing
from granwaves.rundir import read_spec

RUN_FILES = (
    "spec.toml",
    "deck.lmp",
    "particles.data",
    "log.lammps",
    "dump.lammpstrj",
    "fields.npz",
    "manifest.json",
    "density.png",
    "velocity.png",
)


def test_run_directory_has_every_design_file(short_tube_run):
    for name in RUN_FILES:
        assert (short_tube_run / name).is_file(), name
    manifest = json.loads((short_tube_run / "manifest.json").read_text())
    assert manifest["status"] == "ok"
    assert manifest["engine"] == "lammps"
    assert manifest["steps"] == 4000 and manifest["steps_per_s"] > 0
    assert manifest["spec_hash"] == scenario.spec_hash(read_spec(short_tube_run))
    assert manifest["lammps_coefficients"]["pair"]["tangential"] == "linear_nohistory"


def test_fields_match_design(short_tube_run):
    f = Fields.load(short_tube_run / "fields.npz")
    nt, nb = f.count.shape
    assert nt == 4000 // 100 + 1 and nb == 15
    assert f.edges.shape == (nb + 1,) and f.edges[0] == 0 and f.edges[-1] == 15
    assert np.allclose(f.area, 1.0)
    assert f.length == 15.0 and f.periodic
    assert np.allclose(f.time, np.arange(nt) * 100 * 5e-5)
    assert np.isnan(f.vy[f.count == 0]).all()
    assert f.wall_fy.shape == (nt, nb) and f.mass.shape == (nt, nb) and f.gravity == 981.0


def test_read_dump_gives_the_text_in_double_precision(tmp_path, short_tube_run):
    """The one dump reader (MDAnalysis) returns every column as the text says it, to the
    last digit: positions agree with an independent parse of the frames to 0 ulp, where
    MDAnalysis's own float32 positions do not; a dump cut short names its frame."""
    path = short_tube_run / "dump.lammpstrj"
    d = read_dump(path)
    lines = path.read_text().splitlines()
    n, columns = int(lines[3]), lines[8].split()[2:]
    frames = len(lines) // (9 + n)
    rows = [ln.split() for k in range(frames) for ln in lines[k * (9 + n) + 9 : (k + 1) * (9 + n)]]
    text = np.array(rows, dtype=float).reshape(frames, n, len(columns))
    assert list(d) == ["step", *columns] and d["x"].shape == (frames, n)
    for c, name in enumerate(columns):
        assert np.array_equal(d[name], text[:, :, c]), name
    assert np.array_equal(d["step"], np.arange(frames) * 100)
    last = open_dump(path, dt=1.0).trajectory[-1]
    assert not np.array_equal(last.positions[:, 1].astype(float), d["y"][-1])  # float32
    cut = tmp_path / "cut.lammpstrj"
    cut.write_text("\n".join(lines[: 2 * (9 + n) + 20]) + "\n")
    with pytest.raises(InputError, match="frame 3 is cut"):
        read_dump(cut)


def test_count_conserved_flow_downward_and_discs_stay_inside(short_tube_run):
    f = Fields.load(short_tube_run / "fields.npz")
    assert (f.count.sum(axis=1) == 225).all()
    universe = open_dump(short_tube_run / "dump.lammpstrj", dt=5e-3)
    radius = universe.trajectory[0].data["radius"]
    xlo = data_box((short_tube_run / "particles.data").read_text())["x"][0]
    vy_mean = []
    for ts in universe.trajectory:
        assert ts.n_atoms == 225
        # MDAnalysis shifts x so the box starts at 0: undo it with the data file's xlo
        x = ts.positions[:, 0] + xlo
        assert np.all(x > 0.0) and np.all(x < 1.0)
        # overlaps with the wall stay a small fraction of a radius
        assert np.all(x - radius > -0.1 * radius) and np.all(x + radius < 1.0 + 0.1 * radius)
        vy_mean.append(ts.velocities[:, 1].mean())
    vy_mean = np.array(vy_mean)
    assert vy_mean[0] == pytest.approx(0.0, abs=1e-6)  # centre-of-mass motion removed
    assert (vy_mean[1:] < 0).all()  # gravity pulls the column down from the first sample on


def test_in_run_bins_equal_dump_bins(short_tube_run):
    spec = read_spec(short_tube_run)
    in_run = Fields.load(short_tube_run / "fields.npz")
    dumped = fields_from_dump(short_tube_run / "dump.lammpstrj", ScenarioModel.from_spec(spec))
    assert np.array_equal(in_run.count, dumped.count)
    both = in_run.count > 0
    # dump velocities are printed with 10 digits and read as float32 by MDAnalysis
    assert np.allclose(in_run.vy[both], dumped.vy[both], rtol=1e-5, atol=1e-4)


def test_standalone_deck_reproduces_in_process_run(short_tube_run, tmp_path, lmp_executable):
    for name in ("deck.lmp", "particles.data"):
        shutil.copy(short_tube_run / name, tmp_path / name)
    subprocess.run(
        [lmp_executable, "-in", "deck.lmp", "-log", "log.lammps", "-screen", "none"],
        cwd=tmp_path,
        check=True,
    )
    # bit for bit on one process: the dump (10 digits) and the bins (17 digits) agree exactly
    assert (tmp_path / "dump.lammpstrj").read_text() == (
        short_tube_run / "dump.lammpstrj"
    ).read_text()
    assert (tmp_path / "bins.chunk").read_text() == (short_tube_run / "bins.chunk").read_text()


def test_lammps_uses_the_mapped_coefficients(tmp_path):
    spec = scenario.load(None, ["run.steps=0", "contact.mu=0.5", "contact.gamma_t=0"])
    packing = make_packing(ScenarioModel.from_spec(spec))
    deck = build_deck(ScenarioModel.from_spec(spec), packing)
    deck.write(tmp_path)
    pair, wall = contact_mapping(ScenarioModel.from_spec(spec))
    assert pair.tangential == "linear_history" and wall.tangential == "linear_nohistory"
    import os

    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        lmp = new_lammps()
        lmp.commands_string(split_run(deck.input_text))
        assert lmp.extract_variable("kN_pp") == pytest.approx(1e6 / math.sqrt(0.05), rel=1e-14)
        assert lmp.extract_variable("kN_wall") == pytest.approx(5e6 / math.sqrt(0.1), rel=1e-14)
        name, *args = lmp.extract_variable("tang_pp").split()
        assert name == "linear_history" and list(map(float, args)) == [1e4, 0.0, 0.5]
        name, *args = lmp.extract_variable("tang_wall").split()
        assert name == "linear_nohistory" and list(map(float, args)) == [1.0, 1e30]
        mass = lmp.numpy.extract_atom("rmass")[: lmp.get_natoms()]
        radius = lmp.numpy.extract_atom("radius")[: lmp.get_natoms()]
        assert np.allclose(mass, np.pi * radius**2)  # 2-d discs of areal density 1
        lmp.close()
    finally:
        os.chdir(cwd)
    assert pair.k_N == pytest.approx(1e6 / math.sqrt(0.05))


def test_static_friction_tube_runs(tmp_path, tube_spec_file):
    out = tmp_path / "mu"
    sets = [
        "run.steps=1000",
        "contact.mu=0.5",
        "contact.gamma_t=0",
        "wall.mu=0.9",
        "wall.gamma_t=0",
        "run.dump=false",
    ]
    granwaves(
        "run",
        tube_spec_file,
        "-o",
        out,
        "--quiet",
        "--no-plot",
        *[a for s in sets for a in ("--set", s)],
        check=True,
    )
    f = Fields.load(out / "fields.npz")
    assert (f.count.sum(axis=1) == 225).all()
    assert not (out / "dump.lammpstrj").exists()


def test_lammps_error_exit_1_with_error_line_and_failed_manifest(tmp_path, tube_spec_file):
    # soft walls and a fast sideways start: discs go through the wall and are lost
    start = tmp_path / "start.csv"
    start.write_text("x,y,vx,vy,radius\n0.5,5.0,3000.0,0.0,0.1\n0.5,10.0,-3000.0,0.0,0.1\n")
    out = tmp_path / "lost"
    proc = granwaves(
        "run",
        tube_spec_file,
        "-o",
        out,
        "--quiet",
        "--set",
        'particles.init="file"',
        "--set",
        f'particles.init_file="{start}"',
        "--set",
        "wall.kn=1.0",
        "--set",
        "run.steps=2000",
    )
    assert proc.returncode == 1, proc.stderr
    assert "ERROR" in proc.stderr and "Lost atoms" in proc.stderr
    assert "Traceback" not in proc.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "failed" and "Lost atoms" in manifest["error"]
    assert not (out / "fields.npz").exists()
