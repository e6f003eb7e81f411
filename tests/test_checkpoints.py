"""Checkpoints and ``granwaves run --resume DIR`` (issue 25 item 9).

A run killed after a checkpoint and resumed gives the uninterrupted run's outputs:
bit for bit with both engines, in 2-d (the frictional tube: pair and wall history
springs) and in 3-d (the frictional pipe), because the run itself makes at each
checkpoint the set-up its resume makes (granwaves.engines.lammps_checkpoint.settle).
That set-up changes a run against one without checkpoints only at round-off: measured
here, with a negative control (the set-up without the half-step velocities changes a
sliding contact's spring by far more).
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import granwaves, interrupted_run

from granwaves import scenario
from granwaves.checkpoint import chunks_between
from granwaves.engines.lammps_checkpoint import save_forces, saved_forces, settle
from granwaves.engines.lammps_engine import split_run
from granwaves.engines.lammps_session import LammpsSession
from granwaves.errors import InputError
from granwaves.runner import Finished, resume_run, run_scenario

WORKFLOWS = Path(__file__).resolve().parent.parent / "workflows"
#: the frictional tube: sliding pair and wall contacts (history springs), 225 discs
TUBE = ["run.steps=6000", "run.checkpoint_every=1000", "contact.mu=0.5", "wall.mu=0.5"]
#: the frictional 3-d pipe (60 spheres, workflows/pipe.toml)
PIPE = ["run.steps=4000", "run.checkpoint_every=1000", "contact.mu=0.5", "wall.mu=0.5"]
OUTPUTS = ("bins.chunk", "dump.lammpstrj", "overlaps.dat", "outflow.dat")


def _same_outputs(a: Path, b: Path) -> None:
    """Every output file byte for byte, the fields array for array, the manifests' record."""
    for name in OUTPUTS:
        if (a / name).exists() or (b / name).exists():
            assert (a / name).read_bytes() == (b / name).read_bytes(), name
    fa, fb = np.load(a / "fields.npz"), np.load(b / "fields.npz")
    assert sorted(fa.files) == sorted(fb.files)
    for key in fa.files:
        assert np.array_equal(fa[key], fb[key]), key
    ma, mb = (json.loads((d / "manifest.json").read_text()) for d in (a, b))
    for key in ("steps", "samples", "mean_vy", "max_overlap_over_diameter", "spec_hash"):
        assert ma[key] == mb[key], key
    assert not list(b.glob("checkpoint.*")) and not list(b.glob("*.part"))


@pytest.fixture(scope="module")
def tube_reference(tmp_path_factory) -> tuple[dict, Path]:
    """The frictional tube with checkpoints, uninterrupted (LAMMPS)."""
    spec = scenario.load(WORKFLOWS / "tube.toml", TUBE)
    out = tmp_path_factory.mktemp("ref") / "run"
    run_scenario(spec, out, "lammps", quiet=True, plot=False)
    return spec, out


def test_chunks_end_on_every_checkpoint_step():
    assert chunks_between(0, 2500, 1000, 0) == [1000, 1000, 500]
    assert chunks_between(0, 2500, 1000, 700) == [700, 700, 700, 400]
    assert chunks_between(0, 2500, 1000, 2000) == [1000, 1000, 500]
    assert chunks_between(1400, 2500, 1000, 700) == [700, 400]
    assert chunks_between(3000, 3000, 1000, 700) == [0]


def test_killed_lammps_run_resumed_from_the_cli_equals_the_uninterrupted_run(
    tube_reference, tmp_path
):
    """SIGKILL after the first checkpoint, then ``granwaves run --resume DIR``."""
    spec, reference = tube_reference
    out = tmp_path / "killed"
    sets = [a for s in TUBE for a in ("--set", s)]
    cmd = [sys.executable, "-m", "granwaves", "run", str(WORKFLOWS / "tube.toml"), *sets]
    proc = subprocess.Popen([*cmd, "-o", str(out), "--quiet", "--no-plot"])
    deadline = time.monotonic() + 60
    while not (out / "checkpoint.json").exists() and proc.poll() is None:
        assert time.monotonic() < deadline
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    state = json.loads((out / "checkpoint.json").read_text())
    assert json.loads((out / "manifest.json").read_text())["status"] == "running"
    assert 0 < state["step"] < 6000
    # the same scenario changed: refused, exit 2, naming the key; nothing is touched
    changed = granwaves("run", WORKFLOWS / "tube.toml", *sets, "--set", "contact.mu=0.3",
                        "--resume", out)  # fmt: skip
    assert changed.returncode == 2 and "contact.mu" in changed.stderr, changed.stderr
    assert "Traceback" not in changed.stderr
    resumed = granwaves("run", "--resume", out, "--quiet", "--no-plot")
    assert resumed.returncode == 0, resumed.stderr
    _same_outputs(reference, out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert [r["from_step"] for r in manifest["resumed"]] == [state["step"]]
    with pytest.raises(Finished, match="finished run"):
        resume_run(out)


def test_lammps_3d_pipe_resume_is_bit_for_bit(tmp_path, monkeypatch):
    spec = scenario.load(WORKFLOWS / "pipe.toml", PIPE)
    run_scenario(spec, tmp_path / "a", "lammps", quiet=True, plot=False)
    interrupted_run(monkeypatch, spec, tmp_path / "b", "lammps", at=2000)
    resume_run(tmp_path / "b", spec, quiet=True, plot=False)
    _same_outputs(tmp_path / "a", tmp_path / "b")


def test_numpy_resume_is_bit_for_bit_and_refusals(tmp_path, monkeypatch):
    """The numpy engine's pickled DEM continues exactly (history springs, neighbour lists,
    the integrator's state); then the refusals of a directory that cannot be resumed."""
    sets = ["particles.count=40", "run.steps=800", "run.checkpoint_every=200", *TUBE[2:]]
    spec = scenario.load(WORKFLOWS / "tube.toml", sets)
    run_scenario(spec, tmp_path / "a", "numpy", quiet=True, plot=False)
    interrupted_run(monkeypatch, spec, tmp_path / "b", "numpy", at=400)
    assert json.loads((tmp_path / "b" / "checkpoint.json").read_text())["step"] == 400
    shutil.copytree(tmp_path / "b", tmp_path / "c")
    resume_run(tmp_path / "b", spec, quiet=True, plot=False)
    _same_outputs(tmp_path / "a", tmp_path / "b")
    c = tmp_path / "c"
    (c / "bins.chunk").write_text("cut short\n")  # changed since the checkpoint
    with pytest.raises(InputError, match="shorter than at the checkpoint"):
        resume_run(c, spec, quiet=True, plot=False)
    (c / "checkpoint.json").unlink()
    with pytest.raises(InputError, match="has no checkpoint"):
        resume_run(c, spec)
    with pytest.raises(InputError, match="holds no run"):
        resume_run(tmp_path / "empty")


def test_checkpoint_key_refusals():
    with pytest.raises(InputError, match="multiple of run.sample_every=100"):
        scenario.load(WORKFLOWS / "tube.toml", ["run.checkpoint_every=150"])
    from granwaves.engines import get_engine
    from granwaves.model import ScenarioModel

    model = ScenarioModel.from_spec(
        scenario.load(WORKFLOWS / "tube.toml", ["run.checkpoint_every=1000"])
    )
    with pytest.raises(InputError, match="run.checkpoint_every > 0"):
        get_engine("liggghts", 1).check(model)
    with pytest.raises(InputError, match="run.checkpoint_every > 0"):
        get_engine("lammps", 2).check(model)


def _trajectory(directory: Path, steps: int, after: int, how: str) -> tuple:
    """x, v of the tube's deck ``after`` steps past a checkpoint at ``steps``: ``how`` =
    "none" (no checkpoint), "settle" (what a checkpoint does) or "naive" (the set-up and
    the forces put back, with the full-step velocities)."""
    setup = split_run((directory / "deck.lmp").read_text())
    s = LammpsSession(directory, setup, log_file="session.lammps")
    try:
        s.advance(steps)
        if how != "none":
            save_forces(s.lmp, directory / "f.bin")
        if how == "settle":
            settle(s, directory / "f.bin", inertia=0.0)
        elif how == "naive":
            s.command("run 0 pre yes post no")
            f = s.lmp.extract_atom("f")
            for i, values in saved_forces(s.lmp, directory / "f.bin"):
                f[i][0], f[i][1], f[i][2] = values[:3]
        s.advance(after)
        return s.atoms("x"), s.atoms("v")
    finally:
        s.abort()


def test_a_checkpoint_changes_the_lammps_run_at_round_off_only(tube_reference, tmp_path):
    """Measured on the frictional tube at step 2000 (a sliding pair then): 100 steps on,
    positions differ by one ulp of y ~ 15 cm (1.8e-15 cm), velocities by < 1e-12 cm/s.
    The negative control, the set-up with full-step velocities, moves a disc 3.7e-7 cm
    in those 100 steps (LAMMPS re-scales the sliding spring in the set-up)."""
    _, reference = tube_reference
    shutil.copy(reference / "deck.lmp", tmp_path / "deck.lmp")
    shutil.copy(reference / "particles.data", tmp_path / "particles.data")
    length = 15.0
    plain = _trajectory(tmp_path, 2000, 100, "none")

    def off(other) -> tuple[float, float]:
        dx = plain[0] - other[0]
        dx[:, 1] -= length * np.round(dx[:, 1] / length)
        return float(np.abs(dx).max()), float(np.abs(plain[1] - other[1]).max())

    dx, dv = off(_trajectory(tmp_path, 2000, 100, "settle"))
    ulp = float(np.spacing(length))
    assert dx <= 2 * ulp and dv < 1e-12, (dx, dv)
    dx_naive, _ = off(_trajectory(tmp_path, 2000, 100, "naive"))
    assert dx_naive > 1e-8, dx_naive
