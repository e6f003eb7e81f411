"""Issue 24: one sign convention for direction and speed in every command (lab frame,
positive up, "up" iff speed > 0); RunMean reads as its mean; secondary pictures."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import pytest
from conftest import granwaves

from granwaves.analysis.branches import group_waves
from granwaves.analysis.synthetic import Bump, synthetic_fields, write_run
from granwaves.analysis.waves import Wave
from granwaves.stats import mean_over_runs


@dataclass
class _W:
    speed: float
    speed_err: float | None = 0.5
    strength: float = 1.0


def test_a_wave_is_up_iff_its_reported_speed_is_positive():
    """The issue's case: block-mean speed -3.3 while the full-record fit was +0.4."""
    w = Wave("xcorr", -3.3, 0.4, 0.4, 0.5, 1.0, 8, [-3.3] * 8, 0.1)
    assert w.direction == "down" and w.as_dict()["direction"] == "down"
    assert Wave("fourier", 2.0, 0.4, -0.1, 0.5, 1.0, 8, [2.0] * 8, 0.1).direction == "up"


def test_branches_never_mix_directions():
    """Speeds [-3.30, 2.33, 6.60] (closer than the 5 cm/s link): "up" holds only > 0."""
    groups = group_waves([(0, _W(-3.30, 2.0)), (1, _W(2.33, 1.0)), (2, _W(6.60, 1.0))])
    signs = [{w.speed > 0 for _, w in g} for g in groups]
    assert all(len(s) == 1 for s in signs) and len(groups) == 2


def test_waves_analyze_and_branches_agree_on_the_same_fields(tmp_path):
    """An upward +12 and a downward -8 cm/s wave: waves --json, analyze's per-run tests
    and the branches give each the same sign and direction."""
    fields = [
        synthetic_fields(
            [Bump(12.0, 8.0, 1.5, 3.0), Bump(-8.0, 6.0, 1.5, 10.0)], velocity=-60.0, seed=s
        )
        for s in range(3)
    ]
    dirs = [write_run(tmp_path / f"r{i}", f) for i, f in enumerate(fields)]
    waves = json.loads(granwaves("waves", dirs[0] / "fields.npz", "--json", check=True).stdout)
    out = tmp_path / "a"
    granwaves("analyze", *dirs, "-o", out, "--no-figures", "--json", check=True)
    data = json.loads((out / "analysis.json").read_text())
    seen = []
    for w in waves["waves"]:
        if w["speed"] is not None:
            seen.append((w["direction"], w["speed"]))
    for run in data["runs"]:
        seen += [(t["direction"], t["speed"]) for t in run["wave_tests"]]
        seen += [(w["direction"], w["speed"]) for w in run["waves"]["waves"] if w["speed"]]
        if run["wave_speed"] is not None:
            seen.append((run["wave_direction"], run["wave_speed"]))
    for b in data["branches"]:
        seen.append((b["direction"], b["speed"]))
        seen += [(b["direction"], s) for s in b["run_speeds"]]
    assert seen and all((d == "up") == (s > 0) for d, s in seen), seen
    for direction, truth in (("up", 12.0), ("down", -8.0)):  # both waves are found
        assert any(
            b["direction"] == direction and abs(b["speed"] - truth) < 1.0 for b in data["branches"]
        )


def test_run_mean_reads_as_its_mean():
    m = mean_over_runs([1.0, 2.0, 3.0], [0.1, 0.1, 0.1])
    assert float(m) == pytest.approx(2.0) and f"{m:.3f}" == "2.000"
    assert str(m).startswith("2 ± ") and f"{m}" == str(m)
    empty = mean_over_runs([], [])
    assert math.isnan(float(empty)) and str(empty) == "n/a"


def test_branch_speed_as_attribute_and_item_agree(tmp_path):
    from granwaves.analysis.fieldsio import load_run
    from granwaves.analysis.options import AnalysisOptions
    from granwaves.analysis.pipeline import analyze_runs

    fields = [synthetic_fields([Bump(12.0, 8.0, 1.5, 3.0)], seed=s) for s in range(2)]
    runs = [load_run(write_run(tmp_path / f"r{i}", f)) for i, f in enumerate(fields)]
    b = analyze_runs(runs, AnalysisOptions(r_scan=())).branch("up")
    assert float(b.speed) == b["speed"] and f"{b.speed:.6g}" == f"{b['speed']:.6g}"


def test_a_picture_that_cannot_be_written_does_not_fail_the_run(
    tmp_path, tube_spec_file, monkeypatch, capsys
):
    """Disk full while writing density.png, after fields.npz was complete: the run is ok
    and the warning names the file."""
    import errno

    import granwaves.plot as plot
    from granwaves.runner import run_scenario
    from granwaves.scenario import load

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "density.png"))

    monkeypatch.setattr(plot, "plot_density", full)
    spec = load(tube_spec_file, ["particles.count=30", "run.steps=1000", "run.dump=false"])
    manifest = run_scenario(spec, tmp_path, "numpy", quiet=True, plot=True)
    assert manifest["status"] == "ok"
    assert "density.png" in manifest["warnings"][0] and "No space" in manifest["warnings"][0]
    assert "density.png" in capsys.readouterr().err
    assert (tmp_path / "fields.npz").is_file()
