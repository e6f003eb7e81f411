"""particles.init = "settled" in geometries that cannot hold the pour (issue 21, Fig.
mdohop's open hoppers): the discs are poured from a taller column, with the walls
continued, and must come to rest inside the geometry; a column that does not fit is an
InputError naming particles.count."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import granwaves

from granwaves.engines.settle import KE_FRACTION, SETTLED_CSV, cache_root
from granwaves.geometry import Hopper, Tube
from granwaves.packing import FILE_MAX_OVERLAP_FRACTION, overlapping_pairs
from granwaves.pour import POUR_MAX_FRACTION, pour_length

#: a small open hopper (L = 5, W0 = 1, theta = 5 deg) with mu = 0.5, gamma_s = 0: 160
#: discs of r = 0.1 +- 0.02 cover 0.70 of its area, more than a pour can start from
HOPPER = [
    'particles.init="settled"',
    "geometry.length=5.0",
    "geometry.half_angle_deg=5.0",
    "contact.mu=0.5",
    "wall.mu=0.5",
    "contact.gamma_t=0.0",
    "wall.gamma_t=0.0",
    "run.steps=100",
    "run.sample_every=50",
    "run.dump=false",
]


def _run(repo_root, out, count):
    sets = [a for s in [*HOPPER, f"particles.count={count}"] for a in ("--set", s)]
    spec = repo_root / "workflows" / "open_hopper.toml"
    return granwaves("run", spec, "-o", out, "--quiet", "--no-plot", *sets)


@pytest.mark.parametrize(
    "geom", [Tube(30.0, 1.0), Hopper(30.0, 1.0, False, 1.0), Hopper(30.0, 1.0, False, 5.0)]
)
def test_pour_length_holds_the_discs_at_the_pour_fraction(geom):
    """The column's area W0 h + h^2 tan(theta) holds the discs at most POUR_MAX_FRACTION
    full, and a centimetre less would not (or the geometry itself holds them)."""
    for count in (300, 1070, 2640):
        radii = np.random.default_rng(count).normal(0.1, 0.02, count)
        covered = float(np.sum(math.pi * radii**2))
        h = pour_length(geom, radii)

        def area(y):
            return y * (geom.width + y * geom.tan_theta)

        assert h >= geom.length and covered <= POUR_MAX_FRACTION * area(h) + 1e-9
        if h > geom.length:
            assert covered > POUR_MAX_FRACTION * area(h - 1.0)
        else:
            assert covered <= POUR_MAX_FRACTION * area(geom.length)


def test_open_hopper_settles_inside_at_rest_and_overfull_is_refused(
    tmp_path, repo_root, monkeypatch
):
    monkeypatch.setenv("GRANWAVES_SETTLE_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "run"
    proc = _run(repo_root, out, 160)
    assert proc.returncode == 0, proc.stderr
    settled = json.loads((out / "manifest.json").read_text())["settled"]
    assert settled["pour_length"] > 5.0 and settled["pour_steps"] > 0  # the taller column
    assert settled["ke_ratio"] < KE_FRACTION  # at rest
    assert 0.0 < settled["wall_fraction"] < 1.0  # the walls carry part of the weight
    assert (out / "settle.log").read_text().strip()
    data = np.loadtxt(cache_root() / settled["cache_key"] / SETTLED_CSV, delimiter=",", skiprows=1)
    x, r = data[:, :2], data[:, 4]
    assert len(r) == 160  # every disc, none lost
    d = 2.0 * r.mean()
    geom = Hopper(5.0, 1.0, False, 5.0)
    assert (x[:, 1] + r).max() < geom.length  # inside the hopper, below its open top
    assert (x[:, 1] - r).min() > -FILE_MAX_OVERLAP_FRACTION * d  # on the floor, not through
    left, right = geom.wall_distances(x[:, 0], x[:, 1])
    assert (r - np.minimum(left, right)).max() < FILE_MAX_OVERLAP_FRACTION * d
    # no pair overlaps beyond the documented bound of a settled column
    assert not len(overlapping_pairs(x, r - 0.5 * FILE_MAX_OVERLAP_FRACTION * d, geom, 0.0))
    # the run starts from these discs, all of them
    atoms = (out / "particles.data").read_text().split("\n")[2]
    assert atoms.strip() == "160 atoms"
    # 182 discs (0.83 of the area) settle higher than L = 5: refused, the key named
    bad = _run(repo_root, tmp_path / "bad", 182)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "particles.count = 182" in bad.stderr and "geometry.length = 5" in bad.stderr
