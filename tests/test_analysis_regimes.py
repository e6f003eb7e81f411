"""The paper's static-friction regimes called from fields: synthetic and real LAMMPS runs."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import granwaves

from granwaves.analysis.regimes import (
    ACCELERATING,
    FREE_FALL,
    STATIC,
    STEADY,
    flow_regime,
    stagnant_zones,
)
from granwaves.fields import Fields


def _fields(v_of_t, nt=400, nb=15, dense=None, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(nt) * 5e-3
    count = rng.poisson(15, (nt, nb)).astype(float)
    vy = v_of_t(t)[:, None] + rng.normal(0, 3, (nt, nb))
    if dense is not None:
        count[:, dense] = 40
        vy[:, dense] = 0.0
    return Fields(t, np.linspace(0, 15, nb + 1), count, vy, np.ones(nb), 15.0, True, gravity=981.0)


def test_free_fall_is_accelerating():
    r = flow_regime(_fields(lambda t: -0.8 * 981 * t))
    assert r["regime"] == ACCELERATING
    assert r["acceleration_over_g"] == pytest.approx(-0.8, rel=0.02)


def test_stopping_column_is_static():
    r = flow_regime(_fields(lambda t: -60 * np.exp(-t / 0.1)))
    assert r["regime"] == STATIC


def test_steady_flow_is_steady():
    r = flow_regime(_fields(lambda t: -40 + 0 * t))
    assert r["regime"] == STEADY and abs(r["acceleration"]) < 3 * r["acceleration_err"] + 1


def test_stagnant_zone_spacing_periodic():
    f = _fields(lambda t: -40 + 0 * t, dense=[2, 3, 9, 10])
    z = stagnant_zones(f)
    # zones centred at 3.0 and 10.0 cm in a 15 cm periodic tube: spacings 7 and 8
    assert z["mean_zones_per_sample"] == pytest.approx(2.0)
    assert z["spacing"] == pytest.approx(7.5)
    one = stagnant_zones(_fields(lambda t: -40 + 0 * t, dense=[14, 0]))  # across the seam
    assert one["mean_zones_per_sample"] == pytest.approx(1.0) and one["spacing_at_least_length"]


COMMON = [
    "run.steps=40000",
    "run.dump=false",
    "contact.mu=0.5",
    "contact.gamma_t=0",
    "wall.gamma_t=0",
]


@pytest.mark.parametrize(
    "sets, regime",
    [
        # a dense (lattice) column with mu_wp = 1.2 jams against the walls: static
        (['particles.init="lattice"', "particles.count=337", "wall.mu=1.2"], STATIC),
        # the same column with mu_wp = 0.6 falls freely, a = -g, the walls carry nothing
        # (paper: regime 2, "constantly increase their speeds")
        (['particles.init="lattice"', "particles.count=337", "wall.mu=0.6"], FREE_FALL),
    ],
)
def test_regimes_of_real_friction_tubes(tmp_path, tube_spec_file, sets, regime):
    out = tmp_path / "run"
    args = [a for s in COMMON + sets for a in ("--set", s)]
    proc = granwaves("run", tube_spec_file, "-o", out, "--quiet", "--no-plot", *args)
    assert proc.returncode == 0, proc.stderr
    assert flow_regime(Fields.load(out / "fields.npz"))["regime"] == regime


def test_frictionless_paper_tube_is_steady(tmp_path, tube_spec_file):
    out = tmp_path / "run"
    proc = granwaves(
        "run",
        tube_spec_file,
        "-o",
        out,
        "--quiet",
        "--no-plot",
        "--set",
        "run.steps=40000",
        "--set",
        "run.dump=false",
    )
    assert proc.returncode == 0, proc.stderr
    assert flow_regime(Fields.load(out / "fields.npz"))["regime"] == STEADY
