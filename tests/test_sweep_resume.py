"""Resuming a sweep whose points an interrupted run left unfinished (issue 21): the
leftovers of a dead run are cleared and the point is run again and counted; a lock held
by a live process is respected; a point that fails before its run directory is written
(the settling of ``init = "settled"``) is recorded as failed, not left "pending"."""

from __future__ import annotations

import fcntl
import json

import pandas as pd
from conftest import granwaves

from granwaves.sweep.plan import load_plan


def _sweep_file(tmp_path, tube_spec_file, extra: str = "") -> object:
    f = tmp_path / "s.toml"
    f.write_text(
        f'base = "{tube_spec_file}"\n[set]\n"run.steps" = 1000\n"run.dump" = false\n'
        f'{extra}[grid]\n"particles.seed" = [1, 2]\n'
    )
    return f


def _started(run_dir) -> str:
    return json.loads((run_dir / "manifest.json").read_text())["started"]


def test_resume_reruns_an_interrupted_point_and_respects_a_live_lock(tmp_path, tube_spec_file):
    f = _sweep_file(tmp_path, tube_spec_file)
    out = tmp_path / "sw"
    assert granwaves("sweep", f, "-o", out).returncode == 0
    done, cut = (out / "runs" / p.run_id for p in load_plan(f))
    started = _started(done)
    # the point `cut` as a killed run leaves it: files of the run, no manifest
    for p in cut.iterdir():
        if p.name != ".lock":
            p.unlink()
    (cut / "deck.lmp").write_text("# half-written\n")
    (cut / "particles.data").write_text("granwaves particles\n")
    # while another live process holds its lock, the point is not touched
    with open(cut / ".lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        busy = granwaves("sweep", f, "-o", out)
    assert busy.returncode == 1, busy.stderr
    assert "another live process holds" in busy.stderr and cut.name in busy.stderr
    table = pd.read_csv(out / "results.csv").set_index("run_id")
    assert table.loc[cut.name, "status"] == "pending" and table.loc[done.name, "seeds"] == 1
    assert (cut / "deck.lmp").read_text() == "# half-written\n"
    # the lock released (its process gone): the leftovers are cleared, the point runs
    again = granwaves("sweep", f, "-o", out)
    assert again.returncode == 0, again.stderr
    table = pd.read_csv(out / "results.csv").set_index("run_id")
    assert (table["status"] == "ok").all() and (table["seeds"] == 2).all()
    assert json.loads((cut / "manifest.json").read_text())["status"] == "ok"
    assert "half-written" not in (cut / "deck.lmp").read_text()
    assert _started(done) == started  # the finished point was not run again


def test_a_settling_that_fails_is_recorded_and_counted(tmp_path, tube_spec_file, monkeypatch):
    """wall.kn = 1: the discs fall through the settling floor ("Lost atoms") before the
    run directory is written; the point is failed with that reason, not "pending"."""
    monkeypatch.setenv("GRANWAVES_SETTLE_CACHE", str(tmp_path / "cache"))
    extra = '"particles.init" = "settled"\n"wall.kn" = 1.0\n"particles.count" = 60\n'
    f = _sweep_file(tmp_path, tube_spec_file, extra + '"geometry.length" = 5.0\n')
    out = tmp_path / "sw"
    proc = granwaves("sweep", f, "-o", out)
    assert proc.returncode == 1
    table = pd.read_csv(out / "results.csv")
    assert (table["status"] == "failed").all() and (table["seeds"] == 2).all()
    for error in table["error"]:
        assert "failed before the run" in error and "settling" in error
        assert "Lost atoms" in error
