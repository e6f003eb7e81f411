"""The calibration recovers a parameter it did not see: a synthetic target made by the
package itself (the N = 150 tube's mean flow at rho = 0.5, four seeds, with its
between-seed error) is calibrated over a rho grid run with other seeds; the stated
95 % interval must contain 0.5 and exclude the far end of the grid. (rho = 2 sits at
the contact model's validity limit at N = 150: the analysis marks runs whose impact
speeds give a Hertz overlap above a quarter diameter invalid, and some seeds there are.)
One deterministic realisation: a 68 % interval misses a third of such realisations
by design, so the end-to-end check is made at 95 %; the 68 % coverage itself is tested
on synthetic numbers in test_calibrate.py."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import granwaves

from granwaves.calibrate.observables import evaluate_point

TRUE_RHO = 0.5
SHORT = """base = "{tube}"
replicas = {replicas}
[set]
"particles.count" = 150
"particles.seed" = {seed}
"run.steps" = 30000
"run.dump" = false
"run.dt_from_contact" = true   # the same 1.5 s of flow at every rho
[grid]
"particles.density" = {grid}
"""


def test_synthetic_rho_is_recovered_within_its_uncertainty(tmp_path, tube_spec_file):
    truth = tmp_path / "truth.toml"
    truth.write_text(SHORT.format(tube=tube_spec_file, replicas=4, seed=11, grid=[TRUE_RHO]))
    granwaves("sweep", truth, "-o", tmp_path / "truth", "-j", "1", "--quiet", check=True)
    runs = sorted((tmp_path / "truth" / "runs").iterdir())
    flow = evaluate_point(runs)["mean_vy"]
    assert flow["n_runs"] == 4 and flow["between_runs"]
    targets = tmp_path / "targets.toml"
    targets.write_text(
        "[[target]]\n"
        'name = "flow150"\n'
        'observable = "mean_vy"\n'
        f"value = {flow['value']!r}\n"
        f"error = {flow['error']!r}\n"
        'point = { "particles.count" = 150 }\n'
    )
    grid = tmp_path / "grid.toml"
    grid.write_text(
        SHORT.format(tube=tube_spec_file, replicas=3, seed=1, grid=[0.125, 0.25, 0.5, 1.0, 2.0])
    )
    out = tmp_path / "cal"
    granwaves("calibrate", targets, grid, "-o", out, "-j", "1", "--level", "0.95", check=True)
    best = json.loads((out / "best.json").read_text())
    iv = best["intervals"]["particles.density"]
    assert iv["low"] <= TRUE_RHO <= iv["high"], iv
    assert iv["low"] > 0.125 and not iv["low_open"], iv  # the data constrain rho
    region = [p["particles.density"] for p in best["region"]["points"]]
    assert 0.125 not in region
    for name in (
        "calibration.csv",
        "summary.md",
        "best_vs_targets.png",
        "chi2_profile_particles.density.png",
    ):
        assert (Path(out) / name).is_file()
    header = (out / "calibration.csv").read_text().splitlines()[0].split(",")
    assert {"particles.density", "chi2", "chi2_flow150", "in_best_region"} <= set(header)


@pytest.mark.parametrize("mass", ["disc", "sphere"])
def test_wall_shear_damping_carries_the_weight_of_a_dense_frictionless_tube(
    tmp_path, tube_spec_file, mass
):
    """In a steady frictionless tube only the walls' shear damping holds the column up:
    the measured wall force equals the weight, and the wall discs move at g/(gamma_s f).
    With sphere masses (rho = 7.5: the discs' mean mass) the weight is the spheres'."""
    from granwaves.calibrate.walls import wall_contact

    out = tmp_path / "dense"
    sets = ["particles.count=337", "run.steps=40000", "run.sample_every=100"]
    sets += ["particles.mass=sphere", "particles.density=7.5"] if mass == "sphere" else []
    granwaves(
        "run",
        tube_spec_file,
        "-o",
        out,
        "--quiet",
        "--no-plot",
        *[a for s in sets for a in ("--set", s)],
        check=True,
    )
    w = wall_contact(out, skip=0.5)
    assert abs(w["wall_force_over_weight"] - 1.0) < 0.05, w
    assert 0.05 < w["wall_contact_fraction"] < 0.5
    # equal-mass drag law; the discs' radii (and masses) differ by +-20 %
    assert abs(w["wall_discs_vy"] / w["drag_law_speed"] - 1.0) < 0.2, w
