"""The paper's tangential law (eq. eq:fshear: total shear displacement, spring never
truncated) in the reference DEM, against a hand-integrated contact that slides, sticks
and reverses; LAMMPS and LIGGGHTS refuse it naming the key (issue 21)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import granwaves

from granwaves.contact import ContactLaw, map_to_lammps
from granwaves.dem import ReferenceDEM

R, RHO, MU, KT, GAMMA_T, F_N = 0.1, 1.0, 0.5, 1.0e4, 50.0, 100.0
KN_WALL = 5.0e6
PERIOD = 0.02  # s: the tangential drive A sin(2 pi t / T)
AMPLITUDE = 2.0 * MU * F_N  # twice the Coulomb limit: slides both ways, sticks between
DT = 2e-6


def _drive(t: float) -> float:
    return AMPLITUDE * math.sin(2.0 * math.pi * t / PERIOD)


def _dem(law: str) -> tuple[ReferenceDEM, float]:
    """One disc pressed on the wall x = 0 by F_N at its equilibrium overlap, driven along y."""
    wall = map_to_lammps(ContactLaw(KN_WALL, KT, 500.0, GAMMA_T, MU), r_ref=R)
    pair = map_to_lammps(ContactLaw(1e6, KT, 500.0, GAMMA_T, MU), r_ref=R / 2)
    delta0 = (F_N / (wall.k_N * math.sqrt(R))) ** (2.0 / 3.0)  # F_n = k_N sqrt(r) delta^1.5
    x = np.array([[R - delta0, 1.0]])

    def force(dem):
        return np.array([[-F_N, _drive(dem.time)]])

    dem = ReferenceDEM(
        x,
        np.zeros((1, 2)),
        np.array([R]),
        pair_contact=pair,
        wall_contact=wall,
        width=5.0,
        dt=DT,
        density=RHO,
        external_force=force,
        tangential=(law, law),
    )
    return dem, delta0


def _hand_integrated(t_end: float, dt: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """RK4 of m y'' = f(t) - gamma_t m y' - sign(s) min(k_t |s|, mu F_N), s = y - y0 (the
    total shear displacement, never truncated): the paper's eq. eq:fshear by hand."""
    m = RHO * math.pi * R * R

    def rhs(t, s, v):
        spring = math.copysign(min(KT * abs(s), MU * F_N), s) if s != 0 else 0.0
        return v, (_drive(t) - GAMMA_T * m * v - spring) / m

    n = int(round(t_end / dt))
    s, v, out_t, out_s = 0.0, 0.0, [0.0], [0.0]
    for k in range(n):
        t = k * dt
        k1 = rhs(t, s, v)
        k2 = rhs(t + dt / 2, s + dt / 2 * k1[0], v + dt / 2 * k1[1])
        k3 = rhs(t + dt / 2, s + dt / 2 * k2[0], v + dt / 2 * k2[1])
        k4 = rhs(t + dt, s + dt * k3[0], v + dt * k3[1])
        s += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out_t.append((k + 1) * dt)
        out_s.append(s)
    return np.array(out_t), np.array(out_s)


def _trajectory(law: str, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    dem, _ = _dem(law)
    y0 = float(dem.positions[0, 1])
    ts, ys = [0.0], [0.0]

    def record(d):
        ts.append(d.time)
        ys.append(float(d.positions[0, 1]) - y0)

    dem.run(int(round(t_end / DT)), callback=record, every=25)
    return np.array(ts), np.array(ys)


def test_paper_law_matches_the_hand_integrated_slide_stick_reverse():
    t_end = 1.5 * PERIOD
    t, y = _trajectory("paper", t_end)
    th, sh = _hand_integrated(t_end)
    expected = np.interp(t, th, sh)
    scale = float(np.max(np.abs(sh)))
    # the contact slid forward, stuck and came back: a reversal, far past the spring's reach
    assert scale > 10 * MU * F_N / KT
    assert np.min(sh) < 0.5 * np.max(sh)
    assert np.max(np.abs(y - expected)) < 2e-3 * scale


def test_lammps_law_differs_after_the_reversal():
    """LAMMPS's spring is truncated at the Coulomb limit: after a slide it re-sticks where
    it is, so the reversal differs from the paper's (same start, same drive)."""
    t_end = 1.5 * PERIOD
    _, y_paper = _trajectory("paper", t_end)
    _, y_lammps = _trajectory("lammps", t_end)
    scale = float(np.max(np.abs(y_paper)))
    first = len(y_paper) // 4  # before the first turn both slide the same way alike
    assert np.max(np.abs(y_paper[:first] - y_lammps[:first])) < 0.05 * scale
    assert np.max(np.abs(y_paper - y_lammps)) > 0.05 * scale


@pytest.mark.parametrize("key", ["contact.tangential", "wall.tangential"])
def test_lammps_refuses_the_paper_law_naming_the_key(tmp_path, tube_spec_file, key):
    proc = granwaves(
        "run", tube_spec_file, "-o", tmp_path / "run", "--set", f'{key}="paper"', "--quiet"
    )
    assert proc.returncode == 2
    assert key in proc.stderr and "Traceback" not in proc.stderr
