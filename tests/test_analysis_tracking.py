"""Dense-region tracking (granwaves.analysis.tracking) on synthetic fields of known truth.

The synthetic tube is the paper's (15 bins of 1 cm, samples 5e-3 s apart, background
15 per bin, Poisson counts). The speeds of tracked bumps must be right *within their own
error bars at the right rate* (coverage), a track must cross the periodic seam as one,
splits and merges of a noise-free splitting bump must be counted exactly, the holes of a
dense flow must be tracked as dilute regions, and the tracks must be drawn.
"""

from __future__ import annotations

import numpy as np

from granwaves.analysis.synthetic import Bump, synthetic_fields
from granwaves.analysis.tracking import (
    label_regions,
    populations,
    track_regions,
)


def test_speeds_cover_the_truth_at_the_stated_rate():
    """60 bumps of random speed (-120 ... 120 cm/s) and contrast: the heaviest
    population's speed is within 1 error bar of the truth in 55-90 % of them and within
    2 in >= 90 % (Gaussian: 68 %, 95 %), and the error bars are not inflated
    (median |z| > 0.3)."""
    rng = np.random.default_rng(5)
    z = []
    for i in range(60):
        c = rng.uniform(-120, 120)
        bump = Bump(speed=c, amplitude=rng.uniform(8, 14), width=1.5, position=rng.uniform(0, 15))
        pops = populations(track_regions(synthetic_fields([bump], nt=400, seed=i)))
        assert pops, f"no population for a bump at {c:.1f} cm/s"
        z.append(abs(pops[0].speed - c) / pops[0].speed_err)
    z = np.array(z)
    print(f"coverage: {np.mean(z < 1):.2f} within 1 sigma, {np.mean(z < 2):.2f} within 2")
    assert 0.55 <= np.mean(z < 1) <= 0.9
    assert np.mean(z < 2) >= 0.9
    assert np.median(z) > 0.3


def test_a_track_crosses_the_periodic_seam_as_one():
    f = synthetic_fields([Bump(speed=40.0, amplitude=10.0, position=13.0)], nt=400, poisson=False)
    tr = track_regions(f)
    assert tr.events == {"births": 0, "deaths": 0, "splits": 0, "merges": 0}
    (track,) = tr.tracks
    assert track.samples == 400 and track.born == "start" and track.ended == "end"
    assert abs(track.speed - 40.0) < 0.05
    y = track.path[:, 1]
    assert np.all(np.diff(y) > 0) and y[-1] - y[0] > 2 * f.length  # unwrapped: 2+ laps


def test_seam_labels_join_and_open_tubes_do_not():
    mask = np.array([[1, 0, 0, 1, 1], [0, 1, 1, 0, 0]], dtype=bool)
    lab, n = label_regions(mask, periodic=True)
    assert n == 2 and lab[0, 0] == lab[0, 4] == lab[0, 3]
    lab, n = label_regions(mask, periodic=False)
    assert n == 3 and lab[0, 0] != lab[0, 4]


def test_split_and_merge_are_counted():
    """A bump that splits in two at 0.5 s and merges again at 1.2 s (noise-free): one
    split, one merge, two daughter tracks that move with the parent."""
    bump = Bump(speed=30.0, amplitude=16.0, width=1.0, split_time=0.5, merge_time=1.2,
                split_distance=6.0, ramp=0.2)  # fmt: skip
    tr = track_regions(synthetic_fields([bump], nt=400, poisson=False))
    assert tr.events == {"births": 0, "deaths": 0, "splits": 1, "merges": 1}
    born = sorted(t.born for t in tr.tracks)
    assert born == ["merge", "split", "split", "start"]
    for t in tr.tracks:
        assert abs(t.speed - 30.0) < 0.5


def test_splits_and_merges_with_noise():
    """The same with Poisson counts (halves of peak 15 over 15, three seeds): the split
    and the merge are still seen and the population moves at the bump's speed."""
    bump = Bump(speed=30.0, amplitude=30.0, width=1.0, split_time=0.5, merge_time=1.2,
                split_distance=6.0, ramp=0.2)  # fmt: skip
    for seed in (1, 2, 3):
        tr = track_regions(synthetic_fields([bump], nt=400, seed=seed))
        assert tr.events["splits"] >= 1 and tr.events["merges"] >= 1, tr.events
        pop = populations(tr)[0]
        assert abs(pop.speed - 30.0) < 3 * pop.speed_err + 0.3


def test_holes_of_a_dense_flow_are_tracked_as_dilute_regions():
    f = synthetic_fields([Bump(speed=-50.0, amplitude=-12.0)], nt=400, background=22, seed=3)
    (pop,) = populations(track_regions(f))
    assert {t.kind for t in pop.tracks} == {"dilute"}
    assert abs(pop.speed + 50.0) < 3 * pop.speed_err + 0.3
    t = pop.tracks[0]
    assert t.n_in < 22 < min(t.n_below, t.n_above) + 3  # the inside of a hole is dilute


def test_tracks_are_drawn(tmp_path):
    from granwaves.analysis.tracking_plot import plot_tracks

    f = synthetic_fields([Bump(speed=40.0, amplitude=10.0)], nt=400, seed=1)
    png = plot_tracks(f, track_regions(f), tmp_path / "tracks.png", title="synthetic")
    assert png.stat().st_size > 5000
