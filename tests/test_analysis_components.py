"""Up- and down-going components (granwaves.analysis.components) on fields of known truth.

* The fan filter is exact: the two components and the modes of no direction add up to
  the density, and a field moving one way has (to counting noise) nothing in the other.
* Two crossing patterns (a dense band climbing, a fainter texture falling, the N = 337
  tube's picture): tracking the summed density misses the climbing band's speed, each
  component's tracking covers both truths at the rate its error bars state.
* The physical waves of such runs are two, each with its tracking speed; a pattern with
  no trackable region is a spectral pattern, not a wave.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granwaves.analysis.components import directional_component, track_components
from granwaves.analysis.fieldsio import Run
from granwaves.analysis.pipeline import analyze_runs
from granwaves.analysis.synthetic import Bump, synthetic_fields
from granwaves.analysis.tracking import populations, track_regions


def crossing(up: float, down: float, seed: int, nt: int = 400):
    """A dense band at ``up`` cm/s and three fainter, narrower bumps at ``down``."""
    rng = np.random.default_rng(seed)
    bumps = [Bump(speed=up, amplitude=rng.uniform(8, 14), width=1.5, position=rng.uniform(0, 15))]
    bumps += [
        Bump(speed=down, amplitude=rng.uniform(4, 7), width=0.7, position=p)
        for p in rng.uniform(0, 15, 3)
    ]
    return synthetic_fields(bumps, nt=nt, seed=seed)


def test_components_add_up_to_the_density_and_separate_directions():
    f = synthetic_fields([Bump(speed=40.0, amplitude=10.0)], nt=400, poisson=False)
    up, down = (directional_component(f, d).density for d in ("up", "down"))
    n, nbar = f.density, f.density.mean()
    spec = np.fft.fft2(n - nbar)
    spec[1:, 1:] = 0.0  # keep the modes of no direction (omega = 0 or k = 0)
    still = np.real(np.fft.ifft2(spec))
    assert np.allclose(up + down - 2 * nbar + still, n - nbar, atol=1e-9)
    # a rigid bump moving up: the down-going part is the bump's windowing leakage only
    assert np.var(down) < 0.02 * np.var(up), (np.var(down), np.var(up))
    shares = {d: c.power_share for d, c in track_components(f).items()}
    assert shares["down"] < 0.02 < 0.9 < shares["up"] <= 1.0, shares


def test_crossing_patterns_are_each_tracked_in_their_component():
    """30 realisations, speeds drawn at random (up 10 ... 60, down -40 ... -5 cm/s)."""
    rng = np.random.default_rng(1)
    z = {"summed": [], "up": [], "down": []}
    missed = {"up": 0, "down": 0}
    for i in range(30):
        cu, cd = rng.uniform(10, 60), rng.uniform(-40, -5)
        f = crossing(cu, cd, seed=i)
        summed = [p for p in populations(track_regions(f)) if p.speed > 0]
        if summed:
            z["summed"].append(abs(summed[0].speed - cu) / summed[0].speed_err)
        for d, truth in (("up", cu), ("down", cd)):
            pops = populations(track_components(f)[d].tracking)
            if not pops:
                missed[d] += 1
                continue
            z[d].append(abs(pops[0].speed - truth) / pops[0].speed_err)
    assert missed["up"] == 0 and missed["down"] <= 3, missed  # the falling texture is faint
    cover = {k: (np.mean(np.array(v) < 1), np.mean(np.array(v) < 2)) for k, v in z.items()}
    print("coverage within 1 and 2 errors:", cover)
    for d in ("up", "down"):
        assert 0.55 <= cover[d][0] <= 0.9 and cover[d][1] >= 0.85, (d, cover[d])
    assert cover["summed"][1] < 0.5, "the summed density's tracks should be pulled off"


def _analysis(fields_list):
    return analyze_runs(
        [Run(Path(f"r{i}"), f, None, None, "fields.npz") for i, f in enumerate(fields_list)]
    )


def test_two_crossing_patterns_are_two_tracked_waves():
    a = _analysis([crossing(30.0, -15.0, seed=s, nt=1000) for s in (1, 2, 3)])
    found = {w.direction: w for w in a.waves if w.n_runs == 3}
    assert set(found) == {"up", "down"}, [w.to_json() for w in a.waves]
    for d, truth in (("up", 30.0), ("down", -15.0)):
        tr = found[d].methods["tracking"]
        assert abs(tr.mean - truth) < 3 * tr.err + 0.5, (d, tr)
    for w in a.waves:
        assert "tracking" in w.methods  # DESIGN.md: every wave has a tracking method


def test_a_pattern_without_regions_is_a_spectral_pattern_not_a_wave():
    """A faint sinusoid at -25 cm/s (amplitude 1.5 over a density of 200, white noise 8):
    a clear omega(k) peak, but no region of its own stands above the Otsu split (at
    amplitude 3 it is tracked: a wave). It is reported as a spectral pattern, and not
    among the waves."""
    rng = np.random.default_rng(3)
    runs = []
    for s in range(3):
        f = synthetic_fields([], nt=1000, seed=s, background=200.0)
        t, y = f.time[:, None], f.centers[None, :]
        n = 200.0 + 1.5 * np.cos(2 * np.pi * (y + 25.0 * t) / 15.0 + rng.uniform(0, 6))
        n = n + 8.0 * rng.standard_normal(n.shape)  # white noise, uncorrelated in time
        runs.append(type(f)(**{**f.__dict__, "count": n * f.area[None, :]}))
    a = _analysis(runs)
    assert not [w for w in a.waves if w.n_runs == 3], [w.to_json() for w in a.waves]
    (pat,) = [w for w in a.spectral_patterns if w.n_runs == 3]
    assert pat.to_json()["speed_method"] == "fourier" and pat.evidence != "tracks"
    assert abs(pat.speed.mean + 25.0) < 5.0, pat.speed


def test_a_static_column_has_no_moving_component():
    """A column at rest (a density profile constant in time): both components are flat
    to round-off, nothing is tracked in them, and the analysis goes through."""
    f = synthetic_fields([], nt=400, poisson=False)
    profile = 15.0 + 5.0 * np.sin(2 * np.pi * f.centers / 15.0)
    f = type(f)(**{**f.__dict__, "count": np.tile(profile * f.area, (f.nt, 1))})
    for c in track_components(f).values():
        assert c.power_share < 1e-12 and not c.tracking.tracks
    a = _analysis([f])
    assert not a.waves
