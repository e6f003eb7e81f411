"""``run.rotation = true`` with the paper's law: a disc spins with a disc's inertia.

A disc pressed on the wall x = 0 (``fix addforce``, gravity off), launched along it at v0
without spin, slides until wall friction has spun it up to rolling. Its angular momentum
about the contact line is conserved, so it rolls at ``v0 / (1 + I / (m r^2))``: 2/3 v0 for a
disc (I = m r^2 / 2, ``fix nve/sphere disc``), 5/7 v0 for a sphere's inertia.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from granwaves.engines.lammps_engine import LammpsEngine
from granwaves.model import ScenarioModel
from granwaves.packing import Packing
from granwaves.scenario import load

R, V0, MU, LOAD_G = 0.1, 10.0, 0.3, 981.0


def _rolling_speed(mass: str, tmp_path) -> float:
    spec = load(
        None,
        [
            "particles.count=1",
            f"particles.radius_mean={R}",
            "particles.radius_sd=0.0",
            f'particles.mass="{mass}"',
            "geometry.length=2.0",
            "run.gravity=0.0",
            "run.rotation=true",
            f"wall.mu={MU}",
            "run.dump=false",
            "run.steps=1000",
        ],
    )
    scenario = ScenarioModel.from_spec(spec)
    load_force = scenario.particles.mean_mass * LOAD_G
    start = Packing(
        x=np.array([[R * 0.999, 1.0]]),
        v=np.array([[0.0, -V0]]),
        radius=np.array([R]),
        density=scenario.particles.density,
        mass_convention=mass,
    )
    extra = (f"fix load all addforce {-load_force!r} 0.0 0.0",)
    with LammpsEngine().open(scenario, start, tmp_path / mass, extra) as session:
        session.advance(1000)  # 0.05 s: ~4 slip times (v0 / (3 mu g) = 0.011 s)
        vy = float(session.atoms("v")[0, 1])
        spin = float(np.asarray(session.lmp.numpy.extract_atom("omega"))[0, 2]) * R
    assert vy == pytest.approx(spin, abs=1e-3 * V0)  # rolling, not sliding
    deck = LammpsEngine().deck(scenario, start).input_text
    assert ("nve/sphere disc" in deck) == (mass == "disc")
    return -vy


def test_the_paper_laws_disc_rolls_at_two_thirds_of_its_launch_speed(tmp_path):
    assert _rolling_speed("disc", tmp_path) == pytest.approx(2.0 / 3.0 * V0, rel=2e-3)


def test_sphere_masses_roll_at_five_sevenths(tmp_path):
    assert _rolling_speed("sphere", tmp_path) == pytest.approx(5.0 / 7.0 * V0, rel=2e-3)
    assert math.isclose(5.0 / 7.0, 1.0 / (1.0 + 0.4))
