"""granwaves calibrate: bad input (exit 2 naming it), observables from run directories,
and the chi2 / best-region machinery on synthetic numbers of known truth (coverage)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import granwaves

from granwaves.calibrate.chi2 import best_region, delta_chi2, parameter_interval
from granwaves.calibrate.observables import (
    evaluate_point_from_files,
    mean_and_error,
    observe,
    t_scale,
)
from granwaves.calibrate.targets import parse_target
from granwaves.calibrate.workflow import quick_points
from granwaves.sweep.plan import load_plan

TARGET = """
[[target]]
name = "flow150"
observable = "mean_vy"
value = -45.0
error = 3.0
point = {{ "particles.count" = {count} }}
"""


def _sweep(tmp_path: Path, tube: Path, grid: str, name: str = "sweep.toml") -> Path:
    path = tmp_path / name
    path.write_text(
        f'base = "{tube}"\nreplicas = 2\n[set]\n"run.steps" = 2000\n"run.dump" = false\n'
        f"[grid]\n{grid}\n"
    )
    return path


def _calibrate(tmp_path, targets_text: str, *sweeps, extra=()):
    targets = tmp_path / "targets.toml"
    targets.write_text(targets_text)
    return granwaves("calibrate", targets, *sweeps, "-o", tmp_path / "out", "-j", "1", *extra)


GRID = '"particles.count" = [150, 225]\n"particles.density" = [1.0, 2.0]'


def test_target_whose_point_is_not_in_the_sweep_is_exit_2(tmp_path, tube_spec_file):
    sweep = _sweep(tmp_path, tube_spec_file, GRID)
    proc = _calibrate(tmp_path, TARGET.format(count=999), sweep)
    assert proc.returncode == 2, proc.stderr
    assert "flow150" in proc.stderr and "particles.count = 999" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out" / "sweeps").exists()  # nothing ran


def test_skip_missing_drops_and_names_the_target(tmp_path, tube_spec_file):
    sweep = _sweep(tmp_path, tube_spec_file, GRID)
    text = TARGET.format(count=999) + TARGET.format(count=150).replace("flow150", "ok150")
    proc = _calibrate(tmp_path, text, sweep, extra=("--skip-missing", "--collect"))
    assert "skipped target flow150" in proc.stderr
    assert json.loads((tmp_path / "out" / "best.json").read_text())["skipped_targets"] == [
        "flow150"
    ]


@pytest.mark.parametrize(
    ("replace", "needle"),
    [
        ('observable = "mean_vy"', "unknown observable 'wave_height'"),
        ("error = 3.0", "'error' is missing"),
        ("value = -45.0", "'value' is missing"),
    ],
)
def test_bad_target_is_exit_2_naming_it(tmp_path, tube_spec_file, replace, needle):
    sweep = _sweep(tmp_path, tube_spec_file, GRID)
    new = 'observable = "wave_height"' if "observable" in replace else ""
    proc = _calibrate(tmp_path, TARGET.format(count=150).replace(replace, new), sweep)
    assert proc.returncode == 2
    assert needle in proc.stderr and "flow150" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_zero_error_unknown_point_key_and_direction_are_refused():
    base = {"name": "t", "observable": "wave_speed", "value": 1.0, "error": 1.0}
    from granwaves.errors import InputError

    with pytest.raises(InputError, match="'error' must be positive"):
        parse_target({**base, "error": 0.0, "point": {"particles.count": 1}}, "f")
    with pytest.raises(InputError, match="'particles.colour' is not a scenario key"):
        parse_target({**base, "point": {"particles.colour": 1}}, "f")
    with pytest.raises(InputError, match="'direction' must be 'up' or 'down'"):
        parse_target({**base, "direction": "left", "point": {"particles.count": 1}}, "f")
    t = parse_target({**base, "value": -3.0, "point": {"particles": {"count": 150}}}, "f")
    assert t.direction == "down" and t.point == {"particles.count": 150}


def test_sweep_without_the_swept_parameter_is_exit_2(tmp_path, tube_spec_file):
    sweep = _sweep(tmp_path, tube_spec_file, GRID)
    proc = _calibrate(
        tmp_path, TARGET.format(count=150), sweep, extra=("--parameter", "run.gravity")
    )
    assert proc.returncode == 2
    assert "does not sweep the parameter 'run.gravity'" in proc.stderr
    assert str(sweep) in proc.stderr
    # two sweeps, the second without the parameter the first varies
    other = _sweep(tmp_path, tube_spec_file, '"particles.count" = [280]', "other.toml")
    proc = _calibrate(tmp_path, TARGET.format(count=150), sweep, other)
    assert proc.returncode == 2
    assert "other.toml" in proc.stderr and "'particles.density'" in proc.stderr


def test_ambiguous_target_names_the_key_to_add(tmp_path, tube_spec_file):
    sweep = _sweep(tmp_path, tube_spec_file, GRID + '\n"particles.init_velocity_sd" = [1.0, 10.0]')
    proc = _calibrate(
        tmp_path, TARGET.format(count=150), sweep, extra=("--parameter", "particles.density")
    )
    assert proc.returncode == 2
    assert "several scenario points" in proc.stderr
    assert "particles.init_velocity_sd" in proc.stderr


def test_quick_keeps_one_seed_three_values_and_shortens(tmp_path, tube_spec_file):
    sweep = _sweep(
        tmp_path, tube_spec_file, '"particles.density" = [1.0, 1.5, 2.0, 4.0, 8.0]'
    ).read_text()
    path = tmp_path / "s.toml"
    path.write_text(sweep.replace('"run.steps" = 2000', '"run.steps" = 200000'))
    points = load_plan(path)
    quick = quick_points(points, ["particles.density"])
    assert len(points) == 10 and len(quick) == 3
    assert sorted(p.spec["particles"]["density"] for p in quick) == [1.0, 2.0, 8.0]
    assert {p.spec["particles"]["seed"] for p in quick} == {1}
    assert all(p.spec["run"]["steps"] == 20000 for p in quick)
    assert len({p.run_id for p in quick} & {p.run_id for p in points}) == 0


# ----------------------------------------------------------------- observables


def _fake_run(d: Path, mean_vy: float, waves: list[tuple[str, float, float]], regime: str):
    d.mkdir(parents=True)
    (d / "manifest.json").write_text(json.dumps({"status": "ok"}))
    run = {
        "mean_vy": mean_vy,
        "waves": {
            "waves": [
                {"direction": dr, "speed": s, "stderr": e, "aliased": False} for dr, s, e in waves
            ]
        },
        "character": [
            {"speed": s, "verdict": "kinetic", "growth_rate": 0.1, "growth_rate_stderr": 0.05}
            for _, s, _ in waves
        ],
        "regime": {"regime": regime},
        "contrast_growth_rate": 0.1,
        "contrast_growth_rate_err": 0.05,
    }
    (d / "analysis.json").write_text(json.dumps({"runs": [run]}))


def test_branches_follow_a_direction_across_runs_whatever_dominates(tmp_path):
    # the dominant wave flips between runs: the up branch must still be +25 +- between-run
    _fake_run(tmp_path / "a", -30.0, [("up", 20.0, 1.0), ("down", -9.0, 1.0)], "steady waves")
    _fake_run(tmp_path / "b", -34.0, [("down", -10.0, 1.0), ("up", 27.0, 1.0)], "steady waves")
    _fake_run(tmp_path / "c", -32.0, [("up", 28.0, 1.0)], "accelerating")
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "manifest.json").write_text(json.dumps({"status": "failed"}))
    obs = evaluate_point_from_files([tmp_path / n for n in "abcd"])
    assert obs["n_runs"] == 3 and obs["n_failed"] == 1
    up = next(b for b in obs["branches"] if b["direction"] == "up")
    assert up["n_runs"] == 3
    assert up["speed"] == pytest.approx(25.0)
    sem = np.std([20, 27, 28], ddof=1) / math.sqrt(3)
    assert up["speed_err"] == pytest.approx(sem * t_scale(3)) and t_scale(3) > 1.3
    down = next(b for b in obs["branches"] if b["direction"] == "down")
    assert down["n_runs"] == 2 and down["speed"] == pytest.approx(-9.5)
    assert obs["mean_vy"]["value"] == pytest.approx(-32.0)
    assert obs["mean_vy"]["error"] == pytest.approx(2.0 / math.sqrt(3) * t_scale(3))
    steady = obs["regime_fractions"]["steady"]
    assert steady["value"] == pytest.approx(2 / 3)
    p = (2 + 0.5) / 4
    assert steady["error"] == pytest.approx(math.sqrt(p * (1 - p) / 3))
    t = parse_target(
        {
            "name": "w",
            "observable": "wave_speed",
            "value": 113.0,
            "error": 4.0,
            "point": {"particles.count": 337},
        },
        "f",
    )
    m = observe(t, obs)
    assert m["value"] == pytest.approx(25.0) and m["n_runs"] == 3
    dyn = parse_target(
        {
            "name": "w",
            "observable": "wave_speed",
            "value": 113.0,
            "error": 4.0,
            "verdict": "dynamic",
            "point": {"particles.count": 337},
        },
        "f",
    )
    assert observe(dyn, obs)["status"] == "no up branch with verdict dynamic"


def test_t_scaled_between_run_error_covers_68_percent_with_three_seeds():
    rng = np.random.default_rng(3)
    n, hits = 4000, 0
    for _ in range(n):
        m = mean_and_error(list(rng.normal(5.0, 2.0, 3)))
        hits += abs(m["value"] - 5.0) <= m["error"]
    assert abs(hits / n - 0.6827) < 3.5 * math.sqrt(0.68 * 0.32 / n), hits / n


# ------------------------------------------------- chi2 machinery, known truth


def _linear_chi2(theta_grid, theta_true, rng, n_targets=4, sigma=1.0):
    """chi2(theta) of targets y_j = a_j + b_j theta + noise (the model is exact)."""
    a = np.linspace(-1, 1, n_targets)
    b = np.linspace(0.5, 2.0, n_targets)
    data = a + b * theta_true + rng.normal(0, sigma, n_targets)
    model = a[None, :] + b[None, :] * theta_grid[:, None]
    return (((model - data[None, :]) / sigma) ** 2).sum(axis=1)


@pytest.mark.parametrize("level", [0.68, 0.95])
def test_profile_interval_covers_the_truth_at_its_level(level):
    rng = np.random.default_rng(7)
    grid = np.linspace(-1.5, 4.1, 281)
    truth = 1.3
    n = 2000
    hits = 0
    for _ in range(n):
        iv = parameter_interval(grid, _linear_chi2(grid, truth, rng), level)
        assert not (iv["low_open"] or iv["high_open"])
        hits += iv["low"] <= truth <= iv["high"]
    sd = math.sqrt(level * (1 - level) / n)
    assert abs(hits / n - level) < 3.5 * sd + 0.005, hits / n


def test_two_parameter_best_region_covers_the_truth_68_percent():
    """Points within delta-chi2(0.68, k=2) = 2.30 of the minimum contain the true grid
    point in 68 % of realisations (a grid fine enough for the minimum to sit near the
    continuous one)."""
    rng = np.random.default_rng(11)
    g1, g2 = np.meshgrid(np.linspace(0, 2, 81), np.linspace(-1, 1, 81), indexing="ij")
    t1, t2 = g1.ravel(), g2.ravel()
    truth = int(np.flatnonzero((np.isclose(t1, 1.0)) & (np.isclose(t2, 0.25)))[0])
    a = rng.normal(0, 1, (6, 3))
    n, hits = 1500, 0
    for _ in range(n):
        data = a[:, 0] + a[:, 1] * t1[truth] + a[:, 2] * t2[truth] + rng.normal(0, 1, 6)
        model = a[None, :, 0] + a[None, :, 1] * t1[:, None] + a[None, :, 2] * t2[:, None]
        chi2 = ((model - data[None, :]) ** 2).sum(axis=1)
        region = best_region(chi2, 2)
        hits += truth in region["members"]
    assert region["delta"] == pytest.approx(2.2789, rel=1e-3) == delta_chi2(2)
    sd = math.sqrt(0.68 * 0.32 / n)
    assert abs(hits / n - 0.68) < 3.5 * sd + 0.01, hits / n


def test_interval_on_a_wrong_model_misses_and_at_the_edge_is_open():
    grid = np.array([0.5, 1.0, 2.0, 4.0])
    iv = parameter_interval(grid, np.array([10.0, 4.0, 1.0, 0.5]))
    assert iv["high_open"] and not iv["low_open"] and iv["best_grid"] == 4.0
    assert iv["log_axis"]
    # a two-valleyed profile: the interval spans both valleys and says so
    iv = parameter_interval(grid, np.array([0.0, 5.0, 0.5, 9.0]))
    assert iv["disjoint"] and iv["low_open"] and iv["high"] > 2.0


def test_fit_table_missing_branch_failed_and_pending_points_and_closest(tmp_path):
    from granwaves.calibrate.fit import run_fit

    # parameter points: a good one, one without an up branch, one whose runs failed, and
    # one not run yet
    _fake_run(tmp_path / "p1a", -40.0, [("up", 100.0, 2.0)], "steady waves")
    _fake_run(tmp_path / "p1b", -42.0, [("up", 110.0, 2.0)], "steady waves")
    _fake_run(tmp_path / "p2a", -20.0, [("down", -5.0, 1.0)], "steady waves")
    (tmp_path / "p3a").mkdir()
    (tmp_path / "p3a" / "manifest.json").write_text(json.dumps({"status": "failed"}))
    wave = parse_target(
        {
            "name": "w",
            "observable": "wave_speed",
            "value": 113.0,
            "error": 4.0,
            "point": {"particles.count": 337},
        },
        "f",
    )
    flow = parse_target(
        {
            "name": "v",
            "observable": "mean_vy",
            "value": -25.0,
            "error": 5.0,
            "point": {"particles.count": 337},
        },
        "f",
    )
    (tmp_path / "p4a").mkdir()  # not run yet
    dirs = {(1.0,): ["p1a", "p1b"], (2.0,): ["p2a"], (3.0,): ["p3a"], (4.0,): ["p4a"]}
    found = {t.name: {k: [tmp_path / d for d in v] for k, v in dirs.items()} for t in (wave, flow)}
    rows, summary = run_fit(
        [wave, flow],
        found,
        ["particles.density"],
        sorted(dirs),
        evaluator=evaluate_point_from_files,
    )
    r1, r2, r3, r4 = rows
    err1 = np.std([100.0, 110.0], ddof=1) / math.sqrt(2) * t_scale(2)
    assert r1["chi2_w"] == pytest.approx((105.0 - 113.0) ** 2 / (16.0 + err1**2))
    assert r2["w_status"] == "no up branch" and r2["chi2_w"] == 25.0 and r2["n_missing"] == 1
    assert r2["chi2_v"] == pytest.approx(1.0)  # one run: no between-run error, target's only
    # every run failed: evaluated, and a setting that breaks the runs reproduces nothing
    assert r3["complete"] and r3["chi2"] == 50.0 and r3["v_status"] == "no valid run"
    assert not r4["complete"] and math.isnan(r4["chi2"]) and not r4["in_best_region"]
    assert summary["best"] == {"particles.density": 1.0}
    at_best = {t["name"]: t for t in summary["targets_at_best"]}
    assert at_best["v"]["closest"]["at"] == {"particles.density": 2.0}
    assert at_best["w"]["verdict"] == "kinetic"


def test_categorical_parameter_and_scaled_intervals():
    """A string-valued parameter (a convention such as a mass key) is reported by the
    values inside the region; a bad fit gets intervals widened by S^2 = chi2/dof."""
    from granwaves.calibrate.fit import summarize

    targets = [
        parse_target(
            {
                "name": f"v{i}",
                "observable": "mean_vy",
                "value": 0.0,
                "error": 1.0,
                "point": {"particles.count": 1},
            },
            "f",
        )
        for i in range(4)
    ]
    rows = []
    for conv, offset in (("disc", 0.0), ("sphere", 40.0)):
        for rho in (0.5, 1.0, 2.0, 4.0):
            c = offset + 8.0 * (math.log2(rho) - 0.3) ** 2 + 20.0  # chi2/dof = 10 at best
            row = {"particles.mass_like": conv, "particles.density": rho, "chi2": c}
            rows.append(row | {f"chi2_v{i}": c / 4 for i in range(4)})
    summary = summarize(rows, ["particles.mass_like", "particles.density"], targets, 0.68)
    iv = summary["intervals"]["particles.mass_like"]
    assert iv["categorical"] and iv["best"] == "disc" and iv["in_region"] == ["disc"]
    plain = summary["intervals"]["particles.density"]
    scaled = summary["intervals_scaled"]["particles.density"]
    assert summary["goodness"]["scale_factor_squared"] > 1
    assert scaled["low"] < plain["low"] <= plain["best"] <= plain["high"] < scaled["high"]


def test_a_point_that_shows_nothing_is_never_preferred(tmp_path):
    from granwaves.calibrate.fit import run_fit

    _fake_run(tmp_path / "a", -40.0, [], "steady waves")
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "manifest.json").write_text(json.dumps({"status": "failed"}))
    t = parse_target(
        {
            "name": "v",
            "observable": "mean_vy",
            "value": 0.0,
            "error": 1.0,
            "point": {"particles.count": 1},
        },
        "f",
    )
    found = {"v": {(1.0,): [tmp_path / "a"], (2.0,): [tmp_path / "b"]}}
    rows, summary = run_fit(
        [t], found, ["particles.density"], [(1.0,), (2.0,)], evaluator=evaluate_point_from_files
    )
    assert rows[0]["chi2"] == pytest.approx(1600.0)
    assert rows[1]["chi2"] == pytest.approx(1600.0) and rows[1]["n_missing"] == 1
