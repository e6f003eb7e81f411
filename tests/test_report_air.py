"""The air section's statistics (granwaves.report.air) on synthetic runs of known truth:
the line's slope error covers the true slope as often as it says, the paired test finds a
known difference between conditions and not a null one at its stated rate."""

from __future__ import annotations

import numpy as np

from granwaves.report.air import _line, _paired, _wave_presence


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


def test_waves_vanishing_in_vacuum_is_decided_by_the_runs():
    """Fisher's exact test between vacuum and each air condition at the same N (runs at
    another N do not dilute it): six runs each way tell all-or-nothing apart, two do not,
    and equal counts never differ."""

    def rows(vacuum: int, sealed: int, n: int) -> list[dict]:
        def run(condition: str, big: int, waves: bool) -> dict:
            return {
                "condition": condition,
                "N": big,
                "regime": "steady waves" if waves else "free fall",
            }

        out = [run("vacuum", 760, i < vacuum) for i in range(n)]
        out += [run("air, sealed", 576, False) for _ in range(n)]  # another N: not counted
        return out + [run("air, sealed", 760, i < sealed) for i in range(n)]

    assert "air, sealed 6/6 (Fisher p = 0.0022: differs)" in _wave_presence(rows(0, 6, 6), "p")
    assert "no significant difference" in _wave_presence(rows(0, 2, 2), "air_pipes")
    assert "no significant difference" in _wave_presence(rows(3, 3, 3), "air_tubes")
