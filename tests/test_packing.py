"""Initial packings: overlap-free, inside the walls, reproducible from the seed."""

from __future__ import annotations

import numpy as np
import pytest

from granwaves import packing, scenario
from granwaves.deck import build_deck
from granwaves.errors import InputError
from granwaves.geometry import Tube
from granwaves.model import ScenarioModel


def _make(*sets):
    spec = scenario.load(None, list(sets))
    return (
        spec,
        packing.make_packing(ScenarioModel.from_spec(spec)),
        ScenarioModel.from_spec(spec).geometry,
    )


def _assert_valid(pk, geom):
    assert len(packing.overlapping_pairs(pk.x, pk.radius, geom)) == 0
    lo, hi = geom.x_limits(pk.x[:, 1])
    assert np.all(pk.x[:, 0] - pk.radius > lo)
    assert np.all(pk.x[:, 0] + pk.radius < hi)
    assert np.all((pk.x[:, 1] >= 0) & (pk.x[:, 1] < geom.length))


@pytest.mark.parametrize("count", [150, 225, 280, 337])
def test_spaced_is_overlap_free_and_nearly_equally_spaced(count):
    spec, pk, geom = _make(f"particles.count={count}")
    _assert_valid(pk, geom)
    spacing = geom.length / count
    order = np.sort(pk.x[:, 1])
    ideal = (np.arange(count) + 0.5) * spacing
    # relaxation may shift a disc in y, but never by more than a mean radius
    assert np.abs(order - ideal).max() < 0.1


def test_spaced_without_relaxation_is_exactly_equally_spaced():
    # a dilute tube: golden-ratio offsets already clear every neighbour
    spec, pk, geom = _make("particles.count=60", "particles.radius_sd=0.0")
    assert np.allclose(np.sort(pk.x[:, 1]), (np.arange(60) + 0.5) * 15 / 60)


@pytest.mark.parametrize("count", [225, 337])
def test_lattice_is_overlap_free(count):
    spec, pk, geom = _make('particles.init="lattice"', f"particles.count={count}")
    _assert_valid(pk, geom)


def test_lattice_refuses_more_particles_than_sites():
    # 5 columns x 75 rows of spacing 0.2 in W=1, L=15
    with pytest.raises(InputError, match="sites"):
        _make('particles.init="lattice"', "particles.count=376")


def test_same_seed_same_data_file_other_seed_differs():
    spec, a, geom = _make("particles.seed=3")
    _, b, _ = _make("particles.seed=3")
    _, c, _ = _make("particles.seed=4")
    assert (
        build_deck(ScenarioModel.from_spec(spec), a).data_text
        == build_deck(ScenarioModel.from_spec(spec), b).data_text
    )
    assert (
        build_deck(ScenarioModel.from_spec(spec), a).data_text
        != build_deck(ScenarioModel.from_spec(spec), c).data_text
    )


def test_radii_truncated_positive_and_gaussian():
    rng = np.random.default_rng(0)
    r = packing.draw_radii(rng, 200_000, 0.1, 0.02)
    lo, hi = scenario.radius_bounds(0.1, 0.02)
    assert r.min() >= lo > 0 and r.max() <= hi
    # truncation at 3 sd removes 0.27 % of the mass: mean unchanged, sd 1.3 % smaller
    assert abs(r.mean() - 0.1) < 3 * 0.02 / np.sqrt(len(r))
    assert r.std() == pytest.approx(0.02 * 0.9866, rel=0.01)
    wide = packing.draw_radii(rng, 10_000, 0.1, 0.05)
    assert wide.min() >= 0.2 * 0.1


def test_initial_velocities_seeded_without_drift():
    spec, pk, geom = _make()
    assert np.allclose(pk.v.mean(axis=0), 0.0, atol=1e-12)
    assert pk.v.std() == pytest.approx(10.0, rel=0.1)


def _csv(path, rows):
    path.write_text("x,y,vx,vy,radius\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return path


def test_file_packing_round_trip(tmp_path):
    f = _csv(tmp_path / "p.csv", [(0.5, 1.0, 1.0, -2.0, 0.1), (0.5, 3.0, 0.0, 0.0, 0.12)])
    spec, pk, geom = _make('particles.init="file"', f'particles.init_file="{f}"')
    assert pk.count == 2
    assert np.allclose(pk.v, [[1.0, -2.0], [0.0, 0.0]])
    assert np.allclose(pk.radius, [0.1, 0.12])


@pytest.mark.parametrize(
    "rows, needle",
    [
        ([(0.5, 1.0, 0, 0, 0.1), (0.55, 1.05, 0, 0, 0.1)], "overlap"),
        ([(0.05, 1.0, 0, 0, 0.1)], "outside"),
        ([(0.5, 16.0, 0, 0, 0.1)], "outside"),
        ([(0.5, 1.0, 0, 0, -0.1)], "radius"),
    ],
)
def test_file_packing_errors(tmp_path, rows, needle):
    f = _csv(tmp_path / "p.csv", rows)
    with pytest.raises(InputError, match=needle):
        _make('particles.init="file"', f'particles.init_file="{f}"')


def test_file_packing_bad_columns(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="x,y,vx,vy,radius"):
        _make('particles.init="file"', f'particles.init_file="{f}"')


@pytest.mark.parametrize("periodic", [True, False])
def test_close_pairs_equals_brute_force(periodic):
    rng = np.random.default_rng(5)
    x = np.column_stack([rng.uniform(0, 1, 400), rng.uniform(0, 15, 400)])
    d = x[:, None, :] - x[None, :, :]
    if periodic:
        d[..., 1] -= 15 * np.round(d[..., 1] / 15)
    i, j = np.nonzero(np.triu((d**2).sum(-1) < 0.3**2, k=1))
    expected = {(a, b) for a, b in zip(i, j, strict=True)}
    got = {tuple(p) for p in packing.close_pairs(x, 0.3, 15.0, periodic)}
    assert got == expected


def test_overlapping_pairs_equals_brute_force():
    rng = np.random.default_rng(9)
    geom = Tube(5.0, 1.0)
    x = np.column_stack([rng.uniform(0, 1, 300), rng.uniform(0, 5, 300)])
    r = rng.uniform(0.02, 0.06, 300)
    d = x[:, None, :] - x[None, :, :]
    d[..., 1] -= 5.0 * np.round(d[..., 1] / 5.0)
    hit = np.triu((d**2).sum(-1) < (r[:, None] + r[None, :]) ** 2, k=1)
    expected = {(a, b) for a, b in zip(*np.nonzero(hit), strict=True)}
    assert expected  # the random packing does overlap
    assert {tuple(p) for p in packing.overlapping_pairs(x, r, geom)} == expected
