"""One row per physical wave (granwaves.analysis.physical_waves) on synthetic fields.

* A dispersive pattern (modes k1..k3 on one line omega = omega_0 - c_g k, so its phase
  velocities differ with k) is one wave with its group velocity, not several branches.
* A rigid non-sinusoidal pattern (a bump: all harmonics at one phase velocity) and a
  second, independent one are two waves, each with its tracking and Fourier speeds.
* ``granwaves analyze --json`` and analysis.json carry the ``waves`` list of the
  DESIGN.md contract, with a tracking method.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from granwaves.analysis.fieldsio import Run
from granwaves.analysis.physical_waves import dispersion
from granwaves.analysis.pipeline import analyze_runs
from granwaves.analysis.synthetic import Bump, synthetic_fields, write_run
from granwaves.fields import Fields


def packet(group: float, omega0: float, seed: int, nt: int = 1000) -> Fields:
    """Modes m = 1, 2, 3 of the tube, cos(k_m y - W_m t) with W_m = omega0 + group k_m:
    phase velocities omega0 / k_m + group, group velocity ``group``."""
    rng = np.random.default_rng(seed)
    length, nb, dt = 15.0, 15, 5e-3
    t, y = np.arange(nt) * dt, np.arange(nb) + 0.5
    n = np.full((nt, nb), 15.0)
    for m, amp in zip((1, 2, 3), (5.0, 4.0, 3.0), strict=True):
        k = 2 * np.pi * m / length
        n += amp * np.cos(k * y[None, :] - (omega0 + group * k) * t[:, None] + rng.uniform(0, 6))
    count = rng.poisson(np.clip(n, 0, None)).astype(float)
    return Fields(
        time=t, edges=np.linspace(0, length, nb + 1), count=count, vy=np.full((nt, nb), -20.0),
        area=np.ones(nb), length=length, periodic=True, source="packet",
    )  # fmt: skip


def _analysis(fields_list):
    return analyze_runs([Run(Path(f"r{i}"), f, None, None, "fields.npz")
                         for i, f in enumerate(fields_list)])  # fmt: skip


def test_dispersion_finds_the_line_of_a_dispersive_pattern():
    f = packet(-30.0, 8.0, seed=0)
    (pat,) = [p for p in dispersion(f) if len(p.k) >= 3]
    assert not pat.rigid and abs(pat.group_speed + 30.0) < 1.0
    speeds = pat.phase_speeds  # 8/k - 30 at k1, k2, k3
    exact = [8.0 / (2 * np.pi * m / 15.0) - 30.0 for m in (1, 2, 3)]
    assert np.allclose(speeds, exact, atol=1.0)


def test_phase_velocities_of_one_pattern_are_one_wave():
    a = _analysis([packet(-30.0, 8.0, seed=s) for s in (0, 1, 2)])
    strong = [w for w in a.waves if w.n_runs == 3]
    assert len(strong) == 1, [w.to_json() for w in a.waves]
    w = strong[0].to_json()
    assert abs(w["methods"]["fourier_group"] + 30.0) < 2.0
    assert w["direction"] == "down" and w["n_runs"] == 3


def test_two_independent_patterns_are_two_waves():
    """Two bumps at +40 and -35 cm/s (one per run, three seeds each, pooled): two
    waves, each with tracking, Fourier and xcorr speeds within 3 errors of the truth."""
    runs = [synthetic_fields([Bump(speed=40.0, amplitude=10.0)], seed=s) for s in (1, 2, 3)]
    runs += [synthetic_fields([Bump(speed=-35.0, amplitude=10.0)], seed=s) for s in (4, 5, 6)]
    a = _analysis(runs)
    found = sorted(a.waves, key=lambda w: w.speed.mean)
    assert [round(w.speed.mean) for w in found if w.n_runs == 3] == [-35, 40], [
        w.to_json() for w in found
    ]
    for w in (x for x in found if x.n_runs == 3):
        truth = 40.0 if w.direction == "up" else -35.0
        for m in ("tracking", "fourier", "xcorr"):
            rm = w.methods[m]
            assert abs(rm.mean - truth) < 3 * rm.err + 0.5, (m, rm)
        assert not w.disagreements


def test_analyze_json_has_the_waves_contract(tmp_path):
    from conftest import granwaves  # tests/ is on the path, the repository is not

    dirs = []
    for s in (1, 2):
        f = synthetic_fields([Bump(speed=40.0, amplitude=10.0)], seed=s)
        dirs.append(write_run(tmp_path / f"s{s}", f))
    out = tmp_path / "out"
    proc = granwaves("analyze", *dirs, "-o", out, "--json", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["branches"], "the branches output stays"
    assert data["waves"] == json.loads((out / "analysis.json").read_text())["waves"]
    (wave,) = [w for w in data["waves"] if w["n_runs"] == 2]
    for key in ("direction", "speed", "speed_err", "n_runs", "verdict", "methods"):
        assert key in wave
    assert any("track" in m for m in wave["methods"])
    assert wave["direction"] == ("up" if wave["speed"] > 0 else "down")
    assert abs(wave["methods"]["tracking"] - 40.0) < 3 * wave["method_errs"]["tracking"] + 0.5
