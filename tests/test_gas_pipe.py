"""The gas in the 3-d pipe (issue 27; docs/gas.md, "The pipe"): a glass bead falling in
air down the periodic pipe (LAMMPS, Di Felice's law: the only engine that runs 3-d) holds
the terminal speed the model's equations give, solved here independently: Di Felice's
(1994) correlation on the sphere, the gas's volume and momentum balances on the pipe's
slices (their volumes pi D^2 / 4 dy, the pipe's wall shear 32 mu / D^2) and the loop's
pressure condition."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

from granwaves.dumpbins import read_dump
from granwaves.validate import cases3d
from granwaves.validate.common import run_engine

AIR_MU, AIR_RHO, GLASS, G = 1.81e-4, 1.20e-3, 2.5, 981.0


def _di_felice_c(phi: float, slip: float, d: float) -> float:
    """Di Felice's c (g/s): C_D = (0.63 + 4.8 / sqrt Re)^2 on the isolated sphere, times
    (1 - phi)^(2 - chi) (his voidage function)."""
    eps = 1.0 - phi
    re = AIR_RHO * d * eps * abs(slip) / AIR_MU
    cd = (0.63 + 4.8 / math.sqrt(re)) ** 2
    chi = 3.7 - 0.65 * math.exp(-((1.5 - math.log10(re)) ** 2) / 2.0)
    return cd * AIR_RHO * math.pi * d * d / 8.0 * eps**2 * abs(slip) * eps ** (-chi)


def _bead(r: float, n_cells: int):
    """The bead's net force (dyn) and the loop's pressure change (dyn/cm^2) at velocity v and
    gas flux q: one slice holds the bead (phi = V / V_c), the others only gas (u_g = q,
    dp'/dy = -k mu q)."""
    d, volume = 2.0 * r, 4.0 / 3.0 * math.pi * r**3
    dy = cases3d.PIPE_LENGTH / n_cells
    v_cell = math.pi * cases3d.PIPE_DIAMETER**2 / 4.0 * dy
    k_w, phi = 32.0 / cases3d.PIPE_DIAMETER**2, volume / v_cell

    def balances(v: float, q: float) -> tuple[float, float]:
        u_g = (q - phi * v) / (1.0 - phi)
        slip = u_g - v
        drag = _di_felice_c(phi, slip, d) * slip
        dpdy = -drag / v_cell / (1.0 - phi) - k_w * AIR_MU * u_g
        loop = (n_cells - 1) * dy * (-k_w * AIR_MU * q) + dy * dpdy
        return drag + volume * (AIR_RHO * G - dpdy) - GLASS * volume * G, loop

    return balances, GLASS * volume * G, GLASS * volume * G / v_cell * dy


def _terminal(r: float, n_cells: int) -> tuple[float, float]:
    """(v, q): the bead's terminal velocity and the gas's volume flux."""
    balances, weight, dp = _bead(r, n_cells)

    def scaled(unknowns):
        force, loop = balances(*unknowns)
        return [force / weight, loop / dp]

    (v, q), info, _, msg = fsolve(scaled, [-500.0, 0.0], full_output=True, xtol=1e-13)
    assert np.max(np.abs(info["fvec"])) < 1e-12, msg
    return float(v), float(q)


def _acceleration(r: float, n_cells: int, v: float) -> float:
    """The bead's acceleration at velocity v, the gas's flux solved at it (cm/s^2)."""
    balances, weight, dp = _bead(r, n_cells)
    q = brentq(lambda q: balances(v, q)[1] / dp, 0.99 * v, 0.0, xtol=1e-12)
    return balances(v, q)[0] / (weight / G)


def test_a_glass_bead_in_air_keeps_the_pipes_terminal_speed(tmp_path):
    """A 1 mm glass bead started at the terminal velocity solved above (7.4 m/s, Re ~ 490)
    keeps it: over 400 steps its velocity changes by less than 1e-6 of g t. The control: a
    start 0.1 % too fast decelerates as the equations say (to 1 %), by 1.5e-3 g t."""
    r, dt, steps, n_cells = 0.05, 1.0e-5, 400, 4
    v_t, q = _terminal(r, n_cells)
    assert 600.0 < -v_t < 800.0 and 300 < AIR_RHO * 2 * r * -v_t / AIR_MU < 600
    # the bead drags the loop's air down (only the wall shear holds it back): q = -141 cm/s
    assert 0.0 > q > 0.5 * v_t
    change = {}
    for name, v0 in (("terminal", v_t), ("fast", 1.001 * v_t)):
        csv = tmp_path / f"{name}.csv"
        csv.write_text(f"x,y,z,vx,vy,vz,radius\n0.4,1.0,0.5,0.0,{v0!r},0.0,{r}\n")
        spec = cases3d.collision_spec3d(csv, r, dt, steps)
        spec["run"].update(gravity=G, sample_every=steps, bin_height=0.5)
        spec["particles"]["density"] = GLASS
        spec["gas"].update(
            enabled=True, viscosity=AIR_MU, density=AIR_RHO, drag="di_felice", coupling_interval=10
        )
        out = run_engine(spec, tmp_path / name, "lammps", "verlet")
        vy = read_dump(out / "dump.lammpstrj")["vy"][:, 0]
        change[name] = float(vy[-1] - vy[0])
    g_t = G * steps * dt
    assert abs(change["terminal"]) < 1e-6 * g_t, change
    want = _acceleration(r, n_cells, 1.001 * v_t) * steps * dt
    assert 1e-3 * g_t < want < 2e-3 * g_t
    assert change["fast"] == pytest.approx(want, rel=0.01), (change, want)
