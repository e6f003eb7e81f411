"""Issue 13, failures after the work started, with real (short) runs: a recorded
``failed`` with its reason, never a traceback, a hang or a run stuck at "running"."""

from __future__ import annotations

import csv
import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import GRANWAVES, granwaves, write_sweep

from granwaves.errors import RunFailed
from granwaves.model import ScenarioModel


def _rows(sweep_dir: Path) -> list[dict]:
    with open(sweep_dir / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _manifest(run_dir: Path) -> dict:
    return json.loads((run_dir / "manifest.json").read_text())


# ---- item 1: one-sample runs -------------------------------------------------------


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_one_sample_point_does_not_crash_the_sweep(tmp_path, tube_spec_file, jobs):
    sweep = tmp_path / "s.toml"  # run.steps only in [grid]: [set] and [grid] both is refused
    sweep.write_text(
        f'base = "{tube_spec_file}"\n[set]\n"run.dump" = false\n"run.sample_every" = 100\n'
        '[grid]\n"run.steps" = [50, 1500]\n'
    )
    proc = granwaves("sweep", sweep, "-o", tmp_path / "out", "-j", jobs, "--quiet")
    assert "Traceback" not in proc.stderr, proc.stderr
    rows = _rows(tmp_path / "out")
    assert [r["run.steps"] for r in rows] == ["50", "1500"]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert rows[0]["wave_status"] == "not enough data"  # a status, as in analysis.json
    assert rows[0]["wave_status_reason"].startswith("not enough data: ")
    assert proc.returncode == 0


def test_analyze_one_sample_run_says_not_enough_data_once(tmp_path, tube_spec_file):
    run = tmp_path / "r"
    granwaves("run", tube_spec_file, "-o", run, "--quiet", "--set", "run.steps=50", check=True)
    proc = granwaves("analyze", run, "--no-figures")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("not enough data") == 1, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


# ---- item 4: points refused at packing time ------------------------------------------


def test_point_refused_at_packing_is_a_failed_row_with_its_reason(tmp_path, tube_spec_file):
    # 380 discs pass the area bound (0.83 < 0.84) but the spaced start cannot pack them
    sweep = write_sweep(tmp_path / "s.toml", tube_spec_file, '"particles.count" = [100, 380]')
    proc = granwaves("sweep", sweep, "-o", tmp_path / "out", "-j", "1", "--quiet")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    rows = {r["particles.count"]: r for r in _rows(tmp_path / "out")}
    assert rows["100"]["status"] == "ok"
    assert rows["380"]["status"] == "failed"
    assert "overlap-free" in rows["380"]["error"]
    assert "overlap-free" in proc.stderr


# ---- item 5: gravity = 0, end to end ------------------------------------------------


def test_zero_gravity_runs_and_analyses(tmp_path, tube_spec_file):
    run = tmp_path / "gas"
    sets = ["--set", "run.gravity=0", "--set", "run.steps=15000", "--set", "run.dump=false"]
    granwaves("run", tube_spec_file, "-o", run, "--quiet", *sets, check=True)
    assert _manifest(run)["status"] == "ok"
    assert (run / "density.png").is_file() and (run / "velocity.png").is_file()
    proc = granwaves("analyze", run, "--no-figures")
    assert proc.returncode == 0, proc.stderr
    analysis = json.loads((run / "analysis.json").read_text())
    text = json.dumps(analysis)
    assert "gravity = 0" in text  # the skipped steady-state filter is said
    assert granwaves("waves", run / "fields.npz").returncode == 0
    assert granwaves("plot", run).returncode == 0


def test_zero_gravity_sweep_with_plots_finishes_and_is_not_rerun(tmp_path, tube_spec_file):
    sweep = write_sweep(tmp_path / "s.toml", tube_spec_file, '"run.gravity" = [0.0]')
    out = tmp_path / "out"
    proc = granwaves("sweep", sweep, "-o", out, "-j", "1", "--plots", "--quiet")
    assert proc.returncode == 0, proc.stderr
    (row,) = _rows(out)
    assert row["status"] == "ok"
    run_dir = out / "runs" / row["run_id"]
    before = _manifest(run_dir)["finished"]
    mtime = (run_dir / "fields.npz").stat().st_mtime_ns
    granwaves("sweep", sweep, "-o", out, "-j", "1", "--plots", "--quiet", check=True)
    assert (run_dir / "fields.npz").stat().st_mtime_ns == mtime
    assert _manifest(run_dir)["finished"] == before


# ---- item 6: damaged files ------------------------------------------------------------


def test_cut_bins_file_fails_naming_file_and_line(tmp_path, short_tube_run):
    from granwaves.binsfile import fields_from_chunks
    from granwaves.errors import InputError
    from granwaves.scenario import load

    spec = load(short_tube_run / "spec.toml")
    text = (short_tube_run / "bins.chunk").read_text()
    lines = text.splitlines(keepends=True)
    header = next(k for k, ln in enumerate(lines) if not ln.startswith("#"))
    per_sample = 1 + 15
    cases = {
        "at_sample_end": "".join(lines[: header + 10 * per_sample]),  # whole samples lost
        "at_line_end": "".join(lines[: header + 10 * per_sample + 5]),  # a sample cut
        "mid_line": text[: len(text) // 2 - 7],
    }
    words = {
        "at_sample_end": "has 10 samples",
        "at_line_end": "has 4 of 15 bin lines",
        "mid_line": "line",
    }
    for name, cut in cases.items():
        path = tmp_path / f"{name}.chunk"
        path.write_text(cut)
        with pytest.raises(InputError) as err:
            fields_from_chunks(path, ScenarioModel.from_spec(spec))
        assert str(path) in str(err.value) and words[name] in str(err.value), str(err.value)


def test_fast_bins_reader_agrees_and_sends_damage_to_the_careful_one(tmp_path, short_tube_run):
    """The numpy reading of a well-formed bins file gives exactly the line-by-line
    result; a damaged line in the middle (a value lost in one line and one too many
    in the next, a word for a number) is still found and named by line."""
    import numpy as np

    from granwaves.binsfile import _chunks_line_by_line, read_chunk_file, regular_chunks
    from granwaves.errors import InputError

    text = (short_tube_run / "bins.chunk").read_text()
    fast = regular_chunks(text)
    assert fast is not None
    careful = _chunks_line_by_line("bins.chunk", text)
    assert fast[0] == careful[0] and np.array_equal(fast[1], careful[1])

    lines = text.splitlines(keepends=True)
    first_bin = next(k for k, ln in enumerate(lines) if not ln.startswith("#")) + 1
    k = first_bin + 16 * 3  # a bin line of the fourth sample
    moved = lines[k].rsplit(" ", 1)
    swapped = lines[:k] + [moved[0] + "\n", lines[k + 1].rstrip("\n") + " " + moved[1]]
    garbled = lines[:k] + [lines[k].replace(" ", " x ", 1)]
    for name, damaged in {"swapped": swapped, "garbled": garbled}.items():
        path = tmp_path / f"{name}.chunk"
        path.write_text("".join(damaged + lines[len(damaged) :]))
        assert regular_chunks(path.read_text()) is None
        with pytest.raises(InputError, match=f"line {k + 1}"):
            read_chunk_file(path, dt=1e-4)


def test_truncated_dump_fails_naming_the_frame(tmp_path, short_tube_run):
    run = tmp_path / "run"
    run.mkdir()
    for name in ("spec.toml", "manifest.json"):
        (run / name).write_bytes((short_tube_run / name).read_bytes())
    text = (short_tube_run / "dump.lammpstrj").read_text()
    (run / "dump.lammpstrj").write_text(text[: len(text) * 2 // 3])  # no fields.npz: the dump
    proc = granwaves("analyze", run, "--no-figures")
    assert proc.returncode == 2 and "dump.lammpstrj: content differs" in proc.stderr
    proc = granwaves("analyze", run, "--no-figures", "--accept-modified")  # then the frame
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "dump.lammpstrj" in proc.stderr and "frame" in proc.stderr, proc.stderr


def test_collect_of_a_cut_bins_file_is_a_failed_run(tmp_path, tube_spec_file, lmp_executable):
    bundle = tmp_path / "bundle"
    granwaves("deck", tube_spec_file, "-o", bundle, check=True)
    subprocess.run(
        [lmp_executable, "-in", "deck.lmp", "-var", "steps", "2000", "-screen", "none"],
        cwd=bundle,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    text = (bundle / "bins.chunk").read_text()
    (bundle / "bins.chunk").write_text(text[: len(text) // 2 + 3])
    proc = granwaves("sweep", "--collect", bundle)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    manifest = _manifest(bundle)
    assert manifest["status"] == "failed" and "bins.chunk" in manifest["error"]


# ---- item 7: bundles record what LAMMPS ran ------------------------------------------


def test_collect_records_the_command_line_variables(tmp_path, tube_spec_file, lmp_executable):
    from granwaves.scenario import load

    bundle = tmp_path / "bundle"
    granwaves("deck", tube_spec_file, "-o", bundle, check=True)
    cmd = [lmp_executable, "-in", "deck.lmp", "-var", "steps", "2000", "-var", "gamma_n", "1000"]
    subprocess.run([*cmd, "-screen", "none"], cwd=bundle, check=True, stdout=subprocess.DEVNULL)
    granwaves("sweep", "--collect", bundle, check=True)
    manifest = _manifest(bundle)
    assert manifest["status"] == "ok" and manifest["steps"] == 2000
    assert manifest["samples"] == 2000 // 100 + 1
    assert manifest["command_line_variables"] == {
        "contact.gamma_n": [500.0, 1000.0],
        "run.steps": [100000, 2000],
    }
    pair = manifest["lammps_coefficients"]["pair"]
    assert pair["eta_n0"] == 1000.0 and pair["x_gammat"] == 0.5  # gamma_t / gamma_n
    spec = load(bundle / "spec.toml")
    assert spec["run"]["steps"] == 2000 and spec["contact"]["gamma_n"] == 1000.0


def test_echoed_variables_reads_substitutions():
    from granwaves.bundle import echoed_variables

    log = (
        "variable        steps         index 100000\n"
        "run ${steps}\nrun 2000\n"
        "variable xg equal ${gamma_t}/${gamma_n}\nvariable xg equal 500.0/${gamma_n}\n"
        "variable xg equal 500.0/1000.0\n"
    )
    assert echoed_variables(log) == {"steps": "2000", "gamma_t": "500.0", "gamma_n": "1000.0"}


# ---- item 8: interrupting a sweep ------------------------------------------------------


@pytest.mark.parametrize("to_group", [False, True])
def test_interrupted_sweep_stops_promptly_and_its_table_is_true(tmp_path, tube_spec_file, to_group):
    sweep = tmp_path / "s.toml"
    sweep.write_text(
        f'base = "{tube_spec_file}"\n[set]\n"run.steps" = 2000000\n"run.dump" = false\n'
        '[grid]\n"particles.seed" = [1, 2, 3, 4]\n'
    )
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [*GRANWAVES, "sweep", sweep, "-o", out, "-j", "2", "--quiet"],
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    _wait_for(lambda: len(list(out.glob("runs/*/manifest.json"))) >= 2, 60)
    time.sleep(0.5)
    t0 = time.monotonic()
    if to_group:
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - t0 < 10
    assert proc.returncode == 130 and "Traceback" not in err, err
    rows = _rows(out)
    for row in rows:  # the table says what the run directories say
        manifest = out / "runs" / row["run_id"] / "manifest.json"
        status = _manifest(manifest.parent)["status"] if manifest.exists() else "pending"
        assert row["status"] == status
    assert sorted(r["status"] for r in rows) == ["failed", "failed", "pending", "pending"]
    assert all(r["error"] == "interrupted" for r in rows if r["status"] == "failed")


def _wait_for(condition, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.1)


# ---- item 9: reusing an output directory ------------------------------------------------


def test_output_directory_of_another_run_is_refused(tmp_path, tube_spec_file):
    run = tmp_path / "r"
    short = ["--quiet", "--set", "run.steps=1000", "--set", "run.dump=false"]
    granwaves("run", tube_spec_file, "-o", run, *short, check=True)
    (run / "analysis.json").write_text("{}")  # an older analysis
    again = granwaves("run", tube_spec_file, "-o", run, *short)  # same scenario: fine
    assert again.returncode == 0, again.stderr
    assert not (run / "analysis.json").exists()  # stale output cleared
    other = granwaves("run", tube_spec_file, "-o", run, *short, "--set", "particles.seed=2")
    assert other.returncode == 2 and "--overwrite" in other.stderr
    assert _manifest(run)["seed"] == 1  # untouched
    granwaves(
        "run",
        tube_spec_file,
        "-o",
        run,
        *short,
        "--set",
        "particles.seed=2",
        "--overwrite",
        "--no-plot",
        check=True,
    )
    assert _manifest(run)["seed"] == 2
    assert not (run / "density.png").exists() and not (run / "velocity.png").exists()


def test_non_empty_foreign_directory_is_refused(tmp_path, tube_spec_file):
    (tmp_path / "thesis.tex").write_text("mine")
    proc = granwaves("run", tube_spec_file, "-o", tmp_path, "--set", "run.steps=100")
    assert proc.returncode == 2 and "not empty" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis.tex"]


def test_run_takes_the_sweeps_lock(tmp_path, tube_spec_file):
    from granwaves.rundir import run_lock

    run = tmp_path / "r"
    with run_lock(run) as mine:
        assert mine
        proc = granwaves("run", tube_spec_file, "-o", run, "--set", "run.steps=100")
    assert proc.returncode == 2 and "another granwaves process" in proc.stderr
    assert not (run / "manifest.json").exists()


def test_failed_run_leaves_no_stale_pictures(tmp_path, monkeypatch):
    from granwaves.engines.lammps_engine import LammpsEngine
    from granwaves.runner import run_scenario
    from granwaves.scenario import load

    run = tmp_path / "r"
    spec = load(None, ["run.steps=1000", "run.dump=false"])
    run_scenario(spec, run, quiet=True, plot=True)
    assert (run / "density.png").exists() and (run / "fields.npz").exists()

    def fails(self, *args, **kwargs):
        raise RunFailed("ERROR: Lost atoms (a stand-in for any LAMMPS error)")

    monkeypatch.setattr(LammpsEngine, "run", fails)
    with pytest.raises(RunFailed):
        run_scenario(load(None, ["run.steps=1000", "run.dump=false"]), run, quiet=True)
    assert _manifest(run)["status"] == "failed" and "Lost atoms" in _manifest(run)["error"]
    left = {"density.png", "velocity.png", "fields.npz", "bins.chunk"} & {
        p.name for p in run.iterdir()
    }
    assert not left


# ---- item 3: a full disk after the start ------------------------------------------------


def test_full_disk_after_the_start_is_a_failed_manifest(tmp_path, monkeypatch):
    import granwaves.fields as fields_mod
    import granwaves.rundir as rundir
    from granwaves.runner import run_scenario
    from granwaves.scenario import load

    def full(self, path):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    real = rundir.atomic_write_json

    def no_new_files(path, obj):
        if Path(path).exists():
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, obj)

    monkeypatch.setattr(fields_mod.Fields, "save", full)
    monkeypatch.setattr(rundir, "atomic_write_json", no_new_files)
    spec = load(None, ["run.steps=500", "run.dump=false"])
    with pytest.raises(RunFailed, match="No space left on device"):
        run_scenario(spec, tmp_path / "r", quiet=True, plot=False)
    manifest = _manifest(tmp_path / "r")
    assert manifest["status"] == "failed"
    assert "fields.npz" in manifest["error"] and "No space" in manifest["error"]


# ---- item 10: a killed --np N run leaves no orphans ------------------------------------


def _processes_in(directory: Path) -> list[int]:
    """PIDs of processes (lmp, mpiexec, proxies) whose working directory is ``directory``."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if Path(os.readlink(entry / "cwd")) == directory:
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


@pytest.mark.parametrize("ranks", [1, 2])
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_killed_run_leaves_no_orphans(tmp_path, tube_spec_file, sig, ranks):
    """--np 2: mpiexec, its proxy and the ranks; one rank: the LAMMPS worker process."""
    run = (tmp_path / "r").resolve()
    proc = subprocess.Popen(
        [
            *GRANWAVES,
            "run",
            tube_spec_file,
            "-o",
            run,
            "--np",
            str(ranks),
            "--no-plot",
            "--quiet",
            "--set",
            "run.steps=50000000",
            "--set",
            "run.dump=false",
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    least = 3 if ranks > 1 else 1
    _wait_for(lambda: (run / "log.lammps").exists() and len(_processes_in(run)) >= least, 60)
    assert len(_processes_in(run)) >= least
    proc.send_signal(sig)
    proc.wait(timeout=30)
    _wait_for(lambda: not _processes_in(run), 15)
    if sig == signal.SIGTERM:
        assert proc.returncode == 130
        assert _manifest(run)["status"] == "failed"
        assert _manifest(run)["error"] == "interrupted"


# ---- item 12: progress lines in logs, the pictures ---------------------------------------


def test_progress_lines_when_stderr_is_not_a_terminal(tmp_path, tube_spec_file):
    proc = granwaves(
        "run",
        tube_spec_file,
        "-o",
        tmp_path / "r",
        "--no-plot",
        "--set",
        "run.steps=20000",
        "--set",
        "run.dump=false",
    )
    lines = [ln for ln in proc.stderr.splitlines() if "% (" in ln]
    percents = [int(ln.split(":")[1].split("%")[0]) for ln in lines]
    assert percents[-1] == 100 and len(percents) >= 10, proc.stderr
    assert all(b - a >= 5 for a, b in zip(percents, percents[1:], strict=False))


def test_pictures_draw_empty_bins_as_missing_and_name_the_run(tmp_path, tube_spec_file):
    from PIL import Image

    from granwaves.plot import MISSING_RGB, plot_run, run_title

    run = tmp_path / "myrun"
    granwaves(
        "run",
        tube_spec_file,
        "-o",
        run,
        "--quiet",
        "--no-plot",
        "--set",
        "run.steps=4000",
        "--set",
        "run.dump=false",
        "--set",
        "particles.count=20",
        check=True,
    )
    plot_run(run)
    title = run_title(run)
    assert "myrun" in title and "N = 20" in title and "gamma_n = 500" in title
    from granwaves.fields import Fields

    fields = Fields.load(run / "fields.npz")
    assert (fields.count == 0).any()  # 20 discs in 15 bins: empty bins
    vel = np.asarray(Image.open(run / "velocity.png").convert("RGB"))
    den = np.asarray(Image.open(run / "density.png").convert("RGB"))
    assert (vel == MISSING_RGB).all(axis=2).sum() > 100
    assert (den == MISSING_RGB).all(axis=2).sum() == 0  # density 0 is a value, white


def test_sweep_writes_its_table_without_pandas(tmp_path, tube_spec_file):
    sweep = write_sweep(tmp_path / "s.toml", tube_spec_file, '"particles.seed" = [1]')
    code = (
        "import sys\nfrom granwaves.sweep.plan import load_plan, swept_keys\n"
        "from pathlib import Path\nfrom granwaves.sweep.table import write_results\n"
        f"points = load_plan({str(sweep)!r})\n"
        f"write_results(Path({str(tmp_path)!r}), swept_keys(points), points)\n"
        "assert 'pandas' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    assert _rows(tmp_path)[0]["status"] == "pending"
