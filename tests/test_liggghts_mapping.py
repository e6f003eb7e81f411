"""The hertz/stiffness mapping (granwaves.liggghts.mapping) against closed forms and
scaling laws; no LIGGGHTS binary needed."""

from __future__ import annotations

import math

import pytest

from granwaves.contact import ContactLaw, hertz_contact_time, hertz_max_overlap
from granwaves.geometry import disc_mass
from granwaves.liggghts.mapping import (
    REFERENCE_FRACTION,
    collision,
    map_contact,
    reference_speed,
    restitution_table,
    solve_damping,
)

LAW = {"kn": 1.0e6, "kt": 1.0e4, "gamma_n": 500.0, "gamma_t": 500.0, "mu": 0.0}
R, M = 0.05, float(disc_mass(0.1, 1.0)) / 2.0


@pytest.mark.parametrize("law", ["paper", "liggghts"])
def test_undamped_collision_is_hertz_closed_form(law):
    """gamma = 0: e = 1 and t_c = 2.9432 d_max / v; the LIGGGHTS stiffness carries sqrt(R)."""
    k = LAW["kn"] if law == "paper" else LAW["kn"] / math.sqrt(R)
    c = collision(law, k, 0.0, R, M, 20.0)
    assert c.restitution == pytest.approx(1.0, abs=1e-8)
    assert c.duration == pytest.approx(hertz_contact_time(LAW["kn"], M, 20.0), rel=1e-7)
    # the integral of sqrt(R delta) is below sqrt(R d_max) times the duration
    assert 0 < c.sqrt_integral < math.sqrt(R * hertz_max_overlap(LAW["kn"], M, 20.0)) * c.duration


def test_restitution_scaling_laws():
    """Dimensional analysis: the paper's e depends on gamma v^(-1/5), LIGGGHTS' on
    gamma v^(1/5), so e(v, g) = e(lam v, g lam^(+-1/5)), and not at fixed gamma."""
    lam = 7.0
    k_s = LAW["kn"] / math.sqrt(R)
    p1 = collision("paper", LAW["kn"], 500.0, R, M, 5.0).restitution
    p2 = collision("paper", LAW["kn"], 500.0 * lam**0.2, R, M, 5.0 * lam).restitution
    g1 = collision("liggghts", k_s, 4.0e4, R, M, 5.0).restitution
    g2 = collision("liggghts", k_s, 4.0e4 * lam**-0.2, R, M, 5.0 * lam).restitution
    assert p1 == pytest.approx(p2, abs=1e-8)
    assert g1 == pytest.approx(g2, abs=1e-8)
    # opposite trends with speed at fixed damping
    assert collision("paper", LAW["kn"], 500.0, R, M, 35.0).restitution > p1 + 0.05
    assert collision("liggghts", k_s, 4.0e4, R, M, 35.0).restitution < g1 - 0.05


def test_damping_reproduces_paper_restitution_at_reference_speed():
    v = reference_speed(981.0, 0.1, "pair")
    assert v == pytest.approx(REFERENCE_FRACTION["pair"] * math.sqrt(981.0 * 0.2))
    g = solve_damping(LAW["kn"], 500.0, R, M, v)
    want = collision("paper", LAW["kn"], 500.0, R, M, v).restitution
    got = collision("liggghts", LAW["kn"] / math.sqrt(R), g, R, M, v).restitution
    assert got == pytest.approx(want, abs=1e-9)


def test_table_is_exact_at_reference_and_reports_errors_elsewhere():
    v = reference_speed(981.0, 0.1, "pair")
    mapped = map_contact(ContactLaw(**LAW), R, M, v)
    assert mapped.k_n == pytest.approx(LAW["kn"] / math.sqrt(R))
    assert mapped.tangential == "no_history" and mapped.cof >= 1e6
    rows = restitution_table(ContactLaw(**LAW), mapped, (1.0, v, 300.0))
    assert abs(rows[1]["de"]) < 1e-9
    assert abs(rows[1]["tangential_impulse_error"]) < 1e-9
    # LIGGGHTS' damping grows as sqrt(delta): too little loss slow, too much fast
    assert rows[0]["de"] > 0.05 and rows[2]["de"] < -0.05
    assert rows[0]["tangential_impulse_error"] < 0 < rows[2]["tangential_impulse_error"]


def test_friction_maps_onto_tangential_history():
    mapped = map_contact(ContactLaw(**{**LAW, "mu": 0.5}), R, M, 10.0)
    assert mapped.tangential == "history" and mapped.cof == 0.5 and mapped.k_t > 0
