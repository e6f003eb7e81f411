"""Issue 24: sweep directories owned, damaged points rerun, --collect that never rewrites
a manifest it did not write, one set of analysis options per table, incremental
bookkeeping (numpy engine: tiny tubes of about 1.5 s each)."""

from __future__ import annotations

import csv
import json
import os
import shutil
from pathlib import Path

import pytest
from conftest import granwaves

GRID = '"particles.seed" = [1, 2]'


def _sweep_file(path: Path, base: Path, grid: str = GRID) -> Path:
    path.write_text(
        f'base = "{base}"\n[set]\n"particles.count" = 40\n"run.steps" = 8000\n'
        f'"run.dump" = false\n"run.sample_every" = 50\n[grid]\n{grid}\n'
    )
    return path


def _rows(out: Path) -> list[dict]:
    with open(out / "results.csv") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def done_sweep(tmp_path_factory, tube_spec_file) -> Path:
    """A finished two-point numpy sweep (copied by the tests that change it)."""
    tmp = tmp_path_factory.mktemp("owned")
    f = _sweep_file(tmp / "s.toml", tube_spec_file)
    out = tmp / "sweep"
    granwaves("sweep", f, "-o", out, "-j", "1", "--engine", "numpy", "--quiet", check=True)
    return out


def _copy(done_sweep: Path, tmp_path: Path) -> Path:
    out = tmp_path / "sweep"
    shutil.copytree(done_sweep, out)
    return out


def _sweep(f, out, *extra):
    return granwaves("sweep", f, "-o", out, "-j", "1", "--engine", "numpy", "--quiet", *extra)


def test_sweep_output_is_owned(done_sweep, tmp_path, tube_spec_file):
    out = _copy(done_sweep, tmp_path)
    before = (out / "results.csv").read_bytes(), (out / "sweep_plan.json").read_bytes()
    other = _sweep_file(tmp_path / "other.toml", tube_spec_file, '"particles.seed" = [7]')
    proc = _sweep(other, out)
    assert proc.returncode == 2 and "holds another sweep" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    assert ((out / "results.csv").read_bytes(), (out / "sweep_plan.json").read_bytes()) == before
    # a run directory, and a folder with a results.csv of the user's own
    run_dir = out / "runs" / os.listdir(out / "runs")[0]
    proc = _sweep(other, run_dir)
    assert proc.returncode == 2 and "is a run directory" in proc.stderr
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "results.csv").write_text("my,own\n1,2\n")
    proc = _sweep(other, mine)
    assert proc.returncode == 2 and (mine / "results.csv").read_text() == "my,own\n1,2\n"
    # the same sweep again is a resume (nothing rerun); --overwrite takes the directory
    proc = _sweep(tmp_path.parent / done_sweep.parent.name / "s.toml", out)
    assert proc.returncode == 0, proc.stderr
    proc = _sweep(other, mine, "--overwrite")
    assert proc.returncode == 0, proc.stderr
    assert [r["status"] for r in _rows(mine)] == ["ok"]


def test_resume_reruns_a_damaged_point(done_sweep, tmp_path):
    out = _copy(done_sweep, tmp_path)
    runs = sorted((out / "runs").iterdir())
    (runs[0] / "fields.npz").write_bytes(os.urandom(4000))
    started = [json.loads((r / "manifest.json").read_text())["started"] for r in runs]
    wall = [json.loads((r / "manifest.json").read_text())["wall_s"] for r in runs]
    proc = _sweep(done_sweep.parent / "s.toml", out)
    assert proc.returncode == 0, proc.stderr
    after = [json.loads((r / "manifest.json").read_text()) for r in runs]
    assert after[0]["wall_s"] != wall[0] or after[0]["started"] != started[0]  # rerun
    assert after[1]["wall_s"] == wall[1]  # the intact point was not
    from granwaves.fields import Fields

    Fields.load(runs[0] / "fields.npz")  # a real fields file again
    assert [r["status"] for r in _rows(out)] == ["ok", "ok"]


def test_collect_keeps_a_damaged_manifest_aside(done_sweep, tmp_path):
    out = _copy(done_sweep, tmp_path)
    runs = sorted((out / "runs").iterdir())
    garbage = os.urandom(300)
    (runs[0] / "manifest.json").write_bytes(garbage)
    spec = runs[1] / "spec.toml"
    spec.write_text(spec.read_text().replace("count = 40", "count = 300"))
    proc = granwaves("sweep", "--collect", out)
    assert "Traceback" not in proc.stderr and "kept aside" in proc.stderr
    assert (runs[0] / "manifest.damaged.json").read_bytes() == garbage  # kept as it was
    for r in runs:
        m = json.loads((r / "manifest.json").read_text())
        assert m["status"] == "failed" and "collect_saw" in m
    saw = json.loads((runs[1] / "manifest.json").read_text())["collect_saw"]
    assert any(p.startswith("spec.toml") for p in saw["problems"])
    assert [r["status"] for r in _rows(out)] == ["failed", "failed"]
    # and a resume reruns both
    assert _sweep(done_sweep.parent / "s.toml", out).returncode == 0
    assert [r["status"] for r in _rows(out)] == ["ok", "ok"]


def test_collect_does_not_mix_analysis_options(done_sweep, tmp_path):
    out = _copy(done_sweep, tmp_path)
    rows = _rows(out)
    assert len({r["analysis_options"] for r in rows}) == 1 and rows[0]["analysis_options"]
    run = out / "runs" / rows[0]["run_id"]
    granwaves("analyze", run, "--no-figures", "--skip", "0.1", "--blocks", "4", check=True)
    proc = granwaves("sweep", "--collect", out)
    assert "analysed" in proc.stderr
    again = _rows(out)
    assert [r["analysis_options"] for r in again] == [r["analysis_options"] for r in rows]
    assert [r["wave_speed"] for r in again] == [r["wave_speed"] for r in rows]


def test_table_rows_are_built_from_manifests_not_fields(done_sweep, monkeypatch):
    """A finished run's row reads its small JSON files only (mean_vy is in the manifest),
    and the incremental table equals the table rebuilt from the run directories."""
    from granwaves.fields import Fields
    from granwaves.sweep.bookkeeping import ResultsTable
    from granwaves.sweep.plan import read_plan
    from granwaves.sweep.table import table_rows

    keys, points = read_plan(done_sweep)
    rebuilt = table_rows(done_sweep, keys, points)

    def no_reading(*a, **k):
        raise AssertionError("fields.npz read for a finished run's row")

    monkeypatch.setattr(Fields, "load", no_reading)
    table = ResultsTable(done_sweep, keys, points)
    table.update(points[0].run_id)
    assert table.rows() == rebuilt
    assert all(r["mean_vy"] is not None for r in rebuilt)


def test_refused_api_sweep_leaves_no_sweep_toml(tmp_path, tube_spec_file):
    import granwaves as gw
    from granwaves.errors import InputError

    out = tmp_path / "new" / "sweep"
    plan = {"base": str(tube_spec_file), "grid": {"particles.count": [40, -5]}}
    with pytest.raises(InputError):
        gw.run_sweep(plan, out, engine="numpy")
    assert not (out / "sweep.toml").exists() and not out.exists()
