"""Issue 24: the last tracebacks and wrong messages -- exit 2 naming the key, the file or
the row; bounds that the engines impose, checked before anything runs."""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest
from conftest import GRANWAVES, granwaves

import granwaves as gw
from granwaves.errors import InputError


def _refused(proc, *needles):
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr and len(proc.stderr.splitlines()) == 1, proc.stderr
    for n in needles:
        assert n in proc.stderr, proc.stderr


@pytest.mark.parametrize("command", ["run", "deck"])
def test_negative_seed_is_refused_naming_the_key(tmp_path, tube_spec_file, command):
    extra = ["--engine", "numpy"] if command == "run" else []
    proc = granwaves(command, tube_spec_file, "-o", tmp_path / "o", "--set", "particles.seed=-1",
                     *extra)  # fmt: skip
    _refused(proc, "particles.seed")
    assert not (tmp_path / "o").exists()


def test_negative_seed_in_the_api_and_a_sweep_grid(tmp_path, tube_spec_file):
    with pytest.raises(InputError, match="particles.seed"):
        _ = gw.load_scenario(tube_spec_file, {"particles.seed": -1}).spec
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{tube_spec_file}"\n[grid]\n"particles.seed" = [1, -1]\n')
    proc = granwaves("sweep", sweep, "-o", tmp_path / "sw", "--engine", "numpy", "-j", "1")
    _refused(proc, "particles.seed", "seed-1")  # the point, before the sweep starts
    assert not (tmp_path / "sw").exists()


@pytest.mark.parametrize(
    "setting, needle",
    [
        ("run.bin_height=1e-9", "bins"),
        ("run.steps=1e12", "run.steps"),
        ("run.steps=2147483648", "2^31 - 1"),
    ],
)
def test_engine_bounds_name_the_key(tmp_path, tube_spec_file, setting, needle):
    proc = granwaves("deck", tube_spec_file, "-o", tmp_path / "d", "--set", setting)
    _refused(proc, needle, setting.split("=")[0])


def test_largest_step_count_lammps_runs_is_accepted(tube_spec_file):
    from granwaves.scenario import load

    spec = load(tube_spec_file, ["run.steps=2147483647", "run.sample_every=100000"])
    assert spec["run"]["steps"] == 2**31 - 1


@pytest.mark.parametrize("content", [os.urandom(200), "[run]\nsteps = 10\n".encode("utf-16")])
def test_undecodable_scenario_is_named(tmp_path, content):
    spec = tmp_path / "bad.toml"
    spec.write_bytes(b"\xff\xfe" + content)
    proc = granwaves("deck", spec, "-o", tmp_path / "d")
    _refused(proc, "bad.toml", "UTF-8")


def test_fifo_scenario_does_not_hang(tmp_path):
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)
    proc = subprocess.run(
        [*GRANWAVES, "deck", str(fifo), "-o", str(tmp_path / "d")],
        capture_output=True,
        text=True,
        timeout=30,
    )
    _refused(proc, "not a regular file")


def _init_spec(tmp_path, tube_spec_file, csv_bytes: bytes | None, directory=False):
    init = tmp_path / "init.csv"
    if directory:
        init.mkdir()
    else:
        init.write_bytes(csv_bytes)
    return ["--set", "particles.init=file", "--set", f"particles.init_file={init}"]


def test_init_csv_nan_random_bytes_and_directory(tmp_path, tube_spec_file):
    rows = b"x,y,vx,vy,radius\n0.5,1.0,0,0,0.1\n0.5,nan,0,0,0.1\n"
    sets = _init_spec(tmp_path, tube_spec_file, rows)
    proc = granwaves("deck", tube_spec_file, "-o", tmp_path / "d", *sets)
    _refused(proc, "init.csv", "line 3", "y = nan")
    sets = _init_spec(tmp_path, tube_spec_file, b"x,y,vx,vy,radius\n0.5,1.0,inf,0,0.1\n")
    _refused(granwaves("deck", tube_spec_file, "-o", tmp_path / "d", *sets), "vx = inf")
    sets = _init_spec(tmp_path, tube_spec_file, os.urandom(300))
    _refused(granwaves("deck", tube_spec_file, "-o", tmp_path / "d", *sets), "init.csv", "UTF-8")
    (tmp_path / "init.csv").unlink()
    sets = _init_spec(tmp_path, tube_spec_file, None, directory=True)
    _refused(granwaves("deck", tube_spec_file, "-o", tmp_path / "d", *sets), "is a directory")


def test_numpy_integers_are_integers(tube_spec_file):
    s = gw.load_scenario(
        tube_spec_file, {"run.steps": np.int64(2000), "particles.count": np.int32(9)}
    )
    assert s.spec["run"]["steps"] == 2000 and type(s.spec["run"]["steps"]) is int
    assert s.spec["particles"]["count"] == 9
    with pytest.raises(InputError, match="run.steps"):
        _ = gw.load_scenario(tube_spec_file, {"run.steps": np.bool_(True)}).spec
    with pytest.raises(InputError, match="run.steps"):
        _ = gw.load_scenario(tube_spec_file, {"run.steps": float("nan")}).spec


def test_a_key_in_both_set_and_grid_is_refused(tmp_path, tube_spec_file):
    sweep = tmp_path / "s.toml"
    sweep.write_text(
        f'base = "{tube_spec_file}"\n[set]\n"run.steps" = 1000\n[grid]\n"run.steps" = [10, 20]\n'
    )
    _refused(granwaves("sweep", sweep, "-o", tmp_path / "sw"), "run.steps", "[set] and [grid]")


def test_89_degree_hopper_with_two_discs_packs():
    """Issue 24 found "count too high" for two discs in an 89 degree hopper; since the
    lattice start fills rows with the discs' own diameters when the relaxed square
    lattice cannot be made overlap-free (issue 21), it packs: inside the walls, apart."""
    import numpy as np

    from granwaves.runner import prepare
    from granwaves.scenario import load

    spec = load(
        None,
        [
            "geometry.kind=hopper",
            "geometry.half_angle_deg=89",
            "particles.count=2",
            "particles.init=lattice",
        ],
    )
    packing = prepare(spec, "lammps").packing
    x, r = np.asarray(packing.x), np.asarray(packing.radius)
    assert len(r) == 2
    assert np.hypot(*(x[0, :2] - x[1, :2])) >= r[0] + r[1]
    tan = np.tan(np.radians(89.0))
    w0 = spec["geometry"]["width"]
    for (xi, yi), ri in zip(x[:, :2], r, strict=True):
        assert yi >= 0
        # distance to the walls x = -y tan(theta) and x = W0 + y tan(theta)
        assert (xi + yi * tan) / np.hypot(1, tan) >= ri * (1 - 1e-9)
        assert (w0 + yi * tan - xi) / np.hypot(1, tan) >= ri * (1 - 1e-9)
