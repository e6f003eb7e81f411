"""Issue 13, bad input: one line naming the key, file or flag, exit 2, before any work.

No simulation runs here (each case is refused before one would start)."""

from __future__ import annotations

import errno
import json
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import granwaves

from granwaves.errors import InputError
from granwaves.fields import Fields, load_fields
from granwaves.model import ScenarioModel
from granwaves.rundir import claim_run_directory, clear_stale_outputs, write_failure_marker
from granwaves.scenario import area_fraction, load


def _one_line_exit2(proc, *words: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    for word in words:
        assert word in lines[0], lines[0]


# ---- item 2: the discs must fit -------------------------------------------------------


@pytest.mark.parametrize("count", [1000, 5000, 100000])
def test_too_many_discs_refused_at_once(tmp_path, tube_spec_file, count):
    t0 = time.perf_counter()
    proc = granwaves(
        "run", tube_spec_file, "-o", tmp_path / "r", "--set", f"particles.count={count}"
    )
    assert time.perf_counter() - t0 < 10  # was 49 s, > 2 min and > 10 min
    _one_line_exit2(proc, "particles.count", "at most 0.84", "particles.count <= 385")
    assert not (tmp_path / "r" / "manifest.json").exists()


def test_area_fraction_is_the_disc_area_over_the_tube_area():
    spec = load(None)  # 225 discs of <r^2> = 0.1^2 + 0.02^2 in 1 x 15
    assert area_fraction(ScenarioModel.from_spec(spec)) == pytest.approx(
        225 * np.pi * 0.0104 / 15.0
    )


def test_lattice_bound_is_the_site_count():
    """The lattice start's bound agrees with its site count: 375 sites in the tube."""
    with pytest.raises(InputError, match="'lattice' start has about 374 sites"):
        load(None, ["particles.init='lattice'", "particles.count=376"])
    load(None, ["particles.init='lattice'", "particles.count=370"])  # accepted


def test_hopper_area_uses_the_trapezoid():
    spec = load(None, ["geometry.kind='hopper'", "geometry.half_angle_deg=10"])
    area = 1.0 * 15 + np.tan(np.radians(10)) * 15**2
    assert area_fraction(ScenarioModel.from_spec(spec)) == pytest.approx(
        225 * np.pi * 0.0104 / area
    )


# ---- item 5: gravity = 0 is tested end to end in test_failures_runs.py -----------------


# ---- item 10: --np beyond the cores -----------------------------------------------------


def test_np_beyond_cores_refused(tmp_path, tube_spec_file):
    from granwaves.engines.lammps_engine import available_cores

    proc = granwaves("run", tube_spec_file, "-o", tmp_path / "r", "--np", available_cores() + 1)
    _one_line_exit2(proc, "--np", "--oversubscribe")
    assert not (tmp_path / "r" / "manifest.json").exists()


def test_oversubscribe_lets_np_through():
    from granwaves.engines.lammps_engine import available_cores, check_ranks

    check_ranks(available_cores() + 1, oversubscribe=True)
    with pytest.raises(InputError, match="--np must be at least 1"):
        check_ranks(0, oversubscribe=True)


# ---- item 3: outputs that cannot be written --------------------------------------------


@pytest.fixture()
def a_file(tmp_path) -> Path:
    path = tmp_path / "plain_file"
    path.write_text("not a directory\n")
    return path


def test_deck_under_a_file_exit2(tmp_path, tube_spec_file, a_file):
    proc = granwaves("deck", tube_spec_file, "-o", a_file / "bundle")
    _one_line_exit2(proc, str(a_file))


def test_run_under_a_file_exit2(tube_spec_file, a_file):
    proc = granwaves("run", tube_spec_file, "-o", a_file / "run")
    _one_line_exit2(proc, str(a_file))


def test_sweep_under_a_file_exit2(tmp_path, tube_spec_file, a_file):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{tube_spec_file}"\n[grid]\n"particles.seed" = [1, 2]\n')
    proc = granwaves("sweep", sweep, "-o", a_file / "sweep")
    _one_line_exit2(proc, str(a_file))


def test_theory_plot_bad_suffix_and_missing_folder(tmp_path, a_file):
    args = ("theory", "dispersion", "--mu", "2", "--nu", "-1", "--k", "1")
    _one_line_exit2(granwaves(*args, "--plot", tmp_path / "x.nosuchformat"), "--plot", "suffix")
    _one_line_exit2(granwaves(*args, "--plot", a_file / "x.png"), str(a_file))
    made = tmp_path / "new" / "folder" / "x.png"  # a missing folder is made
    assert granwaves(*args, "--plot", made).returncode == 0
    assert made.is_file()


def test_plot_and_analyze_into_unwritable_place(tmp_path, a_file):
    run = tmp_path / "run"
    _synthetic_fields(run)
    proc = granwaves("analyze", run, "-o", a_file / "out", "--no-figures")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert str(a_file) in proc.stderr


def _synthetic_fields(directory: Path, nt: int = 300) -> Path:
    """A fields.npz of a travelling density wave (no simulation)."""
    directory.mkdir(parents=True, exist_ok=True)
    edges = np.linspace(0.0, 15.0, 16)
    t = np.arange(nt) * 0.005
    y = 0.5 * (edges[1:] + edges[:-1])
    count = np.rint(15 + 5 * np.sin(2 * np.pi * (y[None, :] - 8.0 * t[:, None]) / 15)).astype(int)
    count[::37, 3] = 0  # a few empty bins
    vy = np.where(count > 0, -30.0 + 0.5 * count, np.nan)
    f = Fields(
        time=t, edges=edges, count=count, vy=vy, area=np.ones(15), length=15.0, periodic=True
    )
    f.save(directory / "fields.npz")
    return directory / "fields.npz"


# ---- item 11: range checks ---------------------------------------------------------


@pytest.mark.parametrize(
    "flags, word",
    [
        (["--d-upper", "nan"], "--d-upper"),
        (["--v-limit", "0"], "--v-limit"),
        (["--v-limit", "-5"], "--v-limit"),
        (["--d-lower", "20", "--d-upper", "10"], "--d-lower"),
        (["--d-lower", "40"], "--d-lower"),  # above the default d_upper = 30
    ],
)
def test_plot_flag_ranges(tmp_path, flags, word):
    _synthetic_fields(tmp_path)
    proc = granwaves("plot", tmp_path, *flags)
    _one_line_exit2(proc, word)
    assert not (tmp_path / "density.png").exists()


@pytest.mark.parametrize("value", ["0", "-1", "nan"])
def test_analyze_max_bins_per_sample_range(tmp_path, value):
    _synthetic_fields(tmp_path)
    proc = granwaves("analyze", tmp_path, f"--max-bins-per-sample={value}")
    _one_line_exit2(proc, "--max-bins-per-sample")
    assert not (tmp_path / "analysis.json").exists()


# ---- item 12: smaller things ---------------------------------------------------------


def test_garbage_npz_gets_no_pickle_advice(tmp_path):
    bad = tmp_path / "fields.npz"
    bad.write_bytes(np.random.default_rng(0).bytes(4000))
    with pytest.raises(InputError) as err:
        load_fields(bad)
    assert "allow_pickle" not in str(err.value) and str(bad) in str(err.value)
    obj = tmp_path / "obj.npz"  # a zip holding a pickled object array
    np.savez(obj, time=np.array([{"a": 1}], dtype=object))
    with pytest.raises(InputError) as err:
        load_fields(obj)
    assert "allow_pickle" not in str(err.value) and "pickled" in str(err.value)


def test_outside_the_tube_prints_plain_numbers(tmp_path, tube_spec_file):
    csv = tmp_path / "p.csv"
    csv.write_text("x,y,vx,vy,radius\n5.5,3,0,0,0.1\n")
    proc = granwaves(
        "run",
        tube_spec_file,
        "-o",
        tmp_path / "r",
        "--set",
        "particles.init='file'",
        "--set",
        f"particles.init_file='{csv}'",
    )
    _one_line_exit2(proc, "(5.5, 3)")
    assert "np.float64" not in proc.stderr


def test_header_only_csv_is_told_it_has_no_rows(tmp_path, tube_spec_file):
    csv = tmp_path / "p.csv"
    csv.write_text("x,y,vx,vy,radius\n")
    proc = granwaves(
        "run",
        tube_spec_file,
        "-o",
        tmp_path / "r",
        "--set",
        "particles.init='file'",
        "--set",
        f"particles.init_file='{csv}'",
    )
    _one_line_exit2(proc, "no particle rows")


def test_waves_json_into_a_closed_pipe(tmp_path):
    import subprocess
    import sys

    npz = _synthetic_fields(tmp_path)
    cmd = f"{sys.executable} -m granwaves waves {npz} --json | head -c 10"
    proc = subprocess.run(cmd, shell=True, capture_output=True, text=True)
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr


def test_sweep_set_and_executor_help(tmp_path, tube_spec_file):
    help_text = granwaves("sweep", "--help").stdout
    assert "--set" in help_text and "job array" in help_text  # --executor explains itself
    from granwaves.sweep.plan import load_plan

    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{tube_spec_file}"\n[grid]\n"particles.seed" = [1, 2]\n')
    points = load_plan(sweep, ["run.steps=1234"])
    assert [p.spec["run"]["steps"] for p in points] == [1234, 1234]
    assert [p.spec["particles"]["seed"] for p in points] == [1, 2]
    with pytest.raises(InputError, match="varies that key"):
        load_plan(sweep, ["particles.seed=7"])
    with pytest.raises(InputError, match="unknown key"):
        load_plan(sweep, ["run.nope=1"])


# ---- item 9: run directories, unit level ------------------------------------------------


def test_claim_run_directory(tmp_path):
    d = tmp_path / "run"
    claim_run_directory(d, "abc", overwrite=False)  # missing: fine
    d.mkdir()
    (d / ".lock").write_text("")
    claim_run_directory(d, "abc", overwrite=False)  # only hidden files: fine
    (d / "manifest.json").write_text(json.dumps({"spec_hash": "abc", "status": "ok"}))
    claim_run_directory(d, "abc", overwrite=False)  # same scenario: resumed
    with pytest.raises(InputError, match="another scenario's run"):
        claim_run_directory(d, "xyz", overwrite=False)
    claim_run_directory(d, "xyz", overwrite=True)
    (d / "manifest.json").unlink()
    (d / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not empty"):
        claim_run_directory(d, "abc", overwrite=False)


def test_clear_stale_outputs_keeps_other_files(tmp_path):
    for name in ("density.png", "analysis.json", "waves.png", "fields.npz", "notes.txt"):
        (tmp_path / name).write_text("x")
    clear_stale_outputs(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_failure_marker_on_a_full_disk(tmp_path, monkeypatch):
    """When no new file can be made, the running manifest is overwritten in place."""
    import granwaves.rundir as rundir

    path = tmp_path / "manifest.json"
    rundir.atomic_write_json(path, {"status": "running", "spec_hash": "h", "pad": "x" * 500})

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(rundir, "atomic_write_json", full)
    write_failure_marker(path, {"status": "failed", "error": "disk full", "spec_hash": "h"})
    got = json.loads(path.read_text())
    assert got == {"status": "failed", "error": "disk full", "spec_hash": "h"}


# ---- item 13: one set-up script for the README and CI ----------------------------------


def test_readme_and_ci_run_the_same_setup_script(repo_root):
    command = "bash scripts/setup.sh && .venv/bin/pytest"
    assert command in (repo_root / "README.md").read_text()
    assert command in (repo_root / ".ci" / "run").read_text()
    setup = (repo_root / "scripts" / "setup.sh").read_text()
    assert "APT_PACKAGES=(slurm-wlm munge liggghts)" in setup
    assert setup.count("apt-get update") == 1
    assert '"$VENV/bin/pip" install -q ".[test]"' in setup
