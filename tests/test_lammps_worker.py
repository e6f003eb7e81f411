"""The worker process that runs LAMMPS for ``granwaves run`` on one rank."""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

from conftest import GRANWAVES


def test_a_refused_run_stops_the_prestarted_worker(tmp_path):
    from granwaves.cli import main
    from granwaves.engines import lammps_worker

    bad = tmp_path / "bad.toml"
    bad.write_text("[particles]\ncount = -3\n")
    assert main(["run", str(bad), "-o", str(tmp_path / "r"), "--quiet"]) == 2
    assert lammps_worker._spare is None


def _worker_pids(run: Path) -> list[int]:
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmdline = (entry / "cmdline").read_bytes().split(b"\0")
                cwd = Path((entry / "cwd").readlink())
            except OSError:
                continue
            if b"granwaves.engines.lammps_worker" in cmdline and cwd == run:
                pids.append(int(entry.name))
    return pids


def _long_run(tmp_path: Path, tube_spec_file) -> tuple[subprocess.Popen, Path, int]:
    """A ``granwaves run`` that would take hours, and the pid of its LAMMPS worker (in
    the run directory, LAMMPS started)."""
    run = (tmp_path / "r").resolve()
    args = ["run", tube_spec_file, "-o", run, "--quiet", "--no-plot"]
    args += ["--set", "run.steps=50000000", "--set", "run.dump=false"]
    proc = subprocess.Popen([*GRANWAVES, *map(str, args)], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        pids = _worker_pids(run)
        if pids and (run / "log.lammps").exists():  # the job is under way
            return proc, run, pids[0]
        time.sleep(0.05)
    proc.kill()
    raise AssertionError("no LAMMPS worker ran within 60 s")


def test_the_worker_runs_lammps_without_numpy_and_its_libquadmath(tmp_path, tube_spec_file):
    """The reason it exists: numpy's libquadmath registers printf handlers, and glibc
    then formats LAMMPS's whole dump through its slow path."""
    proc, run, pid = _long_run(tmp_path, tube_spec_file)
    try:
        maps = Path(f"/proc/{pid}/maps").read_text()
        parent = Path(f"/proc/{proc.pid}/maps").read_text()
    finally:
        proc.terminate()
        proc.communicate(timeout=30)
    assert "quadmath" in parent and "numpy" in parent  # the parent packs and analyses
    assert "quadmath" not in maps and "numpy" not in maps and "liblammps" in maps
    assert proc.returncode == 130


def test_a_worker_that_dies_mid_run_is_a_recorded_failure(tmp_path, tube_spec_file):
    proc, run, pid = _long_run(tmp_path, tube_spec_file)
    subprocess.run(["kill", "-KILL", str(pid)], check=True)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 1, err
    assert "Traceback" not in err and "LAMMPS worker process ended (signal 9)" in err, err
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["status"] == "failed" and "signal 9" in manifest["error"]


def test_runs_in_one_process_share_a_worker_and_match_a_fresh_process(
    tmp_path, tube_spec_file, short_tube_run
):
    """A sweep's pool process runs its points one after another in one worker: each
    point is a fresh LAMMPS instance, so it is the run a fresh process makes."""
    from conftest import SHORT_TUBE

    import granwaves as gw
    from granwaves.engines import lammps_worker

    overrides = dict(s.split("=", 1) for s in SHORT_TUBE)
    scenario = gw.load_scenario(tube_spec_file, {k: int(v) for k, v in overrides.items()})
    pids = []
    for name in ("a", "b"):
        gw.run(scenario, tmp_path / name, progress=False, plot=False)
        pids.append(lammps_worker._spare.proc.pid)
    assert pids[0] == pids[1]
    fresh = (short_tube_run / "dump.lammpstrj").read_bytes()
    for name in ("a", "b"):
        assert (tmp_path / name / "dump.lammpstrj").read_bytes() == fresh
        assert (tmp_path / name / "bins.chunk").read_bytes() == (
            short_tube_run / "bins.chunk"
        ).read_bytes()
