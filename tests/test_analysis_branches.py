"""Wave branches across runs, and the kinetic / dynamic / advected verdicts, on synthetic
fields of known answer (granwaves.analysis.branches, .kinetic, .pipeline)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from granwaves.analysis.branches import group_waves
from granwaves.analysis.fieldsio import load_run
from granwaves.analysis.options import AnalysisOptions
from granwaves.analysis.pipeline import analyze_runs
from granwaves.analysis.synthetic import (
    PARTICLE_MASS,
    Bump,
    parabolic_flux,
    synthetic_fields,
    write_run,
)
from granwaves.fields import Fields

FLUX = parabolic_flux()
OPTS = AnalysisOptions(r_scan=())


def _analyse(tmp_path, fields_list):
    runs = [load_run(write_run(tmp_path / f"run{i}", f)) for i, f in enumerate(fields_list)]
    return analyze_runs(runs, OPTS)


def test_two_branches_whose_dominance_flips(tmp_path):
    """An upward (+25) and a downward (-10) wave whose strengths swap between seeds: the
    branches keep their speeds; no branch averages the two waves."""
    fields = []
    for seed in range(4):
        strong, weak = 8.0, 6.0
        up, down = (strong, weak) if seed % 2 == 0 else (weak, strong)
        bumps = [Bump(25.0, up, 1.5, 3.0), Bump(-10.0, down, 1.5, 10.0)]
        fields.append(synthetic_fields(bumps, velocity=-60.0, seed=seed))
    a = _analyse(tmp_path, fields)
    dominant = [r.dominant.direction for r in a.runs]
    assert set(dominant) == {"up", "down"}  # the dominance really flips
    up, down = a.branch("up"), a.branch("down")
    assert up.n_runs == 4 and down.n_runs == 4
    for b, truth in ((up, 25.0), (down, -10.0)):
        assert b.speed.between_runs
        assert abs(b.speed.mean - truth) < max(3 * b.speed.err, 0.5), (b.speed, truth)
    data = a.to_json()
    assert {"direction", "speed", "speed_err", "n_runs", "verdict"} <= set(data["branches"][0])


@dataclass
class _W:
    speed: float
    speed_err: float | None = 0.5
    strength: float = 1.0


def test_grouping_links_close_speeds_and_splits_repeats():
    entries = [(0, _W(20.8)), (1, _W(27.4)), (2, _W(27.8)), (2, _W(-9.8)), (0, _W(-9.0))]
    groups = group_waves(entries)
    speeds = sorted(sorted(w.speed for _, w in g) for g in groups)
    assert speeds == [[-9.8, -9.0], [20.8, 27.4, 27.8]]
    # one run with two waves 6 cm/s apart within one linked group: cut between them
    groups = group_waves([(0, _W(10.0)), (1, _W(13.0)), (0, _W(16.0))])
    assert sorted(len(g) for g in groups) == [1, 2]
    assert all(len({r for r, _ in g}) == len(g) for g in groups)


def _jam_fields(n1: float, n2: float, fraction: float, seed: int, nt: int = 1500) -> Fields:
    """A dense plateau n2 (a fraction of the tube) in a dilute n1 of the flux law j(n),
    moving at the chord c = (j(n2) - j(n1)) / (n2 - n1) (the Lighthill-Whitham shock);
    in its edges the flux is on the chord line, j1 + c (n - n1), as mass conservation
    requires of a profile that translates rigidly."""
    rng = np.random.default_rng(seed)
    nb, length, dt = 30, 15.0, 5.0e-3
    edges = np.linspace(0, length, nb + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    chord = float((FLUX(n2) - FLUX(n1)) / (n2 - n1))
    t = np.arange(nt) * dt
    half = 0.5 * fraction * length
    pos = np.mod(centres[None, :] - chord * t[:, None] - 4.0 + 0.5 * length, length)
    dist = np.abs(pos - 0.5 * length)
    shape = 0.5 * (1 - np.tanh((dist - half) / 0.15))
    n_true = n1 + (n2 - n1) * shape
    area = np.full(nb, length / nb)
    count = rng.poisson(n_true * area).astype(float)
    n_real = count / area
    with np.errstate(divide="ignore", invalid="ignore"):
        j_true = float(FLUX(n1)) + chord * (n_true - n1)
        vy = np.where(count > 0, j_true / n_true, np.nan)
    vy = vy + 10.0 / np.sqrt(np.maximum(count, 1)) * rng.standard_normal(vy.shape)
    del n_real
    mass = count * PARTICLE_MASS
    return Fields(
        t,
        edges,
        count,
        vy,
        area,
        length,
        True,
        wall_fy=mass * 981.0,
        mass=mass,
        gravity=981.0,
        source="jam",
    )


def test_jam_moves_at_the_chord_not_the_tangent(tmp_path):
    n1, n2 = 6.0, 22.0
    chord = float((FLUX(n2) - FLUX(n1)) / (n2 - n1))
    a = _analyse(tmp_path, [_jam_fields(n1, n2, 0.3, seed=s) for s in range(3)])
    b = a.leading_branch
    assert b.n_runs == 3 and b.speed.mean == pytest.approx(chord, abs=2.0)
    assert b.vs_chord.agree, b.reasons
    assert b.vs_tangent.agree is False, b.reasons  # tangent at <n> = 10.8: -34 vs -8
    assert b.verdict == "kinetic", b.reasons


def test_advected_pattern(tmp_path):
    """Density disorder carried by the flow: the bump moves with the particles."""
    fields = [
        synthetic_fields([Bump(-40.0, 6.0, 1.5, 3.0)], velocity=-40.0, seed=s) for s in range(3)
    ]
    a = _analyse(tmp_path, fields)
    b = a.leading_branch
    assert b.speed.mean == pytest.approx(-40.0, abs=1.0)
    assert b.vs_flow.agree and b.verdict == "advected", b.reasons


def test_growing_pattern_is_dynamic(tmp_path):
    fields = [
        synthetic_fields([Bump(-49.0, 2.0, 1.5, 3.0, growth_rate=0.5)], velocity=-60.0, seed=s)
        for s in range(3)
    ]
    a = _analyse(tmp_path, fields)
    b = a.leading_branch
    assert b.verdict == "dynamic", b.reasons
    assert abs(b.growth.mean - 0.5) < 4 * b.growth.err
    assert a.verdict == "dynamic"


def test_kinetic_wave_verdict_and_json(tmp_path):
    background = 18.0
    bump_mass = 6.0 * 1.5 * math.sqrt(2 * math.pi) / 15.0
    c = float(FLUX.slope(background + bump_mass))
    fields = [
        synthetic_fields([Bump(c, 6.0, 1.5, 3.0)], flux=FLUX, background=background, seed=s)
        for s in range(3)
    ]
    a = _analyse(tmp_path, fields)
    assert a.verdict == "kinetic" and a.leading_branch.n_runs == 3
    assert a.regime_fractions == {"steady waves": 1.0}
    assert a.mean_flow.n_runs == 3 and a.mean_flow.between_runs
