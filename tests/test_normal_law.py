"""The normal submodel (granwaves.normal_law): the linear spring-dashpot's closed form
against an independent integration of its ODE, LAMMPS ``hooke`` and the numpy engine
against the closed form and against each other, and the key's plumbing (hash, LIGGGHTS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granwaves.contact import ContactLaw, map_to_lammps
from granwaves.engines.base import ENGINE_CAPABILITIES, check_capabilities
from granwaves.errors import InputError
from granwaves.model import ScenarioModel
from granwaves.normal_law import NORMAL_LAWS, Hertz, LinearSpringDashpot, NormalLaw
from granwaves.overlaps import pair_overlap_ratio, wall_overlap_bound
from granwaves.rundir import DUMP_FILE
from granwaves.scenario import load, spec_hash
from granwaves.validate.common import (
    collision_spec,
    contact_crossings,
    measure_collision,
    run_engine,
    write_init_csv,
)

LINEAR = LinearSpringDashpot()


@pytest.mark.parametrize("gamma", [0.0, 500.0, 5000.0, 12000.0])
def test_linear_closed_form_matches_integrated_ode(gamma):
    """pi / w, exp(-gamma pi / (2 w)) and atan2(w, gamma / 2) / w against DOP853 of the
    same ODE (the base class's generic integration), underdamped cases."""
    kn, m, v = 1.0e6, 0.0157, 100.0
    exact = LINEAR.collision(kn, gamma, m, v)
    ode = NormalLaw.collision(LINEAR, kn, gamma, m, v)
    assert math.isfinite(exact.duration)
    assert exact.duration == pytest.approx(ode.duration, rel=1e-8)
    assert exact.restitution == pytest.approx(ode.restitution, rel=1e-8)
    assert exact.t_peak == pytest.approx(ode.t_peak, rel=1e-8)
    if gamma == 0.0:  # undamped: half a period, elastic, the law's own contact time
        assert exact.restitution == pytest.approx(1.0, rel=1e-12)
        assert exact.duration == pytest.approx(LINEAR.contact_time(kn, m, v), rel=1e-12)


def test_linear_overdamped_sticks_and_peaks_where_the_ode_does():
    kn, m, v = 1.0e6, 0.0157, 100.0
    gamma = 3.0 * math.sqrt(kn / m)  # w0 < gamma / 2: no return to zero overlap
    exact = LINEAR.collision(kn, gamma, m, v)
    ode = NormalLaw.collision(LINEAR, kn, gamma, m, v)
    assert exact.duration == math.inf and exact.restitution == 0.0
    # the integration creeps to d = 0 at round-off only (d ~ exp(-(gamma/2 - s) t)): stuck
    assert abs(ode.restitution) < 1e-12
    assert exact.t_peak == pytest.approx(ode.t_peak, rel=1e-7)


def test_laws_map_kn_and_invert_their_force():
    """Hertz: k_N sqrt(R_ref) = kn; linear: k_N = kn at every radius; rest_overlap and
    max_overlap invert elastic() and the energy balance."""
    law = ContactLaw(1.0e6, 1.0e4, 500.0, 500.0, 0.0, normal="linear")
    assert map_to_lammps(law, 0.05).k_N == 1.0e6
    assert "hooke 1000000 500 damping mass_velocity" in map_to_lammps(law, 0.05).lammps_args()
    for name, lw in NORMAL_LAWS.items():
        k_N = lw.k_N(1.0e6, 0.05)
        delta = lw.rest_overlap(k_N, 0.05, 3.0e3)
        assert float(lw.elastic(k_N, 0.05, delta)) == pytest.approx(3.0e3, rel=1e-12), name
        m, v = 0.0157, 100.0
        d = lw.max_overlap(1.0e6, m, v)
        assert float(lw.energy(1.0e6, 1.0, d)) == pytest.approx(0.5 * m * v * v, rel=1e-12)
    assert Hertz().k_N(1.0e6, 0.05) * math.sqrt(0.05) == pytest.approx(1.0e6, rel=1e-15)


def test_overlap_record_inverts_the_linear_bound():
    """flow.lmp's ov_w for the linear law is x (1 - x): root (1 - sqrt(1 - 4 w)) / 2."""
    for w in (1e-6, 1e-3, 0.1, 0.2):
        x = pair_overlap_ratio(w, LINEAR.exponent)
        assert x == pytest.approx((1 - math.sqrt(1 - 4 * w)) / 2, rel=1e-12)
    assert pair_overlap_ratio(0.26, LINEAR.exponent) == math.inf  # peak 1/4 at x = 1/2
    assert wall_overlap_bound(5.0, 2.0, LINEAR.exponent) == pytest.approx(2.5)


def test_key_is_hash_neutral_at_default_and_liggghts_refuses_linear():
    assert spec_hash(load(None, [])) == spec_hash(load(None, ['contact.normal="hertz"']))
    linear = load(None, ['contact.normal="linear"', "run.dt=1e-6"])
    assert spec_hash(linear) != spec_hash(load(None, ["run.dt=1e-6"]))
    model = ScenarioModel.from_spec(linear)
    assert model.wall.normal == "linear"  # contact.normal is both sides' law
    with pytest.raises(InputError, match=r"contact\.normal = 'linear'.*liggghts"):
        check_capabilities("liggghts", ENGINE_CAPABILITIES["liggghts"], model)
    check_capabilities("lammps", ENGINE_CAPABILITIES["lammps"], model)
    check_capabilities("numpy", ENGINE_CAPABILITIES["numpy"], model)
    # the LIGGGHTS row names exactly the laws that have a LIGGGHTS model
    mapped = tuple(n for n, law in NORMAL_LAWS.items() if law.liggghts_model)
    assert ENGINE_CAPABILITIES["liggghts"].normal == mapped


@pytest.mark.parametrize("kind", ["pair", "wall"])
def test_linear_collision_lammps_and_numpy_against_closed_form(tmp_path, kind):
    """Two mean discs head on (or one onto the wall x = 0) with contact.normal = "linear":
    LAMMPS hooke + damping mass_velocity and the numpy engine give the closed-form
    contact time and restitution, and the same overlaps to round-off."""
    pytest.importorskip("lammps")
    v, dt, r = 100.0, 1.0e-6, 0.1
    base = ScenarioModel.from_spec({"contact": {"normal": "linear"}})
    side = base.contact if kind == "pair" else base.wall
    m = base.particles.mean_mass
    m_eff = m / 2.0 if kind == "pair" else m
    ref = LINEAR.collision(side.kn, side.gamma_n, m_eff, v)
    gap = 20 * dt * v
    steps = math.ceil((gap / v + 1.3 * ref.duration) / dt)
    if kind == "pair":
        rows = [(0.5, 0.5, 0.0, 0.5 * v, r), (0.5, 0.5 + 2 * r + gap, 0.0, -0.5 * v, r)]
    else:
        rows = [(r + gap, 1.0, -v, 0.0, r)]
    spec = collision_spec(write_init_csv(tmp_path / "start.csv", rows), 2.0, r, dt, steps)
    spec["contact"]["normal"] = "linear"
    got = {}
    for engine in ("lammps", "numpy"):
        out = measure_collision(
            run_engine(spec, tmp_path / engine, engine, "verlet") / DUMP_FILE, kind, r
        )
        t0, t1 = contact_crossings(out["overlap"], out["t"] * dt)
        assert t1 - t0 == pytest.approx(ref.duration, rel=1e-3), engine
        assert out["restitution"] == pytest.approx(ref.restitution, rel=1e-3), engine
        got[engine] = out["overlap"]
    assert 0.80 < ref.restitution < 0.95  # a real damped collision, not a trivial one
    np.testing.assert_allclose(got["lammps"], got["numpy"], rtol=0, atol=1e-12 * r)
