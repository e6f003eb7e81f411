"""Wave speeds on synthetic fields with known answers (granwaves.analysis.waves).

The synthetic tube is the paper's (15 bins of 1 cm, 1000 samples 5e-3 s apart,
background 15 per bin, Poisson counts). A bump of amplitude 10 and width 1.5 cm gives
block errors of ~0.1-0.3 cm/s, so the tolerances below are "within 4 error bars of the
truth" (a 4-sigma band of the block statistics, t with 7 degrees of freedom: one case
in 200 outside) and "the error bar itself below 1 cm/s" (so 4 error bars is tight).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from granwaves.analysis.synthetic import Bump, synthetic_fields
from granwaves.analysis.wavecore import WaveOptions, density_fluctuations
from granwaves.analysis.waves import measure_waves
from granwaves.analysis.xcorr import correlation_map
from granwaves.errors import InputError
from granwaves.stats import block_bounds

METHODS = ("xcorr", "fourier")


def _waves(fields):
    return measure_waves(fields).as_dict()


def _closest(result: dict, truth: float) -> dict:
    def distance(w: dict) -> float:
        return abs((w["xcorr"] or w["fourier"])["full_record_speed"] - truth)

    return min(result["waves"], key=distance)


def _check(wave: dict, truth: float, method: str, max_err: float = 1.0) -> None:
    d = wave[method]
    assert d is not None, f"{method} did not find the wave at {truth}"
    assert d["speed"] is not None and d["stderr"] is not None, d
    assert d["stderr"] < max_err, f"{method}: error bar {d['stderr']} too large"
    assert abs(d["speed"] - truth) <= 4 * d["stderr"], (
        f"{method}: {d['speed']:.3f} +- {d['stderr']:.3f}, truth {truth}"
    )


# speeds: sub-bin (0.0025 and 0.025 bins per sample), the paper's -41 and 113 cm/s,
# and 0.95 bins per sample, just under the aliasing guard
@pytest.mark.parametrize("speed", [0.5, 5.0, -41.0, 113.0, -190.0])
def test_single_wave_both_methods(speed):
    res = _waves(synthetic_fields([Bump(speed, 10.0, 1.5, 4.0)], seed=7))
    assert res["status"] == "ok"
    wave = res["waves"][0]
    for m in METHODS:
        _check(wave, speed, m)
    assert res["speed"] == wave["speed"] and res["method"] == "xcorr"
    assert res["direction"] == ("up" if speed > 0 else "down")
    assert wave["agree"] is True
    assert not res["aliased"]


def test_correlation_map_is_exact_for_a_pure_shift():
    # a profile moved by exactly 0.25 bin per sample: the ridge is at s = 0.25 tau
    rng = np.random.default_rng(0)
    profile = rng.normal(size=16)
    k = np.fft.rfftfreq(16) * 2 * np.pi
    frames = [
        np.fft.irfft(np.fft.rfft(profile) * np.exp(-1j * k * 0.25 * t), n=16) for t in range(64)
    ]
    x = np.array(frames)
    cmap = correlation_map(x - x.mean(axis=1, keepdims=True), True, 8, 16)
    for tau in (0, 4, 8):
        assert cmap.shifts[np.argmax(cmap.rho[tau])] == pytest.approx(0.25 * tau)


@pytest.mark.parametrize("speed", [-41.0, 113.0])
def test_error_bars_cover_the_truth_at_the_expected_rate(speed):
    """Over 24 seeds: |z| <= 2 in at least 75 % (t_7 expects 91 %), |z| <= 1 in at most
    95 % (expects 65 %: the error bars are not inflated), mean z within +-0.7."""
    z = {m: [] for m in METHODS}
    for seed in range(24):
        rng = np.random.default_rng(1000 + seed)
        f = synthetic_fields([Bump(speed, 10.0, 1.5, rng.uniform(0, 15))], seed=seed)
        w = _waves(f)["waves"][0]
        for m in METHODS:
            z[m].append((w[m]["speed"] - speed) / w[m]["stderr"])
    for m in METHODS:
        zz = np.array(z[m])
        assert np.mean(np.abs(zz) <= 2) >= 0.75, (m, zz)
        assert np.mean(np.abs(zz) <= 1) <= 0.95, (m, zz)
        assert abs(zz.mean()) < 0.7, (m, zz.mean())


def test_two_waves_in_opposite_directions():
    """The paper's hopper: an upward (113) and a downward (-49) wave at once."""
    f = synthetic_fields([Bump(113.0, 8.0, 1.5, 3.0), Bump(-49.0, 8.0, 1.5, 10.0)], seed=3)
    res = _waves(f)
    assert len(res["waves"]) == 2
    assert {w["direction"] for w in res["waves"]} == {"up", "down"}
    for truth in (113.0, -49.0):
        w = _closest(res, truth)
        for m in METHODS:
            _check(w, truth, m)
        assert w["agree"] is True


def test_two_close_waves_same_result_over_seeds():
    """+20 and -20 cm/s (0.2 bins per sample apart): both found in every seed, no bias.

    Block errors are ~0.14-0.18 cm/s, so the mean error of 6 seeds has a standard error
    of ~0.07 cm/s; 0.25 cm/s is 3.5 of those.
    """
    errs = {(m, c): [] for m in METHODS for c in (20.0, -20.0)}
    for seed in range(6):
        rng = np.random.default_rng(seed)
        bumps = [
            Bump(20.0, 8.0, 1.5, rng.uniform(0, 15)),
            Bump(-20.0, 8.0, 1.5, rng.uniform(0, 15)),
        ]
        res = _waves(synthetic_fields(bumps, seed=seed))
        assert len(res["waves"]) == 2
        for c in (20.0, -20.0):
            w = _closest(res, c)
            for m in METHODS:
                assert w[m]["stderr"] < 0.5
                errs[(m, c)].append(w[m]["speed"] - c)
    for key, e in errs.items():
        assert abs(np.mean(e)) < 0.25, (key, e)


def test_splitting_and_merging_feature():
    """A bump that splits into two halves 5 cm apart and merges again; its centroid, the
    known answer, moves at 20 cm/s throughout. No spurious wave is reported."""
    bump = Bump(20.0, 10.0, 1.5, 3.0, split_time=1.0, merge_time=3.0, split_distance=5.0)
    res = _waves(synthetic_fields([bump], seed=2))
    wave = res["waves"][0]
    for m in METHODS:
        _check(wave, 20.0, m)
    for w in res["waves"]:
        d = w["xcorr"] or w["fourier"]
        assert abs(d["full_record_speed"] - 20.0) < 10.0 or d["strength"] < 0.05


def test_growing_wave_and_weak_wave():
    weak = _waves(synthetic_fields([Bump(30.0, 3.0, 1.5, 3.0)], seed=3))
    for m in METHODS:
        _check(weak["waves"][0], 30.0, m, max_err=2.0)
    grow = _waves(synthetic_fields([Bump(-49.0, 2.0, 1.5, 3.0, growth_rate=0.5)], seed=4))
    for m in METHODS:
        _check(grow["waves"][0], -49.0, m)


@pytest.mark.parametrize("speed", [500.0, -300.0, 1600.0])
def test_too_fast_wave_is_flagged_not_measured(speed):
    """2.5, 1.5 and 8 bins per sample (8 looks like -7 in a 15-bin tube): aliased."""
    res = _waves(synthetic_fields([Bump(speed, 10.0, 1.5, 3.0)], seed=5))
    assert res["status"] == "aliased"
    assert res["aliased"] is True
    assert res["speed"] is None and res["stderr"] is None
    w = res["waves"][0]
    for m in METHODS:
        d = w[m]
        assert d["aliased"] and d["speed"] is None and d["bins_per_sample"] > 1.0
        assert "aliased" in d["note"]


def test_noise_only_has_no_wave():
    res = _waves(synthetic_fields([], seed=11))
    assert res["status"] == "no significant wave"
    assert res["speed"] is None and res["waves"] == []


def test_constant_density_has_no_wave():
    f = synthetic_fields([], poisson=False, seed=0)
    res = _waves(f)
    assert res["status"] == "no significant wave"


@pytest.mark.parametrize("speed,length,period", [(30.0, 15, 20.0), (-60.0, 30, 40.0)])
def test_open_tube(speed, length, period):
    """Open boundary: bumps enter and leave (a train of spacing ``period``)."""
    f = synthetic_fields(
        [Bump(speed, 10.0, 1.5, 3.0)],
        nb=length,
        length=float(length),
        periodic=False,
        period=period,
        seed=3,
    )
    res = _waves(f)
    _check(res["waves"][0], speed, "xcorr")
    d = res["waves"][0]["fourier"]
    # the phase-gradient method of open tubes: right sign and within 15 %
    assert d is not None and abs(d["speed"] - speed) < 0.15 * abs(speed)


def test_hopper_like_bins_of_unequal_area():
    """Bin areas growing upward (a hopper): density = count / area, profile removed."""
    f = synthetic_fields([Bump(-40.0, 10.0, 1.5, 3.0)], seed=9)
    from dataclasses import replace

    area = np.linspace(0.8, 1.6, f.nb)
    f = replace(f, area=area, count=np.rint(f.count * area).astype(float))
    res = _waves(f)
    assert res["sampling"]["detrend"].startswith("bin mean")
    for m in METHODS:
        _check(res["waves"][0], -40.0, m)


def test_too_short_record_is_an_input_error():
    f = synthetic_fields([Bump(10.0, 10.0, 1.5, 3.0)], nt=100, seed=0)
    with pytest.raises(InputError, match="not enough data"):
        measure_waves(f)


def test_fluctuations_and_blocks():
    f = synthetic_fields([Bump(10.0, 10.0, 1.5, 3.0)], seed=0)
    x, how = density_fluctuations(f)
    assert how == "spatial mean"
    assert np.allclose(x.mean(axis=1), 0.0)
    bounds = block_bounds(1000, 32, 8)  # (samples, min length, max blocks)
    assert len(bounds) == 8 and bounds[0] == (0, 125) and bounds[-1][1] == 1000
    assert block_bounds(100, 32, 8) == [(0, 33), (33, 66), (66, 99)]


def test_options_change_the_guard():
    """A looser guard measures the 1.5 bins/sample wave (both methods resolve it)."""
    f = synthetic_fields([Bump(-300.0, 10.0, 1.2, 3.0)], seed=5)
    res = measure_waves(f, WaveOptions(max_bins_per_sample=2.0)).as_dict()
    assert res["status"] == "ok"
    assert math.isclose(res["speed"], -300.0, abs_tol=4 * res["stderr"])
