"""The SLURM executor and cluster bundles against a real single-node SLURM."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
from conftest import granwaves, interrupted_run, write_sweep

GRID4 = '"particles.count" = [150, 225]\n"particles.seed" = [1, 2]'
VOLATILE = ["wall_s", "steps_per_s"]


def test_slurm_sweep_equals_local_sweep(slurm_cluster, tmp_path, tube_spec_file):
    f = write_sweep(tmp_path / "s.toml", tube_spec_file, GRID4)
    local, slurm = tmp_path / "local", tmp_path / "slurm"
    assert granwaves("sweep", f, "-o", local, "-j", "2").returncode == 0
    proc = granwaves("sweep", f, "-o", slurm, "--executor", "slurm")
    assert proc.returncode == 0, proc.stderr
    a = pd.read_csv(local / "results.csv").drop(columns=VOLATILE)
    b = pd.read_csv(slurm / "results.csv").drop(columns=VOLATILE)
    assert (b["status"] == "ok").all() and len(b) == 4
    # one process per run either way: the runs are bit-identical, so is the table
    pd.testing.assert_frame_equal(a, b)
    assert len(list((slurm / "slurm").glob("*_*.out"))) == 4  # one log per array task


def test_slurm_no_wait_then_collect(slurm_cluster, tmp_path, tube_spec_file):
    f = write_sweep(tmp_path / "s.toml", tube_spec_file, '"particles.seed" = [1, 2]')
    out = tmp_path / "sw"
    proc = granwaves("sweep", f, "-o", out, "--executor", "slurm", "--no-wait")
    assert proc.returncode == 0, proc.stderr
    job = (out / "slurm" / "job_id").read_text().strip()
    _wait_for(job)
    assert granwaves("sweep", "--collect", out).returncode == 0
    table = pd.read_csv(out / "results.csv")
    assert (table["status"] == "ok").all() and len(table) == 2


def _wait_for(job: str, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        out = subprocess.run(["squeue", "-h", "-j", job], capture_output=True, text=True)
        if out.returncode == 0 and not out.stdout.strip():
            return
        time.sleep(0.5)
    raise AssertionError(f"job {job} did not finish")


def test_bundle_array_runs_with_plain_lammps_on_slurm(slurm_cluster, tmp_path, tube_spec_file):
    f = write_sweep(tmp_path / "s.toml", tube_spec_file, '"particles.count" = [150, 225]')
    bundle = tmp_path / "bundle"
    proc = granwaves("deck", f, "-o", bundle)
    assert proc.returncode == 0, proc.stderr
    for name in ("array.sbatch", "run_ids.txt", "README.md", "sweep_plan.json"):
        assert (bundle / name).is_file()
    run_ids = (bundle / "run_ids.txt").read_text().split()
    assert len(run_ids) == 2
    # the cluster has plain LAMMPS and no granwaves: only lmp on PATH in the job
    env = dict(os.environ, LMP=str(Path(sys.executable).parent / "lmp"))
    sub = subprocess.run(
        ["sbatch", "--parsable", "array.sbatch"],
        cwd=bundle,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    _wait_for(sub.stdout.strip().split(";")[0])
    for r in run_ids:
        assert "Total wall time" in (bundle / "runs" / r / "log.lammps").read_text()
    proc = granwaves("sweep", "--collect", bundle)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(bundle / "results.csv")
    assert (table["status"] == "ok").all() and sorted(table["run_id"]) == sorted(run_ids)
    assert (table["mean_vy"] < 0).all()


def test_slurm_array_limit_progress_and_wait_timeout(
    slurm_cluster, tmp_path, tube_spec_file, monkeypatch
):
    """--array-limit N throttles the array (%N); the SLURM path reports each finished
    point from the run manifests; wait() gives up after its timeout, polling with a
    growing pause (issue 24); a re-submitted array continues a point's killed run from
    its checkpoint, bit for bit (issue 25 item 9)."""
    from granwaves.errors import RunFailed
    from granwaves.sweep import slurm
    from granwaves.sweep.batch import run_points
    from granwaves.sweep.plan import load_plan

    assert list(zip(range(6), slurm.poll_intervals(1.0, 1.5, 3.0), strict=False)) == [
        (0, 1.0), (1, 1.5), (2, 2.25), (3, 3.0), (4, 3.0), (5, 3.0)
    ]  # fmt: skip
    f = tmp_path / "s.toml"
    f.write_text(
        f'base = "{tube_spec_file}"\n[set]\n"particles.count" = 30\n"run.steps" = 3000\n'
        '"run.dump" = false\n"run.checkpoint_every" = 1000\n[grid]\n"particles.seed" = [1, 2, 3]\n'
    )
    points, out = load_plan(f), tmp_path / "sw"
    jobs = []
    run_points(points, out, str(f), executor="slurm", engine="numpy", wait=False,
              array_limit=1, on_submit=jobs.append)  # fmt: skip
    script = (out / "slurm" / "array.sbatch").read_text()
    assert "#SBATCH --array=0-2%1" in script
    shown = subprocess.run(["scontrol", "show", "job", jobs[0]], capture_output=True, text=True)
    assert "ArrayTaskThrottle=1" in shown.stdout, shown.stdout
    t0 = time.monotonic()
    try:
        slurm.wait(jobs[0], timeout_s=0.3)
        timed_out = False
    except RunFailed as exc:
        timed_out = "still running" in str(exc)
    assert timed_out and time.monotonic() - t0 < 5
    _wait_for(jobs[0])
    # a second array over the same plan: every point is reported from its manifest
    for p in points[:2]:  # two damaged points must run again
        (out / "runs" / p.run_id / "fields.npz").write_bytes(os.urandom(500))
    killed = out / "runs" / points[2].run_id  # the third killed at step 2000: continued
    uninterrupted = (killed / "bins.chunk").read_bytes()
    interrupted_run(monkeypatch, points[2].spec, killed, "numpy", at=2000)
    rows: list[dict] = []
    table = run_points(points, out, str(f), executor="slurm", engine="numpy",
                      array_limit=2, on_row=rows.append)  # fmt: skip
    assert sorted(r["run_id"] for r in rows) == sorted(p.run_id for p in points)
    assert sorted(r.get("skipped", False) for r in rows) == [False, False, False]
    assert [r["status"] for r in table] == ["ok", "ok", "ok"]
    assert json.loads((killed / "manifest.json").read_text())["resumed"][0]["from_step"] == 2000
    assert (killed / "bins.chunk").read_bytes() == uninterrupted
