"""Validity of a run (Hertz overlap at the impact speeds reached), regimes with errors,
and the emptied open hopper (granwaves.analysis.validity, .regimes, .waves)."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from granwaves.analysis.regimes import UNDETERMINED, flow_regime
from granwaves.analysis.synthetic import Bump, synthetic_fields, write_run
from granwaves.analysis.validity import MAX_OVERLAP_FRACTION, check_validity, hertz_overlap
from granwaves.analysis.waves import measure_waves
from granwaves.fields import Fields
from granwaves.model import ScenarioModel

PAPER = {"contact": {"kn": 1.0e6}, "particles": {"radius_mean": 0.1, "density": 1.0}}
M_EFF = 0.5 * math.pi * 0.1**2


def test_hertz_overlap_is_the_contact_odes_deepest_point():
    """The undamped m_eff d'' = -kn d^1.5 from first touch at v: the deepest overlap."""
    v = 600.0
    sol = solve_ivp(
        lambda t, y: [y[1], -1.0e6 / M_EFF * max(y[0], 0.0) ** 1.5],
        (0, 1e-3),
        [0.0, v],
        rtol=1e-10,
        atol=1e-14,
        max_step=1e-7,
    )
    assert hertz_overlap(1.0e6, M_EFF, v) == pytest.approx(sol.y[0].max(), rel=1e-4)
    # the figure: 600 cm/s gives about 0.14 cm = 70 % of a diameter
    assert hertz_overlap(1.0e6, M_EFF, 600.0) == pytest.approx(0.138, abs=0.002)


def _fields(fast: float, slow: float, nt: int = 400) -> Fields:
    """A tube with one bin falling at ``fast`` onto the bin below it at ``slow``."""
    f = synthetic_fields([Bump(-40.0, 4.0)], velocity=-40.0, velocity_noise=0.0, nt=nt, seed=0)
    vy = np.full_like(f.vy, slow)
    vy[:, 8] = fast
    return replace(f, vy=vy)


def test_fast_impacts_make_a_run_invalid():
    threshold_v = math.sqrt(
        4 * 1.0e6 * (MAX_OVERLAP_FRACTION * 0.2) ** 2.5 / (5 * M_EFF)
    )  # ~170 cm/s
    assert 150 < threshold_v < 190
    ok = check_validity(
        _fields(-120.0, -20.0), ScenarioModel.from_spec(PAPER)
    )  # gaps on clusters: ~100 cm/s
    assert ok.valid and ok.impact_speed == pytest.approx(100.0, rel=0.01)
    bad = check_validity(_fields(-620.0, -20.0), ScenarioModel.from_spec(PAPER))
    assert not bad.valid and "Hertz overlap" in bad.invalid_reason
    assert bad.overlap_over_diameter == pytest.approx(0.69, abs=0.02)
    # the lower half of an open tube falling away from the upper half: no impact
    apart = _fields(-20.0, -20.0)
    vy = apart.vy.copy()
    vy[:, :8] = -500.0
    apart = replace(apart, vy=vy, periodic=False)
    assert check_validity(apart, ScenarioModel.from_spec(PAPER)).impact_speed < 1.0
    # with static wall friction a disc can stick to the wall: the flow speed counts
    frictional = {**PAPER, "wall": {"mu": 0.9}}
    assert not check_validity(_fields(-600.0, -600.0), ScenarioModel.from_spec(frictional)).valid
    assert check_validity(
        _fields(-600.0, -600.0), ScenarioModel.from_spec(PAPER)
    ).valid  # frictionless walls
    assert check_validity(_fields(-600.0, -20.0), None).valid  # no spec: not checked


def test_regime_needs_an_error_small_enough_to_tell():
    f = synthetic_fields([Bump(-40.0, 4.0)], velocity=-40.0, velocity_noise=400.0, seed=1)
    r = flow_regime(f.select(0, 160))
    assert r["regime"] == UNDETERMINED and "too uncertain" in r["reason"]


def test_emptied_open_hopper_has_no_wave_in_waves_and_analyze(tmp_path):
    from test_analysis_cli import gw

    f = synthetic_fields([Bump(-82.0, 6.0)], periodic=False, period=40.0, seed=2)
    count = f.count.copy()
    count[120:] = 0
    vy = np.where(count > 0, f.vy, np.nan)
    empty = replace(
        f, count=count, vy=vy, wall_fy=f.wall_fy * (count > 0), mass=f.mass * (count > 0)
    )
    assert measure_waves(empty).status == "no significant wave"
    d = write_run(tmp_path / "emptied", empty)
    proc = gw("waves", d / "fields.npz", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["status"] == "no significant wave" and out["speed"] is None
    assert any("emptied" in n for n in out["notes"])
    proc = gw("analyze", d, "--json", "--no-figures")
    a = json.loads(proc.stdout)
    assert a["branches"] == [] and a["wave_speed"] is None


def test_inferred_overlap_uses_the_runs_mass_convention():
    """Spheres of the same radius and density weigh 4r/3 times a disc (cgs): the
    inferred Hertz overlap at the same impact speed is (4r/3)^(2/5) times deeper."""
    fields = _fields(-120.0, -20.0)
    disc = check_validity(fields, ScenarioModel.from_spec(PAPER))
    sphere_spec = {**PAPER, "particles": {**PAPER["particles"], "mass": "sphere"}}
    sphere = check_validity(fields, ScenarioModel.from_spec(sphere_spec))
    ratio = (4.0 * 0.1 / 3.0) ** 0.4
    assert sphere.impact_speed == disc.impact_speed
    assert sphere.max_overlap == pytest.approx(disc.max_overlap * ratio, rel=1e-12)
