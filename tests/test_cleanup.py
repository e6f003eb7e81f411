"""Issue 24: no /dev/shm file left by any run, and SIGHUP handled like SIGTERM (real
LAMMPS runs, real signals). Each run gets a private /dev/shm (a mount namespace), so
what it leaves is seen apart from whatever else runs on the machine."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import GRANWAVES

#: runs the command in the background with a fresh tmpfs on /dev/shm, then lists it
PRIVATE_SHM = """mount -t tmpfs tmpfs /dev/shm || exit 97
"$@" &
echo $! > "$PIDFILE"
wait $!
echo "rc=$?"
echo "left:$(ls /dev/shm | tr '\\n' ' ')"
"""


def _private_shm(tmp_path: Path, *command) -> tuple[subprocess.Popen, Path]:
    if os.geteuid() != 0:
        pytest.fail("a private /dev/shm needs a mount namespace, so root (as CI runs)")
    script = tmp_path / "private_shm.sh"
    script.write_text(PRIVATE_SHM)
    pidfile = tmp_path / "pid"
    env = dict(os.environ, PIDFILE=str(pidfile), PYTHONWARNINGS="ignore")
    proc = subprocess.Popen(
        ["unshare", "--mount", "--propagation", "private", "sh", str(script), *map(str, command)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    return proc, pidfile


def _result(proc: subprocess.Popen) -> tuple[int, list[str], str]:
    out, err = proc.communicate(timeout=120)
    assert "rc=" in out, (out, err)
    rc = int(out.split("rc=")[1].split()[0])
    left = out.split("left:")[1].split()
    return rc, left, err


def test_a_lammps_run_and_a_sweep_leave_no_shared_memory(tmp_path, tube_spec_file):
    sets = ["--set", "run.steps=500", "--set", "run.dump=false"]
    proc, _ = _private_shm(
        tmp_path, *GRANWAVES, "run", tube_spec_file, "-o", tmp_path / "run", "--quiet", *sets
    )
    rc, left, err = _result(proc)
    assert rc == 0, err
    assert left == [], f"left in /dev/shm: {left}"
    sweep = tmp_path / "s.toml"
    sweep.write_text(
        f'base = "{tube_spec_file}"\n[set]\n"run.steps" = 500\n"run.dump" = false\n'
        '[grid]\n"particles.seed" = [1, 2]\n'
    )
    proc, _ = _private_shm(
        tmp_path, *GRANWAVES, "sweep", sweep, "-o", tmp_path / "sw", "-j", "1", "--quiet"
    )
    rc, left, err = _result(proc)
    assert rc == 0 and left == [], (err, left)


@pytest.mark.parametrize("sig", [signal.SIGHUP, signal.SIGTERM], ids=["SIGHUP", "SIGTERM"])
def test_a_signal_mid_run_records_failed_and_leaves_nothing(tmp_path, tube_spec_file, sig):
    """A closed terminal (SIGHUP) ends a run as SIGTERM does: manifest "failed"
    ("interrupted"), exit 130, the LAMMPS worker finalises MPI (no /dev/shm file)."""
    out = tmp_path / "run"
    proc, pidfile = _private_shm(
        tmp_path, *GRANWAVES, "run", tube_spec_file, "-o", out, "--quiet",
        "--set", "run.steps=3000000", "--set", "run.dump=false",
    )  # fmt: skip
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if json.loads((out / "manifest.json").read_text())["status"] == "running":
                if (out / "log.lammps").is_file() and "Step" in (out / "log.lammps").read_text():
                    break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.05)
    else:
        proc.kill()
        pytest.fail("the run did not start")
    time.sleep(0.3)
    os.kill(int(pidfile.read_text()), sig)
    rc, left, err = _result(proc)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "failed" and manifest["error"] == "interrupted", manifest
    assert rc == 130 and "interrupted" in err, err
    assert left == [], f"left in /dev/shm: {left}"


def test_lammps_in_the_calling_process_leaves_no_shared_memory(tmp_path):
    """An in-process LAMMPS instance (validate, report, the API's sessions) is closed and
    MPI finalised when the process exits."""
    code = (
        "from granwaves.engines.lammps_session import new_lammps\n"
        "lmp = new_lammps(); lmp.command('units cgs')\n"
        "import os; print('during:', [f for f in os.listdir('/dev/shm')])\n"
    )
    proc, _ = _private_shm(tmp_path, sys.executable, "-c", code)
    rc, left, err = _result(proc)
    assert rc == 0, err
    assert left == [], f"left in /dev/shm: {left}"
