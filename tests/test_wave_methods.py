"""The registry of wave-speed methods (issue 22): a method declared once shows in every
output, and the built-in ones keep their outputs.

A test-only method (``shift``: the lag-L cross-correlation peak of the density
fluctuations, sub-bin by a parabola, per time block) is registered from the test, and
must then appear in analysis.json (the run's waves, its wave tests, the summary), the
``granwaves waves`` command's text and JSON, wave_speeds.csv / .md, waves.png's legend,
the physical wave's methods and the report's wave rows; once unregistered, in none.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from granwaves.analysis import wave_methods
from granwaves.analysis.figures import plot_waves
from granwaves.analysis.pipeline import analyze_point
from granwaves.analysis.result import write_outputs
from granwaves.analysis.synthetic import Bump, synthetic_fields, write_run
from granwaves.analysis.wave_methods import MethodInput, WaveMethod, registered
from granwaves.analysis.wavecore import Wave
from granwaves.cli import main
from granwaves.report.wave_rows import wave_row

PLANTED = 20.0  # cm/s, the synthetic bump's speed
LAG = 20  # samples: 20 * 5 ms * 20 cm/s = 2 bins


def _shift_speed(block: np.ndarray, dt: float, dy: float) -> float:
    """Speed of the peak of sum_t,y x(t, y) x(t + LAG, y + s) over integer s (periodic),
    refined by a parabola through the peak and its neighbours."""
    a, b = block[:-LAG], block[LAG:]
    c = np.array([np.sum(a * np.roll(b, -s, axis=1)) for s in range(block.shape[1])])
    k = int(np.argmax(c))
    lo, mid, hi = c[k - 1], c[k], c[(k + 1) % c.size]
    s = k + 0.5 * (lo - hi) / (lo - 2 * mid + hi)
    s = s - block.shape[1] if s > block.shape[1] / 2 else s
    return float(s * dy / (LAG * dt))


def _measure_shift(given: MethodInput) -> list[Wave]:
    speeds = [_shift_speed(b, given.dt, given.dy) for b in given.blocks]
    speed = float(np.mean(speeds))
    return [
        Wave(
            method="shift",
            speed=speed,
            stderr=float(np.std(speeds, ddof=1) / np.sqrt(len(speeds))),
            full_record_speed=_shift_speed(given.fluctuations, given.dt, given.dy),
            strength=1.0,
            support=1.0,
            n_blocks=len(speeds),
            block_speeds=speeds,
            bins_per_sample=abs(speed) * given.dt / given.dy,
        )
    ]


SHIFT = WaveMethod("shift", "frame shift", "density fluctuations", _measure_shift)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    fields = synthetic_fields([Bump(PLANTED, 8.0)], seed=3)
    return write_run(tmp_path_factory.mktemp("registry") / "run", fields)


def test_a_registered_method_shows_in_every_output(run_dir, tmp_path, capsys):
    with registered(SHIFT):
        analysis = analyze_point([run_dir])
        data = write_outputs(analysis, tmp_path / "out", figures=False)
        fig = plot_waves(analysis.runs[0])
        legend = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
        row = wave_row(analysis.waves[0])
        assert main(["waves", str(run_dir / "fields.npz")]) == 0
        text = capsys.readouterr().out
        assert main(["waves", str(run_dir / "fields.npz"), "--json"]) == 0
        printed = json.loads(capsys.readouterr().out)
    run = data["runs"][0]
    wave = run["waves"]["waves"][0]
    speed = wave["shift"]["speed"]
    assert speed == pytest.approx(PLANTED, rel=0.1)  # the method measures what was planted
    assert wave["xcorr"]["speed"] == pytest.approx(PLANTED, rel=0.1)  # and pairs with xcorr
    assert run["wave_tests"][0]["shift_speed"] == speed
    assert data["summary"]["shift_speed"] == speed
    assert data["summary"]["shift_speed_err"] == wave["shift"]["stderr"]
    assert printed["waves"][0]["shift"]["speed"] == speed
    assert f"shift: {speed:+.4g}" in text
    csv = (tmp_path / "out" / "wave_speeds.csv").read_text().splitlines()
    header = csv[0].split(",")
    assert float(csv[1].split(",")[header.index("shift_speed")]) == pytest.approx(speed)
    md = (tmp_path / "out" / "wave_speeds.md").read_text().splitlines()
    assert "| frame shift (cm/s) |" in md[0]
    assert md[1].count("|---") == md[0].count(" | ") + 1  # one separator per column
    assert any(t.startswith(f"wave 1 shift: {speed:.3g}") for t in legend)
    assert analysis.waves[0].methods["shift"].mean == pytest.approx(speed)
    assert row["frame shift"].startswith(f"{speed:.3g}")


def test_an_unregistered_method_shows_nowhere(run_dir, tmp_path):
    data = write_outputs(analyze_point([run_dir]), tmp_path, figures=False)
    assert '"shift' not in json.dumps(data)  # neither a key nor a column
    assert "shift" not in (tmp_path / "wave_speeds.csv").read_text()
    assert [m.name for m in wave_methods.per_run_methods()] == ["xcorr", "fourier"]


def test_a_plugin_is_one_module_and_one_line(tmp_path, monkeypatch):
    """The two files of a new method: its module, and its line in PLUGINS."""
    (tmp_path / "gw_plugin_method.py").write_text(
        "from granwaves.analysis.wave_methods import WaveMethod\n"
        "METHOD = WaveMethod('plugged', 'plugged', 'nothing', lambda given: [])\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(wave_methods, "PLUGINS", ("gw_plugin_method:METHOD",))
    names = [m.name for m in wave_methods.per_run_methods()]
    assert names == ["xcorr", "fourier", "plugged"]
    assert "plugged_speed" in wave_methods.method_columns(None)
    monkeypatch.undo()
    assert "plugged" not in [m.name for m in wave_methods.methods()]
    sys.modules.pop("gw_plugin_method", None)


def test_the_registry_refuses_a_second_name_and_a_method_without_measure():
    with pytest.raises(ValueError, match="exists already"):
        wave_methods.register(WaveMethod("xcorr", "x", "", _measure_shift))
    with pytest.raises(ValueError, match="needs measure"):
        wave_methods.register(WaveMethod("nothing", "n", ""))
    assert [m.name for m in wave_methods.methods()] == [
        "tracking",
        "fourier",
        "fourier_group",
        "xcorr",
    ]
