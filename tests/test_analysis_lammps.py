"""The analysis on real LAMMPS runs of the paper's tube (short ones, for the test time).

* the dump binned by :class:`granwaves.dumpbins.DumpFields` reproduces the
  in-run ``fields.npz`` (counts exactly; vy, wall force, mass to the dump's precision);
* ``granwaves analyze`` runs end to end on a run's directory and fills analysis.json.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from granwaves.dumpbins import fields_from_dump
from granwaves.fields import load_fields
from granwaves.model import ScenarioModel
from granwaves.rundir import read_spec


def gw(*args) -> subprocess.CompletedProcess:
    script = Path(sys.executable).with_name("granwaves")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "granwaves"]
    env = dict(os.environ, PYTHONWARNINGS="ignore", MPLBACKEND="Agg")
    return subprocess.run([*cmd, *map(str, args)], capture_output=True, text=True, env=env)


def test_dump_fields_match_the_in_run_fields(short_tube_run):
    ref = load_fields(short_tube_run / "fields.npz")
    got = fields_from_dump(
        short_tube_run / "dump.lammpstrj", ScenarioModel.from_spec(read_spec(short_tube_run))
    )
    assert np.array_equal(got.count, ref.count)
    assert np.allclose(got.vy, ref.vy, atol=1e-4, equal_nan=True)
    assert got.has_forces and ref.has_forces
    scale = float(np.abs(ref.wall_fy).max()) or 1.0
    assert np.allclose(got.wall_fy, ref.wall_fy, atol=1e-6 * scale)
    assert np.allclose(got.mass, ref.mass, rtol=1e-6)
    assert np.allclose(got.time, ref.time)


def test_analyze_a_real_run(tmp_path, tube_spec_file):
    run = tmp_path / "tube"
    sets = ["--set", "run.steps=20000", "--set", "run.dump=false"]
    proc = gw("run", tube_spec_file, "-o", run, "--quiet", "--no-plot", *sets)
    assert proc.returncode == 0, proc.stderr
    proc = gw("analyze", run, "--json", "--skip", "0.2")
    assert proc.returncode == 0, proc.stderr
    a = json.loads(proc.stdout)
    assert a["runs"][0]["engine"] == "lammps" and a["N"] == 225
    assert a["mean_density"] == 15.0
    assert a["flux_density"]["filter_applied"] is True
    assert math.isfinite(a["flux_slope"]) and math.isfinite(a["flux_slope_err"])
    assert a["wave_status"] in ("ok", "no significant wave", "aliased")
    if a["wave_status"] == "ok":
        assert math.isfinite(a["wave_speed"]) and a["verdict"] is not None
    assert (run / "flux_density.png").exists() and (run / "waves.png").exists()


def test_three_seeds_of_the_n337_tube_give_one_upward_branch(tmp_path, tube_spec_file):
    """Issue 11's real-run test: three seeds of the N = 337 tube (100 000 steps, LAMMPS)
    analysed together give an upward branch found in all three runs, its error the
    scatter between the seeds, and the same branch list in analyze --json."""
    dirs = []
    for seed in (1, 2, 3):
        run = tmp_path / f"seed{seed}"
        sets = ["particles.count=337", f"particles.seed={seed}", "run.steps=100000"]
        sets += ["run.dump=false"]
        args = [a for s in sets for a in ("--set", s)]
        proc = gw("run", tube_spec_file, "-o", run, "--quiet", "--no-plot", *args)
        assert proc.returncode == 0, proc.stderr
        dirs.append(run)
    proc = gw("analyze", *dirs, "-o", tmp_path / "point", "--json", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    a = json.loads(proc.stdout)
    up = [b for b in a["branches"] if b["direction"] == "up" and not b["weak_only"]]
    assert up, a["branches"]
    lead = up[0]
    assert lead["n_runs"] == 3 and lead["speed"] > 0
    assert lead["speed_err_is_between_runs"] and lead["speed_err"] > 0
    assert len(lead["run_speeds"]) == 3 and len(set(lead["runs"])) == 3
    assert lead["verdict"] in ("kinetic", "dynamic", "advected", "undetermined")
    assert all(r["valid"] for r in a["runs"])
