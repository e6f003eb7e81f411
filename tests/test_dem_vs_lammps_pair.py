"""The numpy DEM against LAMMPS itself (Python module), number for number.

Each case builds the same system in a LAMMPS session (``LammpsSession`` of
:mod:`granwaves.engines.lammps_engine`: ``pair_style granular`` / ``fix wall/gran`` /
``fix wall/gran/region`` with the words of :meth:`LammpsContact.lammps_args`, ``fix nve``,
``fix gravity``, ``fix enforce2d``) with positions and velocities written into LAMMPS's
own arrays (no text rounding), runs both, and compares per particle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from granwaves.dem import ReferenceDEM, hopper_walls
from granwaves.dem.scenarios import paper_contacts
from granwaves.dem.state import gaussian_radii, spread_without_overlap
from granwaves.engines.lammps_session import LammpsSession
from granwaves.geometry import disc_mass


def _lammps_session(
    tmp_path, x, v, r, pair, dt, *, xbox, ybox, periodic_y, wall=None, walls_cmd=(), gravity=0.0
) -> LammpsSession:
    """A 2-d granular LAMMPS session holding discs with exact coordinates (written into
    LAMMPS's own arrays), the pair model, the walls, ``fix nve`` and gravity."""
    yb = "p" if periodic_y else "f"
    cmds = [
        "units cgs",
        "dimension 2",
        "atom_style sphere",
        f"boundary f {yb} p",
        "atom_modify map array sort 0 0.0",
        "comm_modify vel yes",
        f"region box block {xbox[0]!r} {xbox[1]!r} {ybox[0]!r} {ybox[1]!r} -0.5 0.5",
        "create_box 1 box",
    ]
    cmds += [f"create_atoms 1 single {float(p[0])!r} {float(p[1])!r} 0.0 units box" for p in x]
    cmds += [f"set atom {k + 1} diameter {float(2 * rk)!r}" for k, rk in enumerate(r)]
    cmds += [
        "set group all density/disc 1.0",
        "pair_style granular",
        f"pair_coeff * * {pair.lammps_args()}",
    ]
    cmds += [c.format(wall=wall.lammps_args() if wall else "") for c in walls_cmd]
    cmds += ["fix integrate all nve"]
    session = LammpsSession(tmp_path, "\n".join(cmds), log_file="none")
    session.set_atoms("x", x)
    session.set_atoms("v", v)
    finish = [f"fix gravity all gravity {gravity!r} vector 0 -1 0"] if gravity else []
    finish += [
        "fix plane all enforce2d",
        "neighbor 0.1 bin",
        "neigh_modify delay 0 every 1 check yes",
        f"timestep {dt!r}",
    ]
    session.command("\n".join(finish))
    return session


def _rel(a, b, length=None):
    d = a - b
    if length is not None:
        d[:, 1] -= length * np.round(d[:, 1] / length)
    return np.abs(d).max() / np.abs(b).max()


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_pair_collision_matches_lammps(mu, tmp_path):
    pair, _ = paper_contacts(mu=mu)
    r = np.array([0.1, 0.12])
    x = np.array([[0.0, 0.0], [0.2205, 0.08]])  # oblique, with sliding (mu > 0)
    v = np.array([[60.0, 5.0], [-40.0, -20.0]])
    dt, steps = 1e-6, 2000
    lmp = _lammps_session(
        tmp_path, x, v, r, pair, dt, xbox=(-5.0, 5.0), ybox=(-5.0, 5.0), periodic_y=False
    )
    mass = lmp.atoms("rmass")
    np.testing.assert_allclose(mass, disc_mass(r, 1.0), rtol=1e-15)
    lmp.command(f"run {steps}")
    xl, vl = lmp.atoms("x"), lmp.atoms("v")
    lmp.close()
    dem = ReferenceDEM(x, v, r, pair_contact=pair, dt=dt)
    dem.run(steps)
    assert np.abs(vl - v).max() > 50.0  # a real collision happened
    assert _rel(dem.positions, xl) < 1e-10
    assert _rel(dem.velocities, vl) < 1e-10


def _tube(n, length, seed):
    rng = np.random.default_rng(seed)
    r = gaussian_radii(n, 0.1, 0.02, rng)
    x = spread_without_overlap(r, 1.0, length, rng)
    v = rng.normal(0.0, 40.0, (n, 2))
    return x, v, r


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_tube_matches_lammps(mu, tmp_path):
    """Tube walls (fix wall/gran xplane 0 W contacts), gravity, y periodic."""
    length, steps = 5.0, 400
    x, v, r = _tube(70, length, seed=7)
    pair, wall = paper_contacts(mu=mu)
    walls_cmd = ["fix walls all wall/gran granular {wall} xplane 0.0 1.0 contacts"]
    lmp = _lammps_session(
        tmp_path,
        x,
        v,
        r,
        pair,
        5e-5,
        xbox=(0.0, 1.0),
        ybox=(0.0, length),
        periodic_y=True,
        wall=wall,
        walls_cmd=walls_cmd,
        gravity=981.0,
    )
    lmp.command(f"run {steps}")
    xl, vl, contacts = lmp.atoms("x"), lmp.atoms("v"), lmp.fix_array("walls")
    lmp.close()
    dem = ReferenceDEM(
        x,
        v,
        r,
        pair_contact=pair,
        wall_contact=wall,
        width=1.0,
        periodic_length=length,
        gravity=981.0,
        dt=5e-5,
    )
    dem.run(steps)
    assert contacts[:, 0].sum() >= 2  # discs are on the walls at the end
    assert _rel(dem.positions, xl, length) < 1e-10
    assert _rel(dem.velocities, vl) < 1e-10
    np.testing.assert_array_equal(dem.wall_forces != 0.0, contacts[:, 1:3] != 0.0)
    assert np.abs(dem.wall_forces - contacts[:, 1:3]).max() < 1e-10 * np.abs(contacts).max()


def test_repeated_runs_match_lammps(tmp_path):
    """Every LAMMPS ``run`` starts with a setup (forces without history update): so
    does every :meth:`ReferenceDEM.run`."""
    length = 5.0
    x, v, r = _tube(70, length, seed=9)
    pair, wall = paper_contacts(mu=0.5)
    walls_cmd = ["fix walls all wall/gran granular {wall} xplane 0.0 1.0"]
    lmp = _lammps_session(
        tmp_path,
        x,
        v,
        r,
        pair,
        5e-5,
        xbox=(0.0, 1.0),
        ybox=(0.0, length),
        periodic_y=True,
        wall=wall,
        walls_cmd=walls_cmd,
        gravity=981.0,
    )
    dem = ReferenceDEM(
        x,
        v,
        r,
        pair_contact=pair,
        wall_contact=wall,
        width=1.0,
        periodic_length=length,
        gravity=981.0,
        dt=5e-5,
    )
    for _ in range(4):
        lmp.command("run 100")
        dem.run(100)
    xl, vl = lmp.atoms("x"), lmp.atoms("v")
    lmp.close()
    assert _rel(dem.positions, xl, length) < 1e-10
    assert _rel(dem.velocities, vl) < 1e-10


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_hopper_region_walls_match_lammps(mu, tmp_path):
    """Inclined walls as the intersection of two plane regions (fix wall/gran/region)."""
    w0, theta, length, n = 0.6, 15.0, 4.0, 40
    t = math.radians(theta)
    rng = np.random.default_rng(2)
    r = gaussian_radii(n, 0.1, 0.02, rng)
    x = []
    y = 0.15
    while len(x) < n:  # rows filling the hopper from the bottom
        left = -y * math.tan(t)
        for c in range(int((w0 + 2 * y * math.tan(t) - 0.1) / 0.33)):
            if len(x) < n:
                x.append([left + 0.17 + 0.33 * c, y])
        y += 0.33
    x = np.array(x)
    v = rng.normal(0.0, 10.0, (n, 2))
    v[:, 1] = -np.abs(v[:, 1])  # nothing leaves through the top into the narrow bottom
    pair, wall = paper_contacts(mu=mu)
    c, s = math.cos(t), math.sin(t)
    walls_cmd = [
        f"region left plane 0 0 0 {c!r} {s!r} 0 side in",
        f"region right plane {w0!r} 0 0 {-c!r} {s!r} 0 side in",
        "region hopper intersect 2 left right",
        "fix hw all wall/gran/region granular {wall} region hopper contacts",
    ]
    xbox = (-length * math.tan(t) - 1.0, w0 + length * math.tan(t) + 1.0)
    lmp = _lammps_session(
        tmp_path,
        x,
        v,
        r,
        pair,
        5e-5,
        xbox=xbox,
        ybox=(0.0, length),
        periodic_y=True,
        wall=wall,
        walls_cmd=walls_cmd,
        gravity=981.0,
    )
    lmp.command("run 1500")
    xl, vl, contacts = lmp.atoms("x"), lmp.atoms("v"), lmp.fix_array("hw")
    lmp.close()
    dem = ReferenceDEM(
        x,
        v,
        r,
        pair_contact=pair,
        wall_contact=wall,
        walls=hopper_walls(w0, theta),
        periodic_length=length,
        gravity=981.0,
        dt=5e-5,
    )
    dem.run(1500)
    assert contacts[:, 0].sum() >= 2
    assert _rel(dem.positions, xl, length) < 1e-10
    assert _rel(dem.velocities, vl) < 1e-10
    assert np.abs(dem.wall_forces - contacts[:, 1:3]).max() < 1e-8 * np.abs(contacts).max()


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_open_bottom_matches_lammps(mu, tmp_path):
    """Open boundary: y fixed in LAMMPS (``boundary f f p``, ``thermo_modify lost ignore``)
    loses discs below y = 0 when it re-neighbours; ``outflow_below = 0`` does the same.
    The lowest disc has the highest id: histories must survive its removal."""
    length = 4.0
    x, v, r = _tube(50, length, seed=5)
    order = np.argsort(-x[:, 1])
    x, v, r = x[order], v[order], r[order]
    v[:, 1] = -np.abs(v[:, 1])
    pair, wall = paper_contacts(mu=mu)
    walls_cmd = ["fix walls all wall/gran granular {wall} xplane 0.0 1.0"]
    lmp = _lammps_session(
        tmp_path,
        x,
        v,
        r,
        pair,
        5e-5,
        xbox=(0.0, 1.0),
        ybox=(0.0, length),
        periodic_y=False,
        wall=wall,
        walls_cmd=walls_cmd,
        gravity=981.0,
    )
    lmp.command("thermo_modify lost ignore")
    dem = ReferenceDEM(
        x,
        v,
        r,
        pair_contact=pair,
        wall_contact=wall,
        width=1.0,
        outflow_below=0.0,
        gravity=981.0,
        dt=5e-5,
    )
    counts = []
    for _ in range(3):
        lmp.command("run 600")
        dem.run(600)
        ids = lmp.snapshot().ids
        np.testing.assert_array_equal(dem.ids, ids)
        counts.append(dem.n)
        assert _rel(dem.positions, lmp.atoms("x")) < 1e-10
        assert _rel(dem.velocities, lmp.atoms("v")) < 1e-10
    lmp.close()
    assert counts[0] > counts[-1] > 0  # discs flowed out, some are still inside
    removed = np.concatenate([ids for _, ids in dem.removed])
    assert len(removed) == 50 - counts[-1] and len(set(removed)) == len(removed)
    assert dem.removed[0][1][0] == 50
