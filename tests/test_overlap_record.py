"""Measured validity (issue 21): the overlaps a run records every step, and the regimes
"free fall" and "intermittent" with the wall force as a fraction of the weight."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import granwaves

from granwaves.analysis.regimes import (
    ACCELERATING,
    FREE_FALL,
    INTERMITTENT,
    STATIC,
    STEADY,
    RegimeOptions,
    flow_regime,
    intermittency,
)
from granwaves.analysis.validity import MAX_OVERLAP_FRACTION, check_validity
from granwaves.contact import ContactLaw, hertz_max_overlap, map_to_lammps
from granwaves.fields import Fields
from granwaves.model import ScenarioModel
from granwaves.overlaps import pair_overlap_bound, pair_overlap_ratio, wall_overlap_bound


# ---- the bounds, against closed forms ---------------------------------------------------
def _ov_w(lam, ri, r_min, k_N):
    """flow.lmp's ov_w of a disc of radius ri whose virial eigenvalue is lam."""
    s = ri + r_min
    return 2 * lam / (k_N * math.sqrt(ri * r_min / s) * s**2.5)


@pytest.mark.parametrize("delta_over_r", [0.01, 0.1, 0.5])
def test_pair_bound_is_exact_for_the_smallest_equal_pair(delta_over_r):
    """Two equal discs of the smallest radius r pressed by delta, one contact each:
    F = k_N sqrt(r/2) delta^1.5, the virial's eigenvalue d F / 2 with d = 2 r - delta.
    The bound must give delta back (r_max = r_min here)."""
    r, k_N = 0.06, 4.47e6
    delta = delta_over_r * r
    force = k_N * math.sqrt(r / 2) * delta**1.5
    w = _ov_w(0.5 * (2 * r - delta) * force, r, r, k_N)
    assert pair_overlap_bound(w, r, r) == pytest.approx(delta, rel=1e-9)


def test_pair_bound_covers_larger_discs():
    """A larger disc (r_i = 2 r_min) on a larger partner: the bound is above the truth."""
    r_min, ri, rj, r_max, k_N = 0.05, 0.1, 0.12, 0.15, 4.47e6
    delta = 0.01
    force = k_N * math.sqrt(ri * rj / (ri + rj)) * delta**1.5
    w = _ov_w(0.5 * (ri + rj - delta) * force, ri, r_min, k_N)
    assert delta <= pair_overlap_bound(w, r_min, r_max) < 2.5 * delta  # loose: 2.1x here
    assert pair_overlap_ratio(1.0) == math.inf  # no root: the record cannot bound it


def test_wall_bound_inverts_hertz():
    k, r, delta = 1.58e7, 0.08, 0.004
    assert wall_overlap_bound(k * math.sqrt(r) * delta**1.5, k * math.sqrt(r)) == pytest.approx(
        delta
    )


# ---- the numpy engine's exact record against the Hertz collision --------------------------
def test_numpy_dem_records_the_hertz_peak_of_a_head_on_collision():
    """Two discs meeting head-on at v, no damping: the recorded overlap is the undamped
    Hertz peak (5 m_eff v^2 / (4 kn))^(2/5) (energy conservation), caught between samples."""
    from granwaves.dem import ReferenceDEM

    r, rho, kn, v = 0.1, 1.0, 1e6, 100.0
    law = ContactLaw(kn=kn, kt=0.0, gamma_n=0.0, gamma_t=0.0, mu=0.0)
    pair = map_to_lammps(law, r_ref=r / 2)
    x = np.array([[0.5, 1.0], [0.5, 1.0 + 2 * r + 0.01]])
    vel = np.array([[0.0, v / 2], [0.0, -v / 2]])
    dem = ReferenceDEM(x, vel, np.full(2, r), pair_contact=pair, dt=1e-6, density=rho)
    dem.run(3000)
    m_eff = 0.5 * rho * math.pi * r * r
    expected = hertz_max_overlap(kn, m_eff, v)
    assert dem.overlap_record[0] == pytest.approx(expected, rel=2e-3)
    assert dem.overlap_record[1] == 0.0  # no walls


# ---- validity from the record --------------------------------------------------------------
def _flat_fields(v=-40.0, nt=200, nb=15):
    t = np.arange(nt) * 5e-3
    count = np.full((nt, nb), 15.0)
    return Fields(
        t,
        np.linspace(0, 15, nb + 1),
        count,
        np.full((nt, nb), v),
        np.ones(nb),
        15.0,
        True,
        gravity=981.0,
    )


def test_recorded_overlap_decides_validity():
    f = _flat_fields(-3000.0)  # speeds the inference would call invalid
    spec = {
        "contact": {"kn": 1e6},
        "particles": {"radius_mean": 0.1, "density": 1.0},
        "wall": {"mu": 0.5},
        "geometry": {"half_angle_deg": 0.0},
    }
    inferred = check_validity(f, ScenarioModel.from_spec(spec))
    assert not inferred.valid and inferred.method == "inferred"
    assert inferred.invalid_reason.startswith("inferred")
    ok = {"pair": 0.04, "wall": 0.02, "method": "exact"}
    measured = check_validity(f, ScenarioModel.from_spec(spec), {"max_overlap_over_diameter": ok})
    assert measured.valid and measured.method == "recorded"
    assert measured.to_json()["max_overlap_over_diameter"] == ok
    bad = {"pair": 0.1, "wall": MAX_OVERLAP_FRACTION + 0.01, "method": "exact"}
    v = check_validity(f, ScenarioModel.from_spec(spec), {"max_overlap_over_diameter": bad})
    assert not v.valid and "wall overlap" in v.invalid_reason
    beyond = check_validity(
        f, ScenarioModel.from_spec(spec), {"max_overlap_over_diameter": {"pair": None, "wall": 0.0}}
    )
    assert not beyond.valid


# ---- regimes on synthetic data of known class ---------------------------------------------
def _fields(v_of_t, wall_fraction=0.0, nt=400, nb=15, seed=0, noise=3.0):
    rng = np.random.default_rng(seed)
    t = np.arange(nt) * 5e-3
    count = np.full((nt, nb), 15.0)
    vy = v_of_t(t)[:, None] + rng.normal(0, noise, (nt, nb))
    mass = count * 0.0314
    wall = wall_fraction * mass * 981.0
    return Fields(
        t,
        np.linspace(0, 15, nb + 1),
        count,
        vy,
        np.ones(nb),
        15.0,
        True,
        wall_fy=wall,
        mass=mass,
        gravity=981.0,
    )


def test_free_fall_without_wall_force_is_the_papers_regime_2():
    r = flow_regime(_fields(lambda t: -981.0 * t))
    assert r["regime"] == FREE_FALL and r["wall_force_fraction"] == pytest.approx(0.0)


def test_acceleration_with_wall_force_is_accelerating_not_free_fall():
    r = flow_regime(_fields(lambda t: -0.5 * 981.0 * t, wall_fraction=0.5))
    assert r["regime"] == ACCELERATING
    assert r["wall_force_fraction"] == pytest.approx(0.5)
    # g-like acceleration but the walls carry 30 %: not a free fall
    r = flow_regime(_fields(lambda t: -981.0 * t, wall_fraction=0.3))
    assert r["regime"] == ACCELERATING


def _stop_go(t, period=0.4, speed=-60.0):
    return np.where((t // (period / 2)) % 2 == 0, 0.0, speed)


def test_stop_and_go_flow_is_intermittent():
    r = flow_regime(_fields(_stop_go, wall_fraction=0.8, noise=0.5))
    assert r["regime"] == INTERMITTENT
    assert r["intermittency"]["stops"] >= 2 and r["intermittency"]["restarts"] >= 2


def test_intermittency_test_can_say_no():
    opts = RegimeOptions()
    rng = np.random.default_rng(3)
    steady = -40.0 + rng.normal(0, 5, 400)  # fluctuating, never stopping
    assert not intermittency(steady, opts)["intermittent"]
    # noise around the stop threshold is not a restart (hysteresis)
    jitter = np.abs(rng.normal(0, 2.0, 400))
    assert not intermittency(jitter, opts)["intermittent"]
    one_stop = np.where(np.arange(400) < 100, -50.0, 0.0)  # flows, stops for good
    assert not intermittency(one_stop, opts)["intermittent"]
    assert flow_regime(_fields(lambda t: -40 + 0 * t, wall_fraction=0.6))["regime"] == STEADY
    stopping = flow_regime(_fields(lambda t: -60 * np.exp(-t / 0.1), wall_fraction=1.0))
    assert stopping["regime"] == STATIC


# ---- a real run: done-when #1 of issue 21 ---------------------------------------------------
MU_WP_REGIMES = [  # workflows/mu_wp_regimes.toml's settings, the record looked at every step
    "contact.mu=0.5",
    "contact.gamma_t=0.0",
    "wall.gamma_t=0.0",
    "run.dump=false",
    "run.overlap_every=1",
]


def test_mu_wp_05_tube_is_a_valid_free_fall(tmp_path, tube_spec_file):
    """The mu_wp = 0.5 tube from the default (spaced) start loses its agitation and falls
    freely: the paper's regime 2, valid by its recorded overlaps (the inference called it
    invalid: |v_y| taken as an impact speed)."""
    out = tmp_path / "run"
    sets = [*MU_WP_REGIMES, "wall.mu=0.5", "run.steps=50000"]
    args = [a for s in sets for a in ("--set", s)]
    proc = granwaves("run", tube_spec_file, "-o", out, "--quiet", "--no-plot", *args)
    assert proc.returncode == 0, proc.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    rec = manifest["max_overlap_over_diameter"]
    assert 0 < rec["pair"] < MAX_OVERLAP_FRACTION and 0 < rec["wall"] < MAX_OVERLAP_FRACTION
    proc = granwaves("analyze", out, "--json")
    assert proc.returncode == 0, proc.stderr
    run = json.loads(proc.stdout)["runs"][0]
    assert run["valid"] and run["validity_method"] == "recorded"
    assert run["regime"]["regime"] == FREE_FALL
    assert run["regime"]["acceleration_over_g"] == pytest.approx(-1.0, abs=0.01)


def test_lammps_bound_covers_the_numpy_engines_exact_record(tmp_path, tube_spec_file):
    """The same 3000 steps of a frictional tube on both engines (the same trajectory up to
    round-off): LAMMPS's bound is at or above the reference DEM's exact overlaps."""
    sets = [*MU_WP_REGIMES, "wall.mu=0.5", "run.steps=3000", "run.sample_every=100"]
    args = [a for s in sets for a in ("--set", s)]
    rec = {}
    for engine in ("lammps", "numpy"):
        out = tmp_path / engine
        proc = granwaves(
            "run", tube_spec_file, "-o", out, "--quiet", "--no-plot", "--engine", engine, *args
        )
        assert proc.returncode == 0, proc.stderr
        rec[engine] = json.loads((out / "manifest.json").read_text())["max_overlap_over_diameter"]
    assert rec["numpy"]["method"].startswith("exact")
    for key in ("pair", "wall"):
        assert rec["numpy"][key] > 0
        assert rec["lammps"][key] >= rec["numpy"][key] * (1 - 1e-6)
        assert rec["lammps"][key] < 4 * rec["numpy"][key]


def test_default_record_is_looked_at_once_per_sample_and_says_so(tmp_path, tube_spec_file):
    """Without run.overlap_every the LAMMPS record costs little and is looked at once per
    sample; its method says that peaks between can be missed."""
    out = tmp_path / "run"
    sets = ["run.steps=400", "run.sample_every=100", "run.dump=false"]
    args = [a for s in sets for a in ("--set", s)]
    proc = granwaves("run", tube_spec_file, "-o", out, "--quiet", "--no-plot", *args)
    assert proc.returncode == 0, proc.stderr
    assert "ave/histo ${overlap_every} ${overlap_repeat}" in (out / "deck.lmp").read_text()
    rec = json.loads((out / "manifest.json").read_text())["max_overlap_over_diameter"]
    assert rec["every_steps"] == 100 and "every 100 steps" in rec["method"]


@pytest.mark.parametrize("k", ["-1", "30"])
def test_overlap_every_must_divide_the_sample_interval(tmp_path, tube_spec_file, k):
    sets = ["--set", f"run.overlap_every={k}"]
    proc = granwaves("deck", tube_spec_file, "-o", tmp_path / "d", *sets)
    assert proc.returncode == 2 and "run.overlap_every" in proc.stderr
    assert "Traceback" not in proc.stderr
