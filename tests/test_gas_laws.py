"""The 1-D gas's laws against known answers (issue 27; docs/gas.md): the pressure drop
across a fixed bed, the terminal velocity of one grain (through the reference DEM),
hindered settling against Richardson-Zaki, and the momentum the gas exchanges."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from granwaves.contact import ContactLaw, map_to_lammps
from granwaves.dem import ReferenceDEM
from granwaves.gas.column import Cells, solve_column
from granwaves.gas.coupling import GasCoupling, HeldForce
from granwaves.gas.drag import (
    BED_GRADIENTS,
    DRAG_LAWS,
    ergun_gradient,
    happel_permeability,
    kozeny_carman_gradient,
    lamb_drag_per_length,
    sucker_brauer_cd,
)

AIR_MU, AIR_RHO = 1.81e-4, 1.20e-3


def _hex_bed(a: float, spacing: float, width: float, height: float) -> np.ndarray:
    """Disc centres of a hexagonal array filling [0, width] x [0, height) (the disc
    centres at least ``a`` from the side walls)."""
    rows = []
    dy = spacing * math.sqrt(3.0) / 2.0
    for k in range(int(height / dy)):
        x0 = a + (0.5 * spacing if k % 2 else 0.0)
        xs = np.arange(x0, width - a + 1e-12, spacing)
        rows += [(x, (k + 0.5) * dy) for x in xs]
    return np.array(rows)


@pytest.mark.parametrize("law", ["happel", "gebart"])
def test_fixed_bed_pressure_drop_is_the_cylinder_array_law(law):
    """A frozen hexagonal bed of discs (one radius) in a tube fed with air at imposed
    flux q: the pressure drop the column gives across it is Darcy with the law's
    permeability at the bed's own solid fraction plus the Forchheimer term, and the gas's
    forces on the grains add up to that drop over the cross-section (momentum)."""
    a, width, height, dy = 0.1, 2.0, 4.0, 1.0
    x = _hex_bed(a, 2.3 * a, width, height)
    edges = np.arange(0.0, height + 1e-9, dy)
    rows_per_cell = np.bincount(np.searchsorted(edges, x[:, 1], side="right") - 1)
    assert len(set(rows_per_cell)) == 1  # every cell holds the same rows
    phi = len(x) * math.pi * a**2 / (width * height)
    coupling = GasCoupling(
        edges=edges,
        volume=np.full(len(edges) - 1, width * dy),
        wall_shear=np.zeros(len(edges) - 1),
        periodic=False,
        mu=AIR_MU,
        rho=AIR_RHO,
        law=law,
        grain_density=2.5,
        gravity=0.0,
    )
    mass = np.full(len(x), 2.5 * math.pi * a**2)
    for q in (0.5, 50.0):  # Re ~ 1e-3 (Darcy) and ~ 0.5 (the inertial term counts)
        coupling.flux = q
        f = coupling.forces(x, np.zeros_like(x), mass, np.full(len(x), a))
        sol = coupling.last
        drop = -float(np.sum(sol.dpdy * dy))
        want = BED_GRADIENTS[law](phi, q, 2 * a, AIR_MU, AIR_RHO) * height
        assert np.allclose(sol.phi, phi, rtol=1e-12)
        assert drop == pytest.approx(want, rel=1e-9)
        assert f[:, 1].sum() == pytest.approx(drop * width, rel=1e-9)  # the bed holds it
        assert abs(f[:, 0].sum()) < 1e-12 * abs(f[:, 1].sum())


def test_happel_against_the_dilute_array_expansion_and_gebart():
    """Happel's cell model against independent results: Sangani & Acrivos's (1982)
    square-array expansion K/a^2 = (-ln phi - 1.476 + 2 phi - 1.774 phi^2) / (8 phi), which
    it exceeds by 14-31 % at 0.01 <= phi <= 0.1 (a cell model's log constant is -1, the
    square array's -1.476); and Gebart's hexagonal law, which it exceeds by a factor
    1.42-1.44 over 0.3 <= phi <= 0.6 (docs/gas.md: the two bracket the arrays)."""
    from granwaves.gas.drag import gebart_permeability

    for phi, lo, hi in ((0.01, 1.12, 1.17), (0.05, 1.21, 1.27), (0.1, 1.28, 1.34)):
        sa = (-math.log(phi) - 1.476 + 2 * phi - 1.774 * phi**2) / (8 * phi)
        assert lo < happel_permeability(phi, 1.0) / sa < hi
    for phi in (0.3, 0.45, 0.6):
        ratio = happel_permeability(phi, 1.0) / gebart_permeability(phi, 1.0)
        assert 1.40 < ratio < 1.46


def test_ergun_tends_to_kozeny_carman_at_low_reynolds():
    """Ergun's viscous term is Kozeny-Carman with 150 for 180 (the fixed bed of spheres):
    the ratio 5/6 at Re -> 0, the inertial term adding 1.75 Re / (150 phi) after."""
    phi, d = 0.6, 0.1
    for us in (1e-4, 10.0):
        extra = 1.75 * AIR_RHO * us * d / (150 * AIR_MU * phi)
        ratio = ergun_gradient(phi, us, d, AIR_MU, AIR_RHO) / kozeny_carman_gradient(
            phi, us, d, AIR_MU
        )
        assert ratio == pytest.approx(150 / 180 * (1 + extra), rel=1e-6)


def _terminal_velocity_dem(
    mu: float, rho: float, a: float, steps: int, dt: float, interval: int = 1
) -> float:
    """One disc (cylinder of unit length, density 1) falling from rest through gas at rest
    in a wide tube closed to the gas below (imposed flux 0), the gas evaluated every
    ``interval`` steps: the reference DEM's speed after ``steps``."""
    width = length = 50.0
    coupling = GasCoupling(
        edges=np.array([0.0, length]),
        volume=np.array([width * length]),
        wall_shear=np.array([12.0 / width**2]),
        periodic=True,
        mu=mu,
        rho=rho,
        law="happel",
        grain_density=1.0,
        gravity=981.0,
        flux=0.0,
    )
    contact = map_to_lammps(ContactLaw(1e6, 1e4, 500.0, 500.0, 0.0), a / 2)
    dem = ReferenceDEM(
        np.array([[width / 2, length / 2]]),
        np.zeros((1, 2)),
        np.array([a]),
        pair_contact=contact,
        dt=dt,
        gravity=981.0,
        periodic_length=length,
        external_force=HeldForce(coupling, interval, dt),
    )
    dem.run(steps)
    return -float(dem.velocities[0, 1])


def test_terminal_velocity_of_one_disc_low_reynolds_is_lamb():
    """At Re = 0.2 the DEM's terminal speed is the isolated-cylinder law's (Sucker-Brauer,
    solved here) to 1e-4 and Lamb's Oseen drag (the 2-d Stokes law) to 5 %."""
    mu, rho, a = 0.095, 1.0e-3, 0.1
    weight = (1.0 - rho) * math.pi * a * a * 981.0
    u = _terminal_velocity_dem(mu, rho, a, steps=2000, dt=5e-4)  # 10 relaxation times

    def sb(u):
        re = rho * u * 2 * a / mu
        return 0.5 * rho * u * u * 2 * a * sucker_brauer_cd(re) - weight

    want = brentq(sb, 1e-3, 1e4, xtol=1e-12)
    assert 0.1 < rho * want * 2 * a / mu < 0.3
    assert u == pytest.approx(want, rel=1e-4)
    lamb = brentq(lambda u: lamb_drag_per_length(mu, rho, u, 2 * a) - weight, 1e-3, 300.0)
    assert u == pytest.approx(lamb, rel=0.05)


def test_terminal_velocity_of_one_disc_in_air():
    """The paper's disc (r = 0.1 cm, density 1) in air: 494 cm/s at Re = 655, the
    Sucker-Brauer speed to 1e-4 (inertial drag: Lamb's creeping-flow law does not apply)."""
    a = 0.1
    u = _terminal_velocity_dem(AIR_MU, AIR_RHO, a, steps=4000, dt=2e-3)  # 8 s, ~ 20 tau
    weight = (1.0 - AIR_RHO) * math.pi * a * a * 981.0

    def sb(u):
        return 0.5 * AIR_RHO * u * u * 2 * a * sucker_brauer_cd(AIR_RHO * u * 2 * a / AIR_MU)

    want = brentq(lambda u: sb(u) - weight, 1.0, 1e5, xtol=1e-12)
    assert 300 < AIR_RHO * want * 2 * a / AIR_MU < 1000
    assert u == pytest.approx(want, rel=1e-4)


def test_held_drag_converges_at_first_order_in_the_coupling_interval():
    """The paper's disc falling from rest in air for 0.5 s (one relaxation time u_t / g):
    the DEM's speed against the equation of motion with Sucker-Brauer's drag integrated
    independently (scipy, 1e-11). Holding the force over N steps is a first-order error
    in N dt: 10 times smaller at N = 10 than at N = 100 (0.1 s); at N = 1 the DEM's own."""
    from scipy.integrate import solve_ivp

    a, dt, steps = 0.1, 1.0e-3, 500
    mass = math.pi * a * a
    weight = (1.0 - AIR_RHO) * mass * 981.0

    def rate(_t, u):  # u: the fall speed
        drag = 0.5 * AIR_RHO * u * u * 2 * a * sucker_brauer_cd(AIR_RHO * u * 2 * a / AIR_MU)
        return (weight - drag) / mass

    sol = solve_ivp(rate, (0.0, steps * dt), [1e-9], method="DOP853", rtol=1e-11, atol=1e-11)
    want = float(sol.y[0, -1])
    err = {
        n: abs(_terminal_velocity_dem(AIR_MU, AIR_RHO, a, steps, dt, n) / want - 1.0)
        for n in (100, 10, 1)
    }
    assert 200.0 < want < 400.0  # well short of the terminal 494 cm/s
    assert 1e-2 < err[100] < 0.1, err
    assert 6.0 < err[100] / err[10] < 15.0
    assert err[1] < err[10] / 5.0, err


def _settling_speed(law: str, phi: float, d: float, mu: float, rho: float, dim: int) -> float:
    """Speed of a uniform suspension at solid fraction phi settling in a vessel closed to
    the gas below (q = 0), from the column's forces: the speed at which they balance the
    grains' weight."""
    volume = math.pi * d * d / 4 if dim == 2 else math.pi * d**3 / 6
    n, rho_p, g = 40, 2.5, 981.0
    cells = Cells(np.array([1.0]), np.array([n * volume / phi]), np.array([0.0]))

    def net(u):
        v = np.full(n, u)
        sol = solve_column(
            cells, np.zeros(n, int), np.full(n, volume), np.full(n, d), v,
            DRAG_LAWS[law][0], mu, rho, flux=0.0,
        )  # fmt: skip
        f = sol.c * (sol.u_g[0] - v) + volume * (rho * g - sol.dpdy[0]) - rho_p * volume * g
        return float(f.mean())

    return -brentq(net, -1e7, -1e-14, xtol=1e-16, rtol=1e-13)


def test_hindered_settling_of_spheres_is_richardson_zaki():
    """Di Felice's spheres at Re_t ~ 1e-3: u / u_t = (1 - phi)^n with n = 4.65 +- 0.1
    (Richardson & Zaki 1954) at every phi from 0.05 to 0.5."""
    d, mu, rho = 0.01, 1.0, 1.0
    u_t = _settling_speed("di_felice", 1e-7, d, mu, rho, 3)
    assert rho * u_t * d / mu < 1e-2
    for phi in (0.05, 0.2, 0.35, 0.5):
        n = math.log(_settling_speed("di_felice", phi, d, mu, rho, 3) / u_t) / math.log(1 - phi)
        assert n == pytest.approx(4.65, abs=0.1)


def test_hindered_settling_of_discs_is_steeper_than_any_power():
    """Discs (Happel's arrays): no Richardson-Zaki power law. The isolated cylinder's drag
    vanishes logarithmically at Re -> 0 (Stokes's paradox) while the array's does not, so
    the apparent exponent falls with phi; at Re_t = 5e-3 it is 21.6, 9.9 and 7.1 at phi =
    0.1, 0.3 and 0.5 (docs/gas.md)."""
    d, mu, rho = 0.02, 1.0, 1.0
    u_t = _settling_speed("happel", 1e-7, d, mu, rho, 2)
    ns = [
        math.log(_settling_speed("happel", phi, d, mu, rho, 2) / u_t) / math.log(1 - phi)
        for phi in (0.1, 0.3, 0.5)
    ]
    assert ns[0] > 10 and 5 < ns[2] < 8
    assert ns[0] > ns[1] > ns[2]


def test_the_loop_gas_exchanges_no_net_momentum_with_the_grains():
    """Periodic loop, no wall shear: the reduced pressure returns to itself, so the drag
    and pressure forces on all grains add up to their buoyancy alone (the gas, without
    inertia, can only move momentum between dense and dilute cells); with wall shear
    the rest is the shear on the gas."""
    rng = np.random.default_rng(3)
    n, width, length = 120, 1.0, 15.0
    y = np.concatenate([rng.uniform(2, 6, 80), rng.uniform(0, length, 40)])
    x = np.column_stack((rng.uniform(0.1, 0.9, n), y))
    v = np.column_stack((rng.normal(0, 5, n), np.where(y < 6.5, -20.0, -150.0)))
    radius = np.full(n, 0.1)
    mass = math.pi * radius**2
    edges = np.arange(0.0, length + 1e-9, 1.0)
    for shear in (0.0, 12.0):
        coupling = GasCoupling(
            edges, np.full(15, width), np.full(15, shear), True, AIR_MU, AIR_RHO, "happel",
            1.0, 981.0,
        )  # fmt: skip
        f = coupling.forces(x, v, mass, radius)
        sol = coupling.last
        buoyancy = float(np.sum(mass)) * AIR_RHO * 981.0
        wall = float(np.sum(shear * AIR_MU * sol.u_g * (1 - sol.phi) * width))
        assert abs(float(np.sum(sol.dpdy))) < 1e-9 * np.max(np.abs(sol.dpdy))
        assert f[:, 1].sum() == pytest.approx(buoyancy - wall, rel=1e-8, abs=1e-9)
        assert -150.0 < sol.q < -20.0  # the gas goes down, between the block and the rain


def test_a_sealed_bottom_makes_the_gas_carry_the_weight_through_the_pressure():
    """gas.bottom = "sealed" (the tube drains into a vessel sealed to the gas): no net
    volume crosses a section (q = 0), the gas the falling grains displace goes up through
    them, and the gas's forces on all grains add up to the reduced pressure's rise from top
    to bottom times the section, plus buoyancy less the walls' shear (the balance of the
    gas without inertia). The same grains in the open tube get only the buoyancy."""
    from granwaves import scenario
    from granwaves.gas.coupling import coupling_for
    from granwaves.model import ScenarioModel

    rng = np.random.default_rng(5)
    n, length, width = 150, 15.0, 1.0
    x = np.column_stack((rng.uniform(0.1, 0.9, n), rng.uniform(0.0, length, n)))
    v = np.column_stack((rng.normal(0, 5, n), rng.normal(-60.0, 10.0, n)))
    radius = np.full(n, 0.1)
    mass = math.pi * radius**2
    total = {}
    for bottom in ("open", "sealed"):
        spec = scenario.load(None, ["gas.enabled=true", f'gas.bottom="{bottom}"'])
        coupling = coupling_for(ScenarioModel.from_spec(spec))
        f = coupling.forces(x, v, mass, radius)
        sol = coupling.last
        rise = -float(np.sum(sol.dpdy * np.diff(coupling.edges)))  # p'(bottom) - p'(top)
        wall = float(np.sum(coupling.wall_shear * AIR_MU * sol.u_g * (1 - sol.phi) * width))
        buoyancy = float(np.sum(mass)) * AIR_RHO * 981.0
        assert f[:, 1].sum() == pytest.approx(rise * width + buoyancy - wall, rel=1e-8)
        total[bottom] = (f[:, 1].sum(), sol.q, rise)
    assert total["sealed"][1] == 0.0 and total["open"][1] < -20.0
    assert abs(total["open"][2]) < 1e-9 * total["sealed"][2]
    # sealed: the gas holds up a part of the weight that grows with the grains' speed
    assert 0.05 < total["sealed"][0] / (float(np.sum(mass)) * 981.0) < 1.0


@pytest.mark.parametrize("law", ["happel", "gebart", "ergun"])
def test_per_cell_drag_sums_are_the_grain_by_grain_sums(law):
    """The column's per-cell drag (granwaves.gas.cell_drag: dense cells summed once per
    evaluation) is the grain-by-grain sum at any slip, dense and dilute cells alike."""
    from granwaves.gas.cell_drag import CellDrag, GrainDrag

    rng = np.random.default_rng(7)
    nc, n = 6, 120
    k = rng.integers(0, nc, n)
    d = rng.uniform(0.15, 0.25, n)
    volume = math.pi * d**2 / 4
    phi = np.array([0.05, 0.15, 0.25, 0.45, 0.7, 0.85])  # three dilute, three dense
    w = rng.normal(0.0, 20.0, n)
    bed = DRAG_LAWS[law][0]
    fast = CellDrag(bed, phi, k, d, volume, w, AIR_MU, AIR_RHO, nc)
    slow = GrainDrag(bed, phi, k, d, volume, w, AIR_MU, AIR_RHO, nc)
    for s in (rng.normal(0.0, 50.0, nc), np.zeros(nc), np.full(nc, -3e3)):
        np.testing.assert_allclose(fast.grain_c(s), slow.grain_c(s), rtol=1e-12)
        scale = np.abs(slow.c_of(s[k]) * (s[k] + w)).max()
        np.testing.assert_allclose(fast.drag(s), slow.drag(s), rtol=1e-11, atol=1e-13 * scale)
