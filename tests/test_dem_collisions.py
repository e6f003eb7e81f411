"""Two-body collisions of the numpy DEM against an independent integration of the contact ODE.

eq:fnormal as LAMMPS maps it: m_eff d'' = -k_N sqrt(R_eff) d**1.5 - eta_n0 m_eff d'.
"""

from __future__ import annotations

import numpy as np
import pytest

from granwaves.dem import ReferenceDEM
from granwaves.dem.reference import normal_collision, pair_effective
from granwaves.dem.scenarios import (
    head_on_pair,
    measure_pair_collision,
    measure_wall_bounce,
    paper_contacts,
    wall_bounce,
)
from granwaves.geometry import disc_mass

DT = 1.0e-6
TOL = 1.0e-3


def _pair_reference(pair, radii, v_rel):
    r_eff, m_eff = pair_effective(radii[0], radii[1], *disc_mass(np.array(radii), 1.0))
    return normal_collision(pair.k_N, pair.eta_n0, r_eff, m_eff, v_rel)


@pytest.mark.parametrize(
    ("v_rel", "radii"), [(100.0, (0.1, 0.12)), (30.0, (0.08, 0.08)), (200.0, (0.14, 0.07))]
)
def test_pair_collision_matches_ode(v_rel, radii):
    pair, _ = paper_contacts()
    ref = _pair_reference(pair, radii, v_rel)
    assert 0.3 < ref.restitution < 0.95  # a real inelastic collision, not a trivial one
    got = measure_pair_collision(head_on_pair(pair, v_rel, DT, radii), 3.0 * ref.contact_time)
    assert got.restitution == pytest.approx(ref.restitution, rel=TOL)
    assert got.contact_time == pytest.approx(ref.contact_time, rel=TOL)
    assert got.max_overlap == pytest.approx(ref.max_overlap, rel=TOL)


@pytest.mark.parametrize(("v_in", "radius"), [(100.0, 0.1), (40.0, 0.13)])
def test_wall_bounce_matches_ode(v_in, radius):
    """A flat rigid wall: R_eff = r_i, m_eff = m_i (paper: a_j = inf, m_e = m_i)."""
    pair, wall = paper_contacts()
    m = float(disc_mass(np.array([radius]), 1.0)[0])
    ref = normal_collision(wall.k_N, wall.eta_n0, radius, m, v_in)
    got = measure_wall_bounce(wall_bounce(wall, pair, v_in, DT, radius), 3.0 * ref.contact_time)
    assert got.restitution == pytest.approx(ref.restitution, rel=TOL)
    assert got.contact_time == pytest.approx(ref.contact_time, rel=TOL)


def test_undamped_collision_is_elastic():
    pair, _ = paper_contacts(gamma_n=0.0, gamma_t=0.0)
    ref = _pair_reference(pair, (0.1, 0.12), 100.0)
    assert ref.restitution == pytest.approx(1.0, abs=1e-9)
    got = measure_pair_collision(head_on_pair(pair, 100.0, DT), 3.0 * ref.contact_time)
    assert got.restitution == pytest.approx(1.0, abs=1e-6)
    assert got.contact_time == pytest.approx(ref.contact_time, rel=1e-5)


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_pair_momentum_conserved_to_rounding(mu):
    """Newton's third law holds exactly in PairGranular::compute (f_j -= f_i)."""
    pair, _ = paper_contacts(mu=mu)
    r = np.array([0.1, 0.12])
    x = np.array([[0.0, 0.0], [0.2205, 0.08]])  # oblique: normal and tangential forces
    v = np.array([[60.0, 5.0], [-40.0, -20.0]])
    dem = ReferenceDEM(x, v, r, pair_contact=pair, dt=DT)
    m = dem.mass
    p0 = (m[:, None] * v).sum(axis=0)
    scale = float(np.sum(m * np.abs(v).sum(axis=1)))
    drift = []
    dem.run(3000, lambda d: drift.append(np.abs((m[:, None] * d.velocities).sum(0) - p0).max()))
    assert np.abs(dem.velocities - v).max() > 10.0  # the discs did collide
    assert max(drift) < 1e-14 * scale * 3000**0.5


def _contact_time_errors(pair, integrator, dts, ref):
    errs = []
    for dt in dts:
        got = measure_pair_collision(head_on_pair(pair, 100.0, dt, integrator=integrator), 2.5e-3)
        errs.append(abs(got.contact_time / ref.contact_time - 1.0))
    return np.array(errs)


def test_gear_agrees_with_verlet_on_collision():
    """Both integrators reproduce the damped collision; Gear is not worse than Verlet."""
    pair, _ = paper_contacts()
    ref = _pair_reference(pair, (0.1, 0.12), 100.0)
    res = {
        name: measure_pair_collision(head_on_pair(pair, 100.0, DT, integrator=name), 2.5e-3)
        for name in ("verlet", "gear5")
    }
    for got in res.values():
        assert got.restitution == pytest.approx(ref.restitution, rel=TOL)
        assert got.contact_time == pytest.approx(ref.contact_time, rel=TOL)
    # they differ from each other by no more than their distances from the ODE
    gap = abs(res["verlet"].restitution - res["gear5"].restitution)
    err = sum(abs(g.restitution - ref.restitution) for g in res.values())
    assert gap <= err + 1e-12


def test_collision_convergence_by_halving_dt():
    """Undamped collision: the Verlet contact time converges as dt**2; Gear's error is
    20x smaller and shrinks at least as fast on average (the Hertz d**1.5 at first touch,
    not smooth, caps its order near 2.5 here; the smooth-contact tests show order 5)."""
    pair, _ = paper_contacts(gamma_n=0.0, gamma_t=0.0)
    ref = _pair_reference(pair, (0.1, 0.12), 100.0)
    dts = [4e-6, 2e-6, 1e-6]
    ev = _contact_time_errors(pair, "verlet", dts, ref)
    eg = _contact_time_errors(pair, "gear5", dts, ref)
    order_v = np.log2(ev[:-1] / ev[1:])
    order_g = np.log2(eg[:-1] / eg[1:])
    assert np.all(np.abs(order_v - 2.0) < 0.1), order_v
    assert np.all(eg[1:] < eg[:-1]) and order_g.mean() > 2.0, order_g
    assert np.all(eg < ev / 20)
