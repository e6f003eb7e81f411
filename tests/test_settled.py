"""Prepared starts (issue 21): particles.init = "settled" (LAMMPS and numpy engines),
init = "file" with a settled column's overlaps, the lattice start for every seed, and
the warning for a periodic tube without agitation."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import granwaves

from granwaves import scenario
from granwaves.engines.settle import KE_FRACTION, SETTLED_CSV, cache_root
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing, overlapping_pairs

FRICTION = ["contact.mu=0.5", "contact.gamma_t=0.0", "wall.gamma_t=0.0", "run.dump=false"]


def _run(spec_file, out, sets, *extra):
    args = [a for s in sets for a in ("--set", s)]
    return granwaves("run", spec_file, "-o", out, "--quiet", "--no-plot", *args, *extra)


@pytest.fixture()
def settle_cache(tmp_path, monkeypatch):
    path = tmp_path / "settle-cache"
    monkeypatch.setenv("GRANWAVES_SETTLE_CACHE", str(path))
    return path


def test_settled_mu_wp_12_column_is_static_and_reused(tmp_path, tube_spec_file, settle_cache):
    """Done-when #2: the paper's tube settled with mu_wp = 1.2 comes to rest; the walls
    carry part of the weight at t = 0; a second run with other run settings reuses the
    settled discs, which are the same bit for bit."""
    sets = [*FRICTION, "wall.mu=1.2", 'particles.init="settled"', "run.steps=30000"]
    out = tmp_path / "a"
    proc = _run(tube_spec_file, out, sets)
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / "manifest.json").read_text())
    settled = m["settled"]
    assert not settled["reused"] and settled["ke_ratio"] < KE_FRACTION
    assert 0.05 < settled["wall_fraction"] < 1.0  # the walls hold part of the column
    assert (out / "settle.log").read_text().strip()
    proc = granwaves("analyze", out, "--json")
    run = json.loads(proc.stdout)["runs"][0]
    assert run["valid"] and run["regime"]["regime"] == "static column"
    assert run["regime"]["wall_force_fraction"] > 0.9
    # reuse: other steps, same settling inputs
    out_b = tmp_path / "b"
    assert _run(tube_spec_file, out_b, [*sets[:-1], "run.steps=2000"]).returncode == 0
    mb = json.loads((out_b / "manifest.json").read_text())
    assert mb["settled"]["reused"] and mb["settled"]["cache_key"] == settled["cache_key"]
    assert (out_b / "particles.data").read_text() == (out / "particles.data").read_text()
    # a settled state saved as a file restarts: its overlaps and velocities are accepted
    csv = cache_root() / settled["cache_key"] / SETTLED_CSV
    sets_file = [*FRICTION, "wall.mu=1.2", 'particles.init="file"', f'particles.init_file="{csv}"']
    assert _run(tube_spec_file, tmp_path / "c", [*sets_file, "run.steps=1000"]).returncode == 0


def test_settling_is_deterministic_and_other_friction_settles_anew(
    tmp_path, tube_spec_file, monkeypatch
):
    sets = [*FRICTION, "wall.mu=0.9", 'particles.init="settled"', "run.steps=100"]
    data = []
    for k in range(2):
        monkeypatch.setenv("GRANWAVES_SETTLE_CACHE", str(tmp_path / f"cache{k}"))
        assert _run(tube_spec_file, tmp_path / f"r{k}", sets).returncode == 0
        data.append((tmp_path / f"r{k}" / "particles.data").read_text())
    assert data[0] == data[1]
    # the run's own friction decides the settled state
    assert _run(tube_spec_file, tmp_path / "r2", [*sets, "wall.mu=0.5"]).returncode == 0
    assert (tmp_path / "r2" / "particles.data").read_text() != data[0]


def test_numpy_engine_settles_with_its_own_law(tmp_path, tube_spec_file, settle_cache):
    """A small column (N = 60, L = 5) settled by the reference DEM."""
    sets = [*FRICTION, "wall.mu=1.0", 'particles.init="settled"', "run.steps=200"]
    sets += ["particles.count=60", "geometry.length=5.0"]
    out = tmp_path / "n"
    proc = _run(tube_spec_file, out, sets, "--engine", "numpy")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "manifest.json").read_text())["settled"]
    assert s["ke_ratio"] < KE_FRACTION and 0.0 < s["wall_fraction"] < 1.0


@pytest.mark.parametrize("kind", ["tube", "hopper"])
def test_lattice_packs_every_seed_of_the_papers_geometries(kind):
    for seed in range(1, 9):
        sets = ['particles.init="lattice"', f"particles.seed={seed}"]
        if kind == "hopper":
            sets += ['geometry.kind="hopper"', "geometry.half_angle_deg=10"]
        spec = scenario.load(None, sets)
        geom = ScenarioModel.from_spec(spec).geometry
        pk = make_packing(ScenarioModel.from_spec(spec))
        assert pk.count == 225
        assert len(overlapping_pairs(pk.x, pk.radius, geom)) == 0
        assert np.all((pk.x[:, 1] >= 0) & (pk.x[:, 1] < geom.length))


def test_periodic_tube_without_agitation_warns(tmp_path, tube_spec_file):
    proc = _run(tube_spec_file, tmp_path / "w", ["particles.init_velocity_sd=0", "run.steps=100"])
    assert proc.returncode == 0
    assert "no contacts and none will ever form" in proc.stderr
    quiet = _run(tube_spec_file, tmp_path / "q", ["run.steps=100"])
    assert "none will ever form" not in quiet.stderr
