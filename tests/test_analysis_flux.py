"""The flux-density curve on synthetic fields with a known j(n) (granwaves.analysis.flux).

Kinetic synthetic fields have vy = j(n)/n at the realised density with
j(n) = -123 n (1 - n / 30): the slope dj/dn is -41, 0, +41 cm/s at n = 10, 15, 20.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from granwaves.analysis.flux import (
    FluxOptions,
    flux_density_curve,
    flux_samples,
    running_mean,
    steady_mask,
)
from granwaves.analysis.synthetic import Bump, parabolic_flux, synthetic_fields, without_forces
from granwaves.errors import InputError
from granwaves.fields import Fields

FLUX = parabolic_flux()


def _kinetic(seed: int, background: float = 15.0, **kw) -> Fields:
    return synthetic_fields(
        [Bump(float(FLUX.slope(background)), 10.0, 1.5, 3.0)],
        flux=FLUX,
        background=background,
        seed=seed,
        **kw,
    )


def _curve(*fields: Fields, **opts):
    o = FluxOptions(**opts)
    return flux_density_curve([flux_samples(f, o) for f in fields], o)


@pytest.mark.parametrize("n0", [10.0, 15.0, 20.0])
def test_slope_of_known_curve(n0):
    curve = _curve(_kinetic(1))
    slope, err = curve.slope_at(n0)
    truth = float(FLUX.slope(n0))
    assert err < 1.0
    assert abs(slope - truth) <= 4 * err, (slope, err, truth)
    assert curve.fit.degree in (2, 3)  # AICc finds the parabola (a cubic term may pass)
    assert curve.filter_applied
    s2, e2 = curve.slopes_by_degree(n0)[2]  # the model check, at the true degree
    assert abs(s2 - truth) <= 4 * e2 and e2 < 1.0


def test_curve_values_and_error_bars_cover():
    """Group means against j(n): chi2/dof near 1 (errors neither too small nor too big)."""
    curve = _curve(_kinetic(2))
    z = (curve.j - FLUX(curve.n)) / curve.err
    assert 0.5 < np.mean(z**2) < 2.0, np.mean(z**2)


def test_slope_error_covers_over_seeds():
    """24 seeds: the slope at n = 15 within 2 errors in >= 75 %, within 1 in <= 95 %."""
    z = []
    for seed in range(24):
        s, e = _curve(_kinetic(100 + seed), n_boot=200).slope_at(15.0)
        z.append((s - float(FLUX.slope(15.0))) / e)
    z = np.array(z)
    assert np.mean(np.abs(z) <= 2) >= 0.75, z
    assert np.mean(np.abs(z) <= 1) <= 0.95, z


def test_steady_state_filter_removes_biased_bins():
    """30 % of samples in unsteady episodes (wall force < 0) carry a -40 cm/s bias:
    with the filter the slope is right; without it (r = inf) it is off by ~-12 cm/s."""
    f = _kinetic(3, unsteady_fraction=0.3, unsteady_bias=-40.0)
    on = _curve(f)
    s, e = on.slope_at(15.0)
    assert abs(s) <= 4 * e and e < 1.0
    assert 0.6 < on.kept_fraction[0] < 0.8
    off = _curve(f, r=math.inf)
    s2, e2 = off.slope_at(15.0)
    assert s2 < -5 * e2 and not off.filter_applied


def test_bare_fields_say_the_filter_was_not_applied():
    curve = _curve(without_forces(_kinetic(4)))
    assert not curve.filter_applied
    assert any("not applied" in n for n in curve.notes)


def test_pooling_runs_of_different_density():
    """Two runs (backgrounds 11 and 19) pooled: one curve, right slope at both means."""
    a, b = _kinetic(5, background=11.0), _kinetic(6, background=19.0)
    curve = _curve(a, b)
    assert len(curve.per_run) == 2
    for f in (a, b):
        n0 = f.mean_density()
        s, e = curve.slope_at(n0)
        assert abs(s - float(FLUX.slope(n0))) <= 4 * e and e < 1.0


def test_steady_mask_threshold_and_window():
    """A bin with no wall contact has total force m g: on the threshold at r = 1, so it is
    not steady sample by sample; averaged over a window with contacts it is."""
    nt, nb = 12, 2
    mass = np.ones((nt, nb))
    wall = np.zeros((nt, nb))
    wall[::3, :] = 3.0  # impulsive contacts every third sample: mean wall force = m g
    f = Fields(
        time=np.arange(nt) * 1.0,
        edges=np.array([0.0, 1.0, 2.0]),
        count=np.full((nt, nb), 5.0),
        vy=np.zeros((nt, nb)),
        area=np.ones(nb),
        length=2.0,
        periodic=True,
        wall_fy=wall,
        mass=mass,
        gravity=1.0,
    )
    m1 = steady_mask(f, 1.0, window=1)
    assert not m1[1].any() and not m1[0].any()  # |0 - 1| = 1 and |3 - 1| = 2: not < 1
    m3 = steady_mask(f, 1.0, window=3)
    assert m3[3:9].all()
    assert steady_mask(f, 3.0, window=1)[0].all()


def test_running_mean():
    a = np.arange(10.0)[:, None]
    r = running_mean(a, 3)
    assert r[0, 0] == pytest.approx(0.5) and r[5, 0] == pytest.approx(5.0)
    assert r[-1, 0] == pytest.approx(8.5)


def test_no_steady_bins_is_an_input_error():
    f = _kinetic(7)
    from dataclasses import replace

    f = replace(f, wall_fy=-f.mass * f.gravity)  # wall pushes down: nothing steady
    with pytest.raises(InputError, match="steady-state filter"):
        _curve(f)
