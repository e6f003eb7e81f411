"""``granwaves waves`` and ``granwaves analyze`` through the real command line.

Good input: JSON contracts (DESIGN.md) and the files analyze writes. Bad input: every
case exits 2 with a message naming the file and what is wrong, never a traceback.
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from granwaves.analysis.synthetic import (
    Bump,
    parabolic_flux,
    synthetic_fields,
    without_forces,
    write_run,
)
from granwaves.fields import save_fields

FLUX = parabolic_flux()


def _cli() -> list[str]:
    script = Path(sys.executable).with_name("granwaves")
    return [str(script)] if script.exists() else [sys.executable, "-m", "granwaves"]


def gw(*args) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONWARNINGS="ignore", MPLBACKEND="Agg")
    return subprocess.run([*_cli(), *map(str, args)], capture_output=True, text=True, env=env)


def _bad(proc: subprocess.CompletedProcess, *words: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    for w in words:
        assert w in proc.stderr, (w, proc.stderr)


def _kinetic_fields(seed: int = 1, background: float = 18.0, **kw):
    """A kinetic synthetic run whose bump moves at dj/dn at the run's mean density."""
    bump_mass = 6.0 * 1.5 * math.sqrt(2 * math.pi) / 15.0
    c = float(FLUX.slope(background + bump_mass))
    bumps = [Bump(c, 6.0, 1.5, 3.0)]
    return synthetic_fields(bumps, flux=FLUX, background=background, seed=seed, **kw), c


@pytest.fixture(scope="module")
def kinetic_run(tmp_path_factory):
    fields, c = _kinetic_fields()
    d = write_run(tmp_path_factory.mktemp("runs") / "kinetic", fields)
    return d, c


def test_waves_json(kinetic_run):
    d, c = kinetic_run
    proc = gw("waves", d / "fields.npz", "--json")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1  # exactly one JSON object on stdout
    out = json.loads(lines[0])
    assert {"speed", "stderr", "method", "waves", "direction", "status"} <= set(out)
    assert abs(out["speed"] - c) <= 4 * out["stderr"]
    assert out["method"] == "xcorr" and out["direction"] == ("up" if c > 0 else "down")
    assert out["waves"][0]["fourier"]["speed"] == pytest.approx(c, abs=1.0)
    assert out["steady_state_filter"]["applied"] is False


def test_waves_human_readable(kinetic_run):
    d, _ = kinetic_run
    proc = gw("waves", d / "fields.npz")
    assert proc.returncode == 0 and "dominant" in proc.stdout and "xcorr" in proc.stdout


def test_analyze_single_run(kinetic_run, tmp_path):
    d, c = kinetic_run
    out = tmp_path / "out"
    proc = gw("analyze", d, "-o", out, "--json")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1
    a = json.loads(lines[0])
    assert a == json.loads((out / "analysis.json").read_text())
    keys = ["wave_speed", "wave_speed_err", "flux_slope", "flux_slope_err", "correlation"]
    keys += ["contrast_growth_rate", "verdict", "mean_vy"]
    for key in keys:
        assert key in a, key
    assert abs(a["wave_speed"] - c) <= 4 * a["wave_speed_err"]
    # eq. kvel on a kinetic field: the wave speed and dj/dn at <n> agree within errors
    # (agree = |z| <= 2; one seed may fluctuate, see test_speed_and_slope_agree_over_seeds)
    z = a["speed_vs_slope"]["z"]
    assert abs(z) < 3 and a["speed_vs_slope"]["agree"] is (abs(z) <= 2)
    assert a["verdict"] == "kinetic"
    assert a["flux_density"]["filter_applied"] is True
    files = ["flux_density.csv", "wave_speeds.csv", "wave_speeds.md"]
    for f in files + ["flux_density.png", "waves.png"]:
        assert (out / f).stat().st_size > 0, f
    rows = list(csv.DictReader((out / "flux_density.csv").open()))
    assert rows and {"n", "j", "j_err", "fit_j", "slope"} <= set(rows[0])
    options_id = json.loads((out / "analysis.json").read_text())["analysis_options"]["id"]
    assert all(row["analysis_options"] == options_id for row in rows)  # how it was made
    assert "| N |" in (out / "wave_speeds.md").read_text()
    # every file the analysis writes is one a rerun into the directory removes first
    # (granwaves.rundir.RUN_OUTPUTS: branches.csv/.md were missing, and stayed stale)
    from granwaves.rundir import RUN_OUTPUTS, clear_stale_outputs

    written = {p.name for p in out.iterdir()}
    assert {"branches.csv", "branches.md"} <= written
    assert written <= set(RUN_OUTPUTS), written - set(RUN_OUTPUTS)
    clear_stale_outputs(out)
    assert list(out.iterdir()) == []


def test_speed_and_slope_agree_over_seeds(tmp_path):
    """10 kinetic runs: the wave speed agrees with dj/dn at <n> (|z| <= 2) in >= 70 %
    (about 90 % expected for block errors with 7 degrees of freedom)."""
    from granwaves.analysis.fieldsio import load_run
    from granwaves.analysis.flux import FluxOptions
    from granwaves.analysis.options import AnalysisOptions
    from granwaves.analysis.pipeline import analyze_runs

    agree = []
    for seed in range(10):
        f, _ = _kinetic_fields(seed=200 + seed)
        run = load_run(write_run(tmp_path / f"s{seed}", f))
        a = analyze_runs([run], AnalysisOptions(flux=FluxOptions(n_boot=200), r_scan=()))
        agree.append(a.to_json()["speed_vs_slope"]["agree"])
    assert np.mean(agree) >= 0.7, agree


def test_analyze_pools_runs_into_a_table(tmp_path):
    dirs = []
    for i, bg in enumerate((12.0, 18.0)):
        f, _ = _kinetic_fields(seed=10 + i, background=bg)
        dirs.append(write_run(tmp_path / f"run{i}", f, count=int(15 * bg)))
    out = tmp_path / "pooled"
    proc = gw("analyze", *dirs, "-o", out, "--no-figures")
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.DictReader((out / "wave_speeds.csv").open()))
    assert [int(r["N"]) for r in rows] == [180, 270]
    a = json.loads((out / "analysis.json").read_text())
    assert len(a["runs"]) == 2 and "pooling" in a["flux_density"]
    # one universal j(n): the pooling check finds the runs consistent
    assert a["flux_density"]["pooling"]["chi2_dof"] < 2.0
    for r in a["runs"]:
        assert abs(r["speed_vs_slope"]["z"]) < 3


def test_analyze_bare_fields_reports_no_filter(tmp_path):
    f, _ = _kinetic_fields(seed=3)
    d = write_run(tmp_path / "bare", without_forces(f))
    proc = gw("analyze", d, "--no-figures", "--json")
    assert proc.returncode == 0, proc.stderr
    a = json.loads(proc.stdout)
    assert a["flux_density"]["filter_applied"] is False
    assert any("not applied" in n for n in a["flux_density"]["notes"])


def _write_dump(path: Path, frames: int, atoms: int = 30, truncate: bool = False) -> None:
    rng = np.random.default_rng(0)
    y0 = rng.uniform(0, 15, atoms)
    lines = []
    for t in range(frames):
        y = np.mod(y0 - 40.0 * 0.005 * t, 15.0)
        lines += ["ITEM: TIMESTEP", str(100 * t), "ITEM: NUMBER OF ATOMS", str(atoms)]
        lines += ["ITEM: BOX BOUNDS ff pp pp", "0 1", "0 15", "-0.5 0.5"]
        lines += ["ITEM: ATOMS id type x y z vx vy vz radius"]
        lines += [f"{i + 1} 1 0.5 {y[i]:.6f} 0 0 -40 0 0.1" for i in range(atoms)]
    text = "\n".join(lines) + "\n"
    path.write_text(text[: len(text) // 2] if truncate else text)


def test_analyze_falls_back_to_the_dump(tmp_path):
    f, _ = _kinetic_fields(seed=4)
    d = write_run(tmp_path / "dumponly", f)
    (d / "fields.npz").unlink()
    _write_dump(d / "dump.lammpstrj", frames=160)
    proc = gw("analyze", d, "--no-figures", "--json")
    assert proc.returncode == 0, proc.stderr
    a = json.loads(proc.stdout)
    assert a["runs"][0]["fields_origin"] == "dump.lammpstrj"
    assert a["runs"][0]["mean_vy"] == pytest.approx(-40.0)


# ----------------------------------------------------------------------- bad input


@pytest.fixture(scope="module")
def bad_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("bad")


def test_missing_fields_file(bad_dir):
    _bad(gw("waves", bad_dir / "nope.npz"), "nope.npz", "does not exist")


def test_truncated_fields_file(bad_dir):
    good = bad_dir / "good.npz"
    save_fields(good, synthetic_fields([Bump(10.0, 10.0)], seed=0))
    data = good.read_bytes()
    cut = bad_dir / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    _bad(gw("waves", cut), "cut.npz")


def test_not_an_npz(bad_dir):
    p = bad_dir / "text.npz"
    p.write_text("hello\n")
    _bad(gw("waves", p), "text.npz", "not a readable")


def test_missing_key(bad_dir):
    f = synthetic_fields([Bump(10.0, 10.0)], seed=0).to_npz_dict()
    del f["vy"]
    p = bad_dir / "novy.npz"
    np.savez(p, **f)
    _bad(gw("waves", p), "novy.npz", "missing key", "vy")


def test_wrong_shape(bad_dir):
    f = synthetic_fields([Bump(10.0, 10.0)], seed=0).to_npz_dict()
    f["count"] = f["count"][:, :-1]
    p = bad_dir / "shape.npz"
    np.savez(p, **f)
    _bad(gw("waves", p), "shape.npz", "'count'", "shape")


def test_wrong_optional_shape(bad_dir):
    f = synthetic_fields([Bump(10.0, 10.0)], seed=0).to_npz_dict()
    f["wall_fy"] = f["wall_fy"][:-3]
    p = bad_dir / "wall.npz"
    np.savez(p, **f)
    _bad(gw("waves", p), "wall.npz", "'wall_fy'")


def test_too_short_for_a_wave_speed(bad_dir):
    p = bad_dir / "short.npz"
    save_fields(p, synthetic_fields([Bump(10.0, 10.0)], nt=60, seed=0))
    _bad(gw("waves", p), "short.npz", "not enough data")


def test_analyze_too_short_writes_not_enough_data(bad_dir):
    d = write_run(bad_dir / "shortrun", synthetic_fields([Bump(10.0, 10.0)], nt=100, seed=0))
    proc = gw("analyze", d, "--json", "--no-figures")
    _bad(proc, "not enough data")
    a = json.loads(proc.stdout)  # the JSON is still written, saying why
    assert a["wave_speed"] is None and a["wave_status"] == "not enough data"
    assert a["wave_status_reason"].startswith("not enough data: ")


def test_analyze_missing_directory(bad_dir):
    _bad(gw("analyze", bad_dir / "missing"), "missing", "does not exist")


def test_analyze_empty_directory(bad_dir):
    (bad_dir / "empty").mkdir()
    _bad(gw("analyze", bad_dir / "empty"), "empty", "neither fields.npz nor dump")


def test_analyze_failed_run(bad_dir):
    d = write_run(bad_dir / "failed", synthetic_fields([Bump(10.0, 10.0)], seed=0), status="failed")
    _bad(gw("analyze", d), "manifest.json", "failed")


def test_analyze_truncated_dump(bad_dir):
    d = write_run(bad_dir / "cutdump", synthetic_fields([Bump(10.0, 10.0)], seed=0))
    (d / "fields.npz").unlink()
    _write_dump(d / "dump.lammpstrj", frames=20, truncate=True)
    _bad(gw("analyze", d), "dump.lammpstrj")


def test_analyze_several_dirs_need_an_output(kinetic_run):
    d, _ = kinetic_run
    _bad(gw("analyze", d, d), "-o")


def test_bad_options(kinetic_run):
    d, _ = kinetic_run
    _bad(gw("waves", d / "fields.npz", "--blocks", "2"), "--blocks")
    _bad(gw("analyze", d, "-r", "-1"), "-r")


def test_nonuniform_time(bad_dir):
    f = synthetic_fields([Bump(10.0, 10.0)], seed=0)
    t = f.time.copy()
    t[500:] += 0.5
    p = bad_dir / "gap.npz"
    save_fields(p, replace(f, time=t))
    _bad(gw("waves", p), "gap.npz", "equally spaced")


def test_analyze_directory_for_the_sweep(tmp_path):
    """The sweep's entry point: outputs in the run directory, flat ``summary`` scalars;
    a run too short for a wave speed is no error there (the columns stay empty)."""
    from granwaves.analysis.pipeline import analyze_directory

    f, c = _kinetic_fields(seed=5)
    d = write_run(tmp_path / "ok", f)
    a = analyze_directory(d, figures=False)
    assert json.loads((d / "analysis.json").read_text()) == a
    s = a["summary"]
    assert abs(s["wave_speed"] - c) <= 4 * s["wave_speed_err"]
    assert s["verdict"] == "kinetic" and math.isfinite(s["flux_slope"])
    assert all(isinstance(v, (int, float, str, bool)) or v is None for v in s.values())
    short = write_run(tmp_path / "short", synthetic_fields([Bump(10.0, 10.0)], nt=100, seed=0))
    s = analyze_directory(short, figures=False)["summary"]
    assert s["wave_speed"] is None and s["wave_status"] == "not enough data"
    # one meaning: the table's wave_status is analysis.json's, the detail beside it
    full = json.loads((short / "analysis.json").read_text())
    assert s["wave_status"] == full["wave_status"] == full["runs"][0]["wave_status"]
    assert s["wave_status_reason"] == full["runs"][0]["wave_status_reason"]


def test_one_sample_run_is_not_enough_data_not_a_crash(bad_dir):
    """Issue 13 item 1: a one-sample run (run.steps = 50) gave NaN -> int in
    flux.residence_window; now it says "not enough data" (exit 2) and writes the JSON."""
    d = write_run(bad_dir / "onesample", synthetic_fields([Bump(10.0, 5.0)], nt=1, seed=0))
    proc = gw("analyze", d, "--json", "--no-figures")
    _bad(proc, "not enough data")
    assert json.loads(proc.stdout)["wave_speed"] is None


def test_analyze_checks_max_bins_per_sample(kinetic_run):
    d, _ = kinetic_run
    for bad in ("0", "-1"):
        _bad(gw("analyze", d, "--max-bins-per-sample", bad), "--max-bins-per-sample")
