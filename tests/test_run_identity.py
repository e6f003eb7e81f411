"""Issue 24: run identity (a run counted once however it is listed), integrity (files
checked against the manifest's hashes), provenance of analysis options, --collect."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import granwaves

from granwaves.analysis.fieldsio import load_run
from granwaves.analysis.options import AnalysisOptions
from granwaves.analysis.pipeline import analyze_runs
from granwaves.analysis.synthetic import Bump, synthetic_fields, write_run

OPTS = AnalysisOptions(r_scan=())
#: a tiny numpy-engine tube: 60 discs, 8000 steps (about 1.3 s)
TINY = {
    "particles": {"count": 60},
    "run": {"steps": 8000, "sample_every": 50, "dump": False},
}


def _tiny_spec(tube_spec_file, **particles):
    from granwaves.scenario import load, merge

    spec = load(tube_spec_file)
    merge(spec, {**TINY, "particles": {**TINY["particles"], **particles}}, "test")
    return spec


@pytest.fixture(scope="module")
def numpy_run(tmp_path_factory, tube_spec_file) -> Path:
    from granwaves.runner import run_scenario

    out = tmp_path_factory.mktemp("identity") / "run"
    run_scenario(_tiny_spec(tube_spec_file), out, "numpy", quiet=True, plot=False)
    return out


@pytest.fixture(scope="module")
def numpy_run_150(tmp_path_factory, tube_spec_file) -> Path:
    from granwaves.runner import run_scenario

    out = tmp_path_factory.mktemp("identity150") / "run"
    run_scenario(_tiny_spec(tube_spec_file, count=40), out, "numpy", quiet=True, plot=False)
    return out


def _seed_runs(tmp_path, n=3, seed_in_spec=True):
    """n synthetic runs of one upward wave (+20 cm/s) with different noise (seeds)."""
    dirs = []
    for s in range(n):
        f = synthetic_fields([Bump(20.0, 8.0, 1.5, 3.0)], velocity=-60.0, seed=s)
        d = write_run(tmp_path / f"seed{s}", f)
        if seed_in_spec:
            spec = (
                (d / "spec.toml")
                .read_text()
                .replace("[particles]\n", f"[particles]\nseed = {s + 1}\n")
            )
            (d / "spec.toml").write_text(spec)
        dirs.append(d)
    return dirs


def test_listed_twice_linked_or_copied_counts_once(tmp_path):
    dirs = _seed_runs(tmp_path)
    honest = analyze_runs([load_run(d) for d in dirs], OPTS)
    os.symlink(dirs[0], tmp_path / "link0")
    shutil.copytree(dirs[1], tmp_path / "copy1")
    listed = [*dirs, *dirs, tmp_path / "link0", tmp_path / "copy1"]
    a = analyze_runs([load_run(d) for d in listed], OPTS)
    up, up0 = a.branch("up"), honest.branch("up")
    assert up.n_runs == up0.n_runs == 3 and len(a.runs) == 3
    assert up.speed.err == pytest.approx(up0.speed.err)  # the error is not shrunk
    data = a.to_json()
    assert len(data["run_identity"]["duplicates_dropped"]) == 5
    assert sum("counted once" in n for n in data["notices"]) == 5
    assert data["run_identity"]["replica_groups"] == []


def test_same_seed_and_scenario_are_replicas_of_one_stream(tmp_path):
    a_dir, b_dir = _seed_runs(tmp_path, 2)
    spec = (a_dir / "spec.toml").read_text()
    (b_dir / "spec.toml").write_text(spec)  # b: the same scenario and seed, other fields
    a = analyze_runs([load_run(a_dir), load_run(b_dir)], OPTS)
    groups = a.to_json()["run_identity"]["replica_groups"]
    assert groups == [[str(a_dir), str(b_dir)]]
    assert any("replicas of one random stream" in n for n in a.notices)


def test_cli_analyze_the_same_run_twice(numpy_run, tmp_path):
    proc = granwaves("analyze", numpy_run, numpy_run, "-o", tmp_path / "a", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    assert "counted once" in proc.stderr and "1/1 runs" in proc.stdout
    data = json.loads((tmp_path / "a" / "analysis.json").read_text())
    assert data["n_runs"] == 1


def test_manifest_vouches_for_the_files(numpy_run):
    from granwaves.integrity import file_digest

    manifest = json.loads((numpy_run / "manifest.json").read_text())
    hashes = manifest["hashes"]
    assert {"spec.toml", "deck.lmp", "particles.data", "fields.npz"} <= set(hashes)
    assert all(file_digest(numpy_run / k) == v for k, v in hashes.items())


def test_edited_spec_is_refused_unless_accepted(numpy_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(numpy_run, run)
    spec = run / "spec.toml"
    spec.write_text(spec.read_text().replace("count = 60", "count = 300"))
    proc = granwaves("analyze", run, "--no-figures")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "spec.toml: content differs" in proc.stderr and "--accept-modified" in proc.stderr
    assert not (run / "analysis.json").exists()
    proc = granwaves("analyze", run, "--no-figures", "--accept-modified")
    assert proc.returncode == 0, proc.stderr
    assert "analysed with modified files" in proc.stderr
    data = json.loads((run / "analysis.json").read_text())
    assert data["integrity"][str(run)]["accepted_modified"] is True
    assert data["summary"]["modified_files_accepted"] is True


def test_swapped_or_damaged_fields_are_named(numpy_run, numpy_run_150, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(numpy_run, run)
    shutil.copy(numpy_run_150 / "fields.npz", run / "fields.npz")  # another run's fields
    proc = granwaves("analyze", run, "--no-figures")
    assert proc.returncode == 2 and "fields.npz: content differs" in proc.stderr
    proc = granwaves("plot", run)
    assert proc.returncode == 2 and "fields.npz: content differs" in proc.stderr
    (run / "fields.npz").unlink()  # absent is not "modified"; nothing else to analyse
    proc = granwaves("analyze", run, "--no-figures")
    assert proc.returncode == 2 and "neither fields.npz nor dump" in proc.stderr


def test_old_run_without_hashes_is_read_and_says_so(numpy_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(numpy_run, run)
    manifest = json.loads((run / "manifest.json").read_text())
    del manifest["hashes"]
    (run / "manifest.json").write_text(json.dumps(manifest))
    proc = granwaves("analyze", run, "--no-figures")
    assert proc.returncode == 0, proc.stderr
    data = json.loads((run / "analysis.json").read_text())
    check = data["integrity"][str(run)]
    assert check["checked"] is False and "not possible" in check["note"]


def test_analysis_outputs_record_their_options(numpy_run, tmp_path):
    from granwaves.analysis.provenance import default_options_id

    run = tmp_path / "run"
    shutil.copytree(numpy_run, run)
    granwaves("analyze", run, "--no-figures", check=True)
    first = json.loads((run / "analysis.json").read_text())
    assert first["analysis_options"]["id"] == default_options_id()
    assert first["summary"]["analysis_options"] == default_options_id()
    flux_header = (run / "flux_density.csv").read_text().splitlines()[0]
    assert "analysis_options" in flux_header.split(",")  # its rows: test_analysis_cli
    for table in ("wave_speeds.csv", "branches.csv"):  # every output says how it was made
        header, row = (run / table).read_text().splitlines()[:2]
        assert "analysis_options" in header.split(",") and default_options_id() in row
    assert default_options_id() in (run / "wave_speeds.md").read_text()
    granwaves("analyze", run, "--no-figures", "--skip", "0.1", "--blocks", "4", check=True)
    other = json.loads((run / "analysis.json").read_text())
    assert other["analysis_options"]["id"] != first["analysis_options"]["id"]
    assert other["analysis_options"]["options"]["skip"] == 0.1
    assert np.isfinite(other["analysis_options"]["options"]["waves"]["n_blocks"])


def test_runs_held_in_memory_are_told_apart_by_their_arrays():
    """Runs with no fields file (the API, synthetic fields) are pooled by their arrays:
    the same arrays twice count once, different seeds stay two runs."""
    from granwaves.analysis.fieldsio import Run
    from granwaves.analysis.identity import distinct_runs

    def run(name, seed):
        f = synthetic_fields([Bump(20.0, 8.0, 1.5, 3.0)], seed=seed, nt=200)
        return Run(Path(name), f, None, None, "fields.npz")

    twice = distinct_runs([run("a", 1), run("b", 1)])
    assert len(twice.runs) == 1 and twice.duplicates == {"b": "a"}
    assert len(distinct_runs([run("a", 1), run("b", 2)]).runs) == 2
