"""The exact LAMMPS overlap record (run.overlap_record = "exact",
granwaves.engines.exact_overlaps): against brute force, against the contact ODE's peak, and
the trajectory it must leave alone."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from granwaves.dem.reference import normal_collision
from granwaves.dumpbins import read_dump
from granwaves.engines import get_engine
from granwaves.engines.exact_overlaps import ExactOverlaps
from granwaves.errors import InputError
from granwaves.geometry import geometry_from_section
from granwaves.model import ScenarioModel
from granwaves.runner import run_scenario
from granwaves.validate.common import collision_rows, collision_spec, load_spec, write_init_csv

TUBE = {"kind": "tube", "length": 6.0, "width": 1.0, "half_angle_deg": 0.0}


def _brute(pos: np.ndarray, r: np.ndarray, period: float, width: float) -> tuple[float, float]:
    """Largest pair and wall overlap over all pairs (nearest image along y)."""
    d = pos[:, None, :] - pos[None, :, :]
    d[..., 1] -= period * np.round(d[..., 1] / period)
    ov = r[:, None] + r[None, :] - np.hypot(d[..., 0], d[..., 1])
    np.fill_diagonal(ov, -np.inf)
    wall = np.max(np.maximum(r - pos[:, 0], r - (width - pos[:, 0])))
    return max(0.0, float(ov.max())), max(0.0, float(wall))


def test_record_equals_brute_force_every_step():
    """Random walks of 40 discs in a periodic tube, with a fast common fall on top (the
    list must survive it): the record is the brute-force maximum over the steps, exactly."""
    rng = np.random.default_rng(5)
    n, period, width = 40, TUBE["length"], TUBE["width"]
    r = rng.uniform(0.06, 0.14, n)
    ids = rng.permutation(np.arange(1, n + 1))  # LAMMPS hands atoms in any order
    radius_by_id = np.zeros(n + 1)
    radius_by_id[ids] = r
    pos = np.column_stack((rng.uniform(0.1, 0.9, n), rng.uniform(0, period, n)))
    geometry = geometry_from_section({**TUBE, "boundary": "periodic"})
    record = ExactOverlaps(radius_by_id, geometry, 0.0, period)
    want_pair = want_wall = 0.0
    for _ in range(400):
        pos = pos + rng.normal(0.0, 0.004, pos.shape) + (0.0, -0.05)
        pos[:, 0] = np.clip(pos[:, 0], 0.02, width - 0.02)
        record.observe(ids, pos.copy())
        p, w = _brute(np.column_stack((pos[:, 0], np.mod(pos[:, 1], period))), r, period, width)
        want_pair, want_wall = max(want_pair, p), max(want_wall, w)
    assert want_pair > 0.05 and want_wall > 0.0  # the walk did make contacts
    assert record.pair == pytest.approx(want_pair, abs=1e-12)
    assert record.wall == pytest.approx(want_wall, abs=1e-12)
    assert 1 < record.builds < 400  # listed again as the discs moved, not every step


def _collision(tmp_path, kind: str, v_impact: float = 100.0) -> tuple[dict, float]:
    """A head-on pair collision or a wall bounce of mean discs, sampled only at the start
    and the end (the peak falls between samples), with the exact record."""
    base = ScenarioModel.from_spec({})
    r, m = base.particles.radius_mean, base.particles.mean_mass
    side = base.contact if kind == "pair" else base.wall
    ref = normal_collision(side.kn, side.gamma_n, 1.0, m / 2.0 if kind == "pair" else m, v_impact)
    dt = 2.0e-6
    gap = 20 * dt * v_impact
    steps = math.ceil((gap / v_impact + 1.4 * ref.contact_time) / dt)
    rows = collision_rows(kind, r, v_impact, gap)
    spec = collision_spec(write_init_csv(tmp_path / "start.csv", rows), 2.0, r, dt, steps)
    spec["run"].update(sample_every=steps, overlap_every=1, overlap_record="exact", dump=False)
    manifest = run_scenario(spec, tmp_path / kind, "lammps", quiet=True, plot=False)
    return manifest["max_overlap_over_diameter"], ref.max_overlap / (2.0 * r)


@pytest.mark.parametrize("kind", ["pair", "wall"])
def test_record_catches_the_peak_between_samples(tmp_path, kind):
    """The recorded peak is the contact ODE's largest overlap (the paper's law, solve_ivp)
    to the time step's resolution, though no sample falls near it; the deck's bound is
    above it."""
    got, want = _collision(tmp_path, kind)
    assert got["method"].startswith("exact, every step (LAMMPS")
    assert got[kind] == pytest.approx(want, rel=2e-3)
    assert got["bound"][kind] >= got[kind] * (1 - 1e-9)


def test_record_leaves_the_trajectory_alone(tmp_path):
    """A frictional tube with agitation: the dump with the record is byte for byte the dump
    without; the record is at most the deck's bound and at least every dumped frame's."""
    spec = load_spec(
        [
            "particles.count=60",
            "particles.init_velocity_sd=30.0",
            "geometry.length=6.0",
            "contact.mu=0.5",
            "wall.mu=0.9",
            "run.steps=1500",
            "run.sample_every=10",
            "run.overlap_every=1",
        ]
    )
    exact = copy.deepcopy(spec)
    exact["run"]["overlap_record"] = "exact"
    plain = run_scenario(spec, tmp_path / "bound", "lammps", quiet=True, plot=False)
    rec = run_scenario(exact, tmp_path / "exact", "lammps", quiet=True, plot=False)
    dumps = [(tmp_path / d / "dump.lammpstrj").read_bytes() for d in ("bound", "exact")]
    assert dumps[0] == dumps[1]
    got = rec["max_overlap_over_diameter"]
    assert got["pair"] > 0.0
    for side in ("pair", "wall"):
        if plain["max_overlap_over_diameter"][side] is not None:
            assert got[side] <= plain["max_overlap_over_diameter"][side] * (1 + 1e-9)
    frames = read_dump(tmp_path / "exact" / "dump.lammpstrj")
    r = frames["radius"][0]
    worst = max(
        _brute(np.column_stack((x, np.mod(y, 6.0))), r, 6.0, 1.0)[0]
        for x, y in zip(frames["x"], frames["y"], strict=True)
    )
    assert got["pair"] * 0.2 >= worst * (1 - 1e-9)  # over the mean diameter 2 * 0.1


@pytest.mark.parametrize(("engine", "ranks"), [("liggghts", 1), ("lammps", 2)])
def test_refused_where_it_cannot_run(engine, ranks):
    scenario = ScenarioModel.from_spec({"run": {"overlap_record": "exact"}})
    with pytest.raises(InputError, match="run.overlap_record"):
        get_engine(engine, ranks).check(scenario)
