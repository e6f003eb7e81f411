"""The report's "What the paper left unstated" on calibrations of known content.

The sections' verdicts come from tests that can go either way: a target counts as
reproduced only where its chi2 is below 4, the closest value is the smallest deviation
over every calibration, another convention is offered only when it halves the disc
grid's best chi2, the drag law holds only within its tolerance.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from granwaves.calibrate.calibration import Calibration
from granwaves.report import unstated
from granwaves.report.unstated import (
    Found,
    _drag_law_holds,
    _target_rows,
    conventions_section,
    kinetic_chord,
)


def _row(params: dict, measured: dict[str, tuple[float, float]], targets: dict) -> dict:
    row = dict(params, n_failed_runs=0)
    total = 0.0
    for name, (value, err) in measured.items():
        t, te = targets[name]
        chi2 = (value - t) ** 2 / (te**2 + err**2)
        row.update({name: value, f"{name}_err": err, f"{name}_status": "ok", f"chi2_{name}": chi2})
        total += chi2
    row["chi2"] = total
    return row


WORKFLOWS = Path(__file__).resolve().parent.parent / "workflows"
TARGETS = {"vdense_N150": (-41.0, 2.0), "vdense_N337": (113.0, 4.0)}


def _found(name: str, param: str, rows: list[dict]) -> Found:
    best = min(rows, key=lambda r: r["chi2"])
    summary = {
        "parameters": [param],
        "targets_at_best": [
            {
                "name": n,
                "target": t,
                "target_err": te,
                "measured": best[n],
                "measured_err": best[f"{n}_err"],
                "chi2": best[f"chi2_{n}"],
                "status": "ok",
            }
            for n, (t, te) in TARGETS.items()
        ],
    }
    summary["sweeps"] = [str(WORKFLOWS / f"calibrate_paper_{name}.toml")]
    return Found(name, Calibration(Path(name), rows, summary), f"granwaves calibrate {name}")


def _calibrations(sphere_n337: float) -> dict[str, Found]:
    paper = _found(
        "paper",
        "particles.density",
        [
            _row(
                {"particles.density": 0.1},
                {"vdense_N150": (-38.4, 1.9), "vdense_N337": (37.8, 1.7)},
                TARGETS,
            ),
            _row(
                {"particles.density": 1.0},
                {"vdense_N150": (-46.4, 5.0), "vdense_N337": (26.7, 2.7)},
                TARGETS,
            ),
        ],
    )
    gravity = _found(
        "gravity",
        "run.gravity",
        [
            _row(
                {"run.gravity": 3924.0},
                {"vdense_N150": (-80.0, 3.0), "vdense_N337": (46.7, 3.3)},
                TARGETS,
            )
        ],
    )
    sphere = _found(
        "sphere",
        "particles.density",
        [
            _row(
                {"particles.density": 7.5},
                {"vdense_N150": (-40.0, 2.0), "vdense_N337": (sphere_n337, 3.0)},
                TARGETS,
            )
        ],
    )
    return {"paper": paper, "gravity": gravity, "sphere": sphere}


def test_targets_reproduced_only_below_chi2_4_and_closest_over_all_calibrations():
    rows = {r["target"]: r for r in _target_rows(_calibrations(sphere_n337=40.0))}
    n150, n337 = rows["vdense_N150"], rows["vdense_N337"]
    # against -41 +- 2: -38.4 +- 1.9 chi2 0.89, -46.4 +- 5 chi2 1.0, -40 +- 2 (sphere)
    # chi2 0.12 are reproductions; -80 +- 3 (g = 3924) chi2 117 is not
    assert n150["reproduced somewhere"].startswith("yes, at 3 setting(s)")
    assert "sphere" in n150["closest reached"] and "-40.0" in n150["closest reached"]
    # 113 +- 4 is never reached: the closest is g = 3924's 46.7
    assert n337["reproduced somewhere"] == "no"
    assert n337["closest reached"].startswith("46.7 ± 3.3") and "gravity" in n337["closest reached"]


def test_a_setting_that_reaches_the_dense_wave_counts_as_reproducing_it():
    rows = {r["target"]: r for r in _target_rows(_calibrations(sphere_n337=110.0))}
    # (110 - 113)^2 / (16 + 9) = 0.36
    assert rows["vdense_N337"]["reproduced somewhere"].startswith("yes, at 1 setting(s): sphere")


@pytest.mark.parametrize(("sphere_n337", "offered"), [(40.0, False), (110.0, True)])
def test_another_convention_is_offered_only_when_it_halves_the_best_chi2(
    tmp_path, sphere_n337, offered
):
    from granwaves.sweep.plan import load_plan

    section = conventions_section(_calibrations(sphere_n337), tmp_path)
    assert ("offered as a named workflow" in section.why) is offered
    assert section.why.startswith("sphere masses") is offered
    offer = tmp_path / "workflows" / "table_vdense_sphere.toml"
    assert offer.exists() is offered
    if offered:  # a sweep file: Table vdense's tubes at the best sphere density
        points = load_plan(offer)
        assert {p.spec["particles"]["density"] for p in points} == {7.5}
        assert {p.spec["particles"]["mass"] for p in points} == {"sphere"}
        assert {p.spec["particles"]["count"] for p in points} == {150, 225, 280, 337}
        assert str(offer) in section.why


def test_drag_law_holds_within_its_tolerance_only():
    tol = unstated.DRAG_LAW_TOLERANCE
    assert _drag_law_holds({"g/(gamma_s f) (cm/s)": -10.0, "wall discs v_w (cm/s)": -9.0})
    assert not _drag_law_holds(
        {"g/(gamma_s f) (cm/s)": -10.0 * (1 + 1.5 * tol), "wall discs v_w (cm/s)": -10.0}
    )
    assert _drag_law_holds({"g/(gamma_s f) (cm/s)": "n/a", "wall discs v_w (cm/s)": -9.0}) is None


def test_kinetic_chord_is_the_flux_difference_over_the_density_difference():
    # docs/calibration.md's numbers: -29.5 cm/s at <n> = 15, -14.6 at 22.5
    chord, needed = kinetic_chord(15.0, -29.5, 22.5, -14.6, 113.0)
    assert chord == pytest.approx((22.5 * -14.6 - 15 * -29.5) / 7.5)
    assert chord == pytest.approx(15.2, abs=0.05)
    # the flow at <n> = 15 that makes the chord +113 with the dense end kept
    assert kinetic_chord(15.0, needed, 22.5, -14.6, 113.0)[0] == pytest.approx(113.0)
    assert needed == pytest.approx(-78.4, abs=0.05)
    assert math.isfinite(needed)
