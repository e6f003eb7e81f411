"""Validation cases of the Hertz-Mindlin material law (contact.model = "hertz_mindlin",
:mod:`granwaves.material_law`), LAMMPS against answers known without it.

* :func:`collision`: two equal grains head on (``pair``) or one onto the side wall x = 0
  (``wall``), no gravity, through ``granwaves run`` (the deck's own words): the measured
  restitution, contact time and deepest overlap against the damped collision ODE
  (:meth:`~granwaves.material_law.HertzMindlin.collision`, DOP853); at e = 1 against
  Hertz's closed forms ``t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5)`` and
  ``delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)``.
* :func:`rolling`: a grain pressed on the wall x = 0 by a load m g (``fix addforce``,
  gravity off), launched along it at v0 with no spin. Coulomb friction mu m g slows it
  and spins it up until it rolls: at ``v0 / (1 + I / (m r^2))`` (sphere 5/7 v0, disc
  2/3 v0) after ``(v0 - v_roll) / (mu g)`` (sphere 2 v0 / (7 mu g), disc v0 / (3 mu g)).
  With rolling friction mu_r, the sds torque (at its cap ``mu_r m g r`` from the first
  steps) slows the spin-up, ``t_slip = v0 / (g (mu + (mu - mu_r) / k))``, k = I / (m r^2),
  and then the rolling grain at ``mu_r g / (1 + k)``.

Grains are glass beads by default (:data:`GLASS`): E = 63 GPa, nu = 0.23, rho = 2.5 g/cm^3,
r = 0.1 cm; ``mass`` = "sphere" (I = 2/5 m r^2, fix nve/sphere) or "disc" (areal density
2.5 g/cm^2, I = m r^2 / 2, fix nve/sphere disc), both in the 2-d deck.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from granwaves.material_law import rolling_deceleration, rolling_speed, slip_time
from granwaves.model import ScenarioModel
from granwaves.rundir import DUMP_FILE
from granwaves.scenario import apply_sets
from granwaves.validate.common import (
    COLLISION_KEYS,
    collision_errors,
    collision_rows,
    collision_spec,
    load_spec,
    measure_collision,
    rel_error,
    run_engine,
    write_init_csv,
)

#: the material law's scenario keys of every case (glass beads)
GLASS = {"contact.model": '"hertz_mindlin"', "particles.density": "2.5"}
RADIUS = 0.1
#: collisions: steps per contact time, and the tolerance on restitution / contact time /
#: deepest overlap (velocity Verlet's error at 400 steps per contact is ~1e-5)
STEPS_PER_CONTACT = 400
COLLISION_TOL = 1.0e-3
#: e = 1, no friction: |1 - e| of an elastic collision (velocity Verlet's energy error
#: over one contact; measured 2e-11, the dump's 10 digits)
ELASTIC_TOL = 1.0e-6
#: rolling: time step, launch speed, friction, and the tolerance on v_roll, t_slip and the
#: decelerations (t_slip is sampled every 20 steps, 1e-3 of it)
ROLL_DT = 5.0e-7
ROLL_V0 = 10.0
ROLL_MU = 0.3
ROLL_G = 981.0
ROLL_TOL = 3.0e-3


def _law(mass: str, sets: dict[str, str]):
    spec = load_spec(
        [f"{k}={v}" for k, v in {**GLASS, "run.dt": "1e-8", **sets}.items()]
        + [f'particles.mass="{mass}"']
    )
    return spec, ScenarioModel.from_spec(spec)


def collision(
    workdir: Path,
    kind: str = "pair",
    mass: str = "sphere",
    restitution: float = 0.9,
    v_impact: float = 100.0,
    steps_per_contact: int = STEPS_PER_CONTACT,
    tol: float = COLLISION_TOL,
) -> dict:
    """A head-on collision of two glass grains (``pair``) or of one with the wall
    (``wall``) at ``v_impact``, LAMMPS against the material law's collision ODE."""
    t_start = time.perf_counter()
    key = "restitution" if kind == "pair" else "wall_restitution"
    sets = {f"material.{key}": repr(float(restitution)), "particles.radius_mean": repr(RADIUS)}
    _, base = _law(mass, sets)
    law = base.material_law
    m = base.particles.mean_mass
    m_eff, r_eff = (m / 2.0, RADIUS / 2.0) if kind == "pair" else (m, RADIUS)
    ref = law.collision(m_eff, r_eff, v_impact, wall=kind == "wall")
    dt = law.contact_time(m_eff, r_eff, v_impact) / steps_per_contact
    gap = 20 * dt * v_impact  # touch after 20 steps
    steps = math.ceil((gap / v_impact + 1.3 * ref.duration) / dt)
    work = Path(workdir) / f"material_{kind}_{mass}_{restitution:g}_{steps_per_contact}"
    work.mkdir(parents=True, exist_ok=True)
    csv = write_init_csv(work / "start.csv", collision_rows(kind, RADIUS, v_impact, gap))
    spec = collision_spec(csv, 2.0, RADIUS, dt, steps, mass)
    frictionless = "material.friction" if kind == "pair" else "material.wall_friction"
    sets = ['contact.model="hertz_mindlin"', "particles.density=2.5", f"{frictionless}=0.0"]
    apply_sets(spec, [*sets, f"material.{key}={float(restitution)!r}"])
    run_dir = run_engine(spec, work / "lammps", "lammps", "verlet")
    got = measure_collision(run_dir / DUMP_FILE, kind, RADIUS)
    want = {"restitution": ref.restitution, "contact_time": ref.duration}
    res = collision_errors(got, dt, {**want, "max_overlap": ref.max_overlap})
    errors = [res[f"{n}_rel_error"] for n in COLLISION_KEYS]
    hertz = {
        "contact_time": law.contact_time(m_eff, r_eff, v_impact),
        "max_overlap": law.max_overlap(m_eff, r_eff, v_impact),
    }
    elastic = restitution == 1.0
    passed = max(errors) <= tol and (not elastic or abs(1.0 - res["restitution"]) <= ELASTIC_TOL)
    return {
        "name": f"material_{'pair_collision' if kind == 'pair' else 'wall_bounce'}_{mass}"
        + ("_elastic" if elastic else ""),
        "passed": bool(passed),
        "what": (
            f"two glass {mass}s head on" if kind == "pair" else f"a glass {mass} onto the wall"
        )
        + f" at {v_impact:g} cm/s, e = {restitution:g}, Hertz-Mindlin (hertz/material, "
        "coeff_restitution) vs solve_ivp of its contact ODE",
        "tolerance": tol,
        "dt": dt,
        "impact_speed": v_impact,
        "reference": {
            "restitution": ref.restitution,
            "contact_time": ref.duration,
            "max_overlap": ref.max_overlap,
            "E_star": law.effective_modulus,
            "m_eff": m_eff,
            "r_eff": r_eff,
            "undamped_hertz": hertz,
        },
        "engines": {"lammps": res},
        "wall_s": time.perf_counter() - t_start,
    }


def rolling(
    workdir: Path,
    mass: str = "sphere",
    rolling_friction: float = 0.0,
    duration: float | None = None,
    tol: float = ROLL_TOL,
) -> dict:
    """A glass grain launched sliding along the wall x = 0 (see the module docstring)."""
    # lazy: granwaves.deck +33.1 ms, granwaves.engines.lammps_engine +77.9 ms,
    # granwaves.packing +6.82 ms at import (bench_imports.py)
    from granwaves.deck import build_deck
    from granwaves.engines.lammps_engine import LammpsEngine
    from granwaves.packing import Packing

    t_start = time.perf_counter()
    sets = {
        "particles.count": "1",
        "particles.radius_mean": repr(RADIUS),
        "particles.radius_sd": "0.0",
        "geometry.length": "2.0",
        "run.gravity": "0.0",
        "run.dt": repr(ROLL_DT),
        "run.dump": "false",
        "material.wall_friction": repr(ROLL_MU),
        "material.wall_rolling_friction": repr(float(rolling_friction)),
    }
    t_slip = slip_time(ROLL_V0, ROLL_MU, ROLL_G, mass, rolling_friction)
    duration = duration or (1.6 if rolling_friction == 0 else 4.0) * t_slip
    steps = math.ceil(duration / ROLL_DT)
    every = 20
    sets["run.steps"] = str(steps)
    sets["run.sample_every"] = str(every)
    _, scenario = _law(mass, sets)
    law = scenario.material_law
    m = scenario.particles.mean_mass
    load = m * ROLL_G
    delta = (load / (law.k_N * math.sqrt(RADIUS))) ** (2.0 / 3.0)  # at rest on the load
    start = Packing(
        x=np.array([[RADIUS - delta, 1.0]]),
        v=np.array([[0.0, -ROLL_V0]]),
        radius=np.array([RADIUS]),
        density=scenario.particles.density,
        mass_convention=mass,
    )
    deck = build_deck(scenario, start)
    t, vy, spin = [], [], []  # spin: omega_z r (rolling without slip: vy = omega_z r)
    workdir = Path(workdir) / f"material_rolling_{mass}_{rolling_friction:g}"
    workdir.mkdir(parents=True, exist_ok=True)
    extra = (f"fix load all addforce {-load!r} 0.0 0.0",)
    p = deck.model.particles
    begin = Packing(p.x, p.v, p.radius, p.density, p.mass_convention)
    with LammpsEngine().open(deck.model.scenario, begin, workdir, extra) as session:
        session.advance(0)
        while True:
            t.append(session.step * ROLL_DT)
            vy.append(float(session.atoms("v")[0, 1]))
            spin.append(float(np.asarray(session.lmp.numpy.extract_atom("omega"))[0, 2]) * RADIUS)
            if session.step >= steps:
                break
            session.advance(min(every, steps - session.step))
    t, speed, slip = np.array(t), -np.array(vy), np.array(vy) - np.array(spin)
    v_roll = rolling_speed(ROLL_V0, mass)
    a_slide = ROLL_MU * ROLL_G
    rolled = np.flatnonzero(np.abs(slip) < 1e-3 * ROLL_V0)
    t_end = float(t[rolled[0]]) if len(rolled) else math.inf
    sliding = (t > 0.1 * t_slip) & (t < 0.9 * t_slip)
    res = {
        "slip_time": t_end,
        "slip_time_rel_error": rel_error(t_end, t_slip),
        "sliding_deceleration": float(-np.polyfit(t[sliding], speed[sliding], 1)[0]),
    }
    res["sliding_deceleration_rel_error"] = rel_error(res["sliding_deceleration"], a_slide)
    after = t > 1.2 * t_slip
    hand = {"v0": ROLL_V0, "mu": ROLL_MU, "g": ROLL_G, "slip_time": t_slip, "v_roll": v_roll}
    hand["sliding_deceleration"] = a_slide
    errors = [res["slip_time_rel_error"], res["sliding_deceleration_rel_error"]]
    res["max_slip_after"] = float(np.abs(slip[after]).max() / ROLL_V0)
    if rolling_friction == 0:
        res["v_roll"] = float(np.mean(speed[after]))
        res["v_roll_rel_error"] = rel_error(res["v_roll"], v_roll)
        errors.append(res["v_roll_rel_error"])
    else:
        a_roll = rolling_deceleration(rolling_friction, ROLL_G, mass)
        hand["rolling_deceleration"] = a_roll
        res["rolling_deceleration"] = float(-np.polyfit(t[after], speed[after], 1)[0])
        res["rolling_deceleration_rel_error"] = rel_error(res["rolling_deceleration"], a_roll)
        errors.append(res["rolling_deceleration_rel_error"])
    ok = max(errors) <= tol and res["max_slip_after"] < 1e-2
    res["passed"] = bool(ok)
    shape = "5/7 v0" if mass == "sphere" else "2/3 v0"
    return {
        "name": f"material_rolling_{mass}" + ("_resisted" if rolling_friction else ""),
        "passed": bool(ok),
        "what": f"a glass {mass} launched sliding along the wall (mu = {ROLL_MU}) rolls at "
        + shape
        + (
            f", then slows under rolling friction mu_r = {rolling_friction:g}"
            if rolling_friction
            else ""
        ),
        "tolerance": tol,
        "dt": ROLL_DT,
        "duration": steps * ROLL_DT,
        "hand": hand,
        "engines": {"lammps": res},
        "wall_s": time.perf_counter() - t_start,
    }
