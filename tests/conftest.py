"""Shared fixtures: real LAMMPS runs of a short paper tube, made once per session."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

GRANWAVES = [sys.executable, "-m", "granwaves"]

#: A short version of the paper's tube: same physics, fewer steps.
SHORT_TUBE = ["run.steps=4000", "run.sample_every=100"]


def granwaves(*args: str, cwd: str | Path | None = None, check: bool = False):
    """Run the real command line; return the CompletedProcess."""
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    proc = subprocess.run(
        [*GRANWAVES, *map(str, args)], capture_output=True, text=True, cwd=cwd, env=env
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"granwaves {args} failed ({proc.returncode}):\n{proc.stderr}")
    return proc


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def tube_spec_file(repo_root) -> Path:
    return repo_root / "workflows" / "tube.toml"


@pytest.fixture(scope="session")
def short_tube_run(tmp_path_factory, tube_spec_file) -> Path:
    """One short LAMMPS tube run (4000 steps, dump on) through the CLI."""
    out = tmp_path_factory.mktemp("short_tube") / "run"
    sets = [a for s in SHORT_TUBE for a in ("--set", s)]
    granwaves("run", tube_spec_file, "-o", out, "--quiet", *sets, check=True)
    return out


@pytest.fixture(scope="session")
def lmp_executable() -> str:
    exe = shutil.which(
        "lmp", path=os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])
    )
    if exe is None:
        pytest.fail("the lmp executable of the lammps wheel is not on PATH")
    return exe


@pytest.fixture(scope="session")
def slurm_cluster(tmp_path_factory):
    """A real single-node SLURM (munged + slurmctld + slurmd), started for these tests."""
    from slurm_cluster import SlurmCluster

    if os.geteuid() != 0:
        pytest.fail("the SLURM tests start real daemons and need root (as CI runs)")
    cluster = SlurmCluster(tmp_path_factory.mktemp("slurm"))
    cluster.start()
    yield cluster
    cluster.stop()


def write_sweep(path: Path, base: Path, grid: str, extra: str = "") -> Path:
    """A small sweep file of short tube runs."""
    path.write_text(
        f'base = "{base}"\n{extra}\n[set]\n"run.steps" = 1500\n"run.dump" = false\n'
        f'"run.sample_every" = 100\n[grid]\n{grid}\n'
    )
    return path


def interrupted_run(monkeypatch, spec: dict, directory: Path, engine: str, at: int) -> None:
    """The run of ``spec`` stopped (Ctrl-C) at its first progress report at or after step
    ``at``, as a killed job leaves it (a checkpoint, a manifest that is not ``ok``)."""
    from granwaves import runner

    def bar(total, quiet):
        def update(done: int) -> None:
            if done >= at:
                raise KeyboardInterrupt

        return update, (lambda: None)

    with monkeypatch.context() as m:
        m.setattr(runner, "_progress_bar", bar)
        with pytest.raises(KeyboardInterrupt):
            runner.run_scenario(spec, directory, engine, quiet=True, plot=False)
