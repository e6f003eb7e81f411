"""The kinetic test that can fail (granwaves.analysis.equilibrium).

J(n) is measured from homogeneous states (uniform synthetic runs at six densities, the
fields' own J), independently of the waves; the verdicts of tracked fronts against it
must be right in >= 90 % of 100 realisations per class (granwaves.analysis.
synthetic_fronts): a Lighthill-Whitham front from Godunov's scheme with that J(n), an
advected pattern, a growing dynamic wave, and a rigid pattern at a speed unrelated to
J(n), which must not come out kinetic. The confusion matrix is printed (pytest -s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import granwaves.analysis.synthetic_fronts as sf
from granwaves.analysis.equilibrium import fit_equilibrium, judge_front

REALISATIONS = 100


@pytest.fixture(scope="module")
def equilibrium():
    return sf.equilibrium_of(sf.homogeneous_states())


def test_homogeneous_states_give_the_fields_j(equilibrium):
    """The fitted J(n), J'(n) and chord reproduce the known J = -40 n (1 - n/30) within
    3 errors over the densities of the fronts (12 ... 27)."""
    flux = sf.test_flux()
    for n in (12.0, 18.0, 24.0):
        v, e = equilibrium.value(n)
        assert abs(v - float(flux(np.array(n)))) < 3 * e + 0.05
        s, se = equilibrium.slope(n)
        assert abs(s - float(flux.slope(n))) < 3 * se + 0.05
    c, ce = equilibrium.chord(13.0, 25.0)
    exact = float((flux(np.array(25.0)) - flux(np.array(13.0))) / 12.0)
    assert abs(c - exact) < 3 * ce + 0.05


def test_godunov_conserves_mass_and_moves_at_the_characteristic_speed():
    """The LW solver: mass conserved to round-off, and a small bump moves at J'(n0)."""
    flux = sf.test_flux()
    cells, length = 150, 15.0
    x = (np.arange(cells) + 0.5) * length / cells
    n0 = 20.0
    start = n0 + 0.2 * np.exp(-0.5 * ((x - 5.0) / 1.0) ** 2)
    out = sf.lighthill_whitham(start[None], length / cells, 41, 5e-3, flux, flux.slope, 15.0)[0]
    assert abs(out[-1].sum() - out[0].sum()) < 1e-9 * out[0].sum()
    moved = x[np.argmax(out[-1])] - x[np.argmax(out[0])]
    assert abs(moved / 0.2 - float(flux.slope(n0))) < 1.0  # cm/s, one cell over 0.2 s


def test_a_rigid_pattern_matching_continuity_is_not_kinetic(equilibrium):
    """The issue's point: a rigid pattern's own chord is its speed by continuity; the
    homogeneous J(n) says no."""
    speed = -60.0
    t = judge_front(speed, 0.5, 24.0, 14.0, 0.0, 0.01, 2.0, (-25.0, 0.1), equilibrium)
    assert t.verdict == "undetermined"
    assert "not kinetic" in t.reasons[-1]
    chord = equilibrium.chord(14.0, 24.0)[0]
    assert abs(chord - speed) > 20
    t = judge_front(chord, 0.5, 24.0, 14.0, 0.0, 0.01, 2.0, (-25.0, 0.1), equilibrium)
    assert t.verdict == "kinetic"


def test_fewer_than_three_densities_give_no_equilibrium():
    assert fit_equilibrium([10.0, 20.0], [-200.0, -300.0], [1.0, 1.0]) is None
    t = judge_front(5.0, 1.0, 20.0, 12.0, 0.0, 0.1, 2.0, (-30.0, 0.5), None)
    assert t.verdict == "undetermined" and "no equilibrium" in " ".join(t.reasons)
    assert math.isnan(t.chord[0])


def test_confusion_matrix(equilibrium):
    """>= 90 % right in each class; the rigid class never kinetic more than 5 %."""
    verdicts = ["kinetic", "advected", "dynamic", "undetermined", "none"]
    matrix = {k: dict.fromkeys(verdicts, 0) for k in sf.CLASSES}
    for kind in sf.CLASSES:
        for seed in range(REALISATIONS):
            fields, truth = sf.front_fields(kind, seed, nt=240)
            matrix[kind][sf.classify(fields, truth, equilibrium)] += 1
    lines = ["class \\ verdict " + " ".join(f"{v:>12}" for v in verdicts)]
    for kind in sf.CLASSES:
        lines.append(f"{kind:>15} " + " ".join(f"{matrix[kind][v]:>12}" for v in verdicts))
    print("\n" + "\n".join(lines))
    for kind in sf.CLASSES:
        right = matrix[kind][sf.EXPECTED[kind]] / REALISATIONS
        assert right >= 0.9, f"{kind}: {right:.0%} right\n" + "\n".join(lines)
    assert matrix["rigid"]["kinetic"] <= 0.05 * REALISATIONS
