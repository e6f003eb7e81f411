"""The air section's statistics (granwaves.report.air) on synthetic runs of known truth:
the line's slope error covers the true slope as often as it says, the paired test finds a
known difference between conditions and not a null one at its stated rate."""

from __future__ import annotations

import numpy as np

from granwaves.report.air import _line, _paired


def _rows(rng, slope: float, shift: float, noise: float) -> list[dict]:
    rows = []
    for n, j in ((150, 300.0), (225, 450.0), (337, 600.0)):
        for seed in (1, 2, 3):
            base = 5.0 + slope * j + rng.normal(0.0, noise)
            for c, d in (("vacuum", 0.0), ("air, open", shift)):
                rows.append(
                    {"condition": c, "N": n, "seed": seed, "j": j + rng.normal(0, 5),
                     "up": base + d + rng.normal(0.0, 0.5), "v": -j / 10}
                )  # fmt: skip
    return rows


def test_the_lines_slope_error_covers_the_truth():
    rng = np.random.default_rng(11)
    hits, trials = 0, 400
    for _ in range(trials):
        fit = _line(_rows(rng, 0.02, 0.0, 2.0), "vacuum")
        hits += abs(fit["slope"] - 0.02) < fit["slope_err"]
    assert 0.60 < hits / trials < 0.76  # 68 % (a t with 7 dof: 65 %)


def test_the_paired_test_finds_a_known_shift_and_not_a_null_one():
    rng = np.random.default_rng(12)
    found = [_paired(_rows(rng, 0.02, -2.0, 2.0), "air, open", "vacuum", "up") for _ in range(50)]
    assert all(n == 9 for n, *_ in found)
    assert np.mean([p < 0.05 for *_, p in found]) > 0.9
    assert abs(np.mean([d for _, d, _, _ in found]) + 2.0) < 0.2
    null = [_paired(_rows(rng, 0.02, 0.0, 2.0), "air, open", "vacuum", "up")[3] for _ in range(400)]
    assert 0.01 < np.mean(np.array(null) < 0.05) < 0.10
