"""The validation cases: one function each, returning ``{"name", "passed", ...figures}``.

Every case runs what ``granwaves run`` runs: the scenario schema, the packing, the deck
of :func:`granwaves.deck.build_deck` (so the contact words tested are the ones in
``lammps_templates/``), and both engines, through :func:`granwaves.runner.run_scenario`
(collisions, the tube) or in process on the same deck (friction, many-body:
:mod:`granwaves.validate.drivers`, for full-precision snapshots and an extra load).

References are independent of both engines: the contact ODE of the paper's law
(eq. ``eq:fnormal``) integrated by ``scipy.integrate.solve_ivp`` at rtol 1e-12 with the
paper's ``kn`` (not the mapped ``k_N``), Coulomb's limit and the spring by hand, and,
for the tube, each engine's own statistical error (block averages).
"""

from __future__ import annotations

import copy
import math
import time
from pathlib import Path

import numpy as np

from granwaves.model import ScenarioModel
from granwaves.model.schema import DEFAULT_MASS
from granwaves.rundir import DUMP_FILE
from granwaves.validate.common import COLLISION_KEYS, collision_errors, collision_rows
from granwaves.validate.common import collision_spec as _collision_spec
from granwaves.validate.common import load_spec as _load
from granwaves.validate.common import measure_collision as _measure
from granwaves.validate.common import rel_error as _rel
from granwaves.validate.common import run_engine as _run_engine
from granwaves.validate.common import with_run as _with
from granwaves.validate.common import write_init_csv as _write_csv

#: Collisions: restitution and contact time within this relative error at dt = 1e-6.
COLLISION_TOL = 1.0e-3
COLLISION_DT = 1.0e-6
#: Friction: forces, displacements, accelerations within this relative error by hand.
FRICTION_TOL = 1.0e-3
#: Many-body runs: per-disc agreement up to HORIZON_S of simulated time (2000 steps at
#: dt = 5e-5). Measured on the 30-disc tubes (seed 1): the engines are bit for bit equal
#: for 500 steps (mu = 0) and 16800 steps (mu = 0.5); then round-off (the order of the
#: force sums of discs with 3+ contacts) grows as exp(lambda t), lambda = 145 /s (mu = 0),
#: to saturation (~1 cm) by ~0.3 s. A seeded 1e-12 cm displacement grows at 111 /s
#: (mu = 0) and 66 /s (mu = 0.5). A divergence seeded at full double rounding (1e-16 of
#: ~1 cm, every disc, from step 1) would reach 1e-16 exp(lambda * 0.1 s) = 7e-12 cm at
#: the horizon with the seeded rate (2e-10 cm with 145 /s): the tolerance is a factor 5-150
#: above that worst case (each case checks it with its own seeded rate) and ~1e5 above
#: what is measured (1.5e-14 cm), while a 1 % error in k_N parts the engines by 7e-4 cm
#: within 200 steps, 0.4 cm at the horizon (tests/test_validate.py).
HORIZON_S = 0.1
POSITION_TOL = 1.0e-9  # cm
VELOCITY_TOL = 1.0e-7  # cm/s (velocities ~ 1e2 cm/s; contacts amplify dx by ~1/t_c)
SEED_CM = 1.0e-12  # displacement of one disc to measure the amplification (Lyapunov) rate
#: Tube statistics: two engines agree when |a - b| <= t * sqrt(se_a^2 + se_b^2) with
#: t the two-sided Student-t quantile of family-wise level FAMILY_ALPHA (Bonferroni over
#: the quantities of a group, df = blocks - 1).
FAMILY_ALPHA = 0.0027  # "3 sigma"
TRANSIENT_S = 0.5  # discarded start of a tube run (the flow overshoots and settles by ~0.3 s)
X_BINS = 10  # bins across the tube for the transverse density profile

ENGINES = {"lammps": ("lammps", "verlet"), "numpy": ("numpy", "verlet")}
GEAR = {"numpy-gear5": ("numpy", "gear5")}


# ---- helpers ---------------------------------------------------------------------


def _engine_set(gear: bool) -> dict[str, tuple[str, str]]:
    return {**ENGINES, **(GEAR if gear else {})}


# ---- two-body contacts against the contact ODE -------------------------------------


def collision(
    workdir: Path,
    kind: str = "pair",
    v_impact: float = 100.0,
    dt: float = COLLISION_DT,
    gear: bool = True,
    tol: float = COLLISION_TOL,
    labels: tuple[str, ...] | None = None,
    mass: str = DEFAULT_MASS,
) -> dict:
    """Head-on collision of two mean discs (``kind="pair"``) or a mean disc on a side wall
    (``"wall"``), no gravity, every engine (or those in ``labels``) against the contact
    ODE of the paper's law
    ``m_eff d'' = -kn d**1.5 - gamma_n m_eff d'`` (mean discs: R_eff = R_ref, so the
    mapped ``k_N sqrt(R_eff)`` must equal the paper's ``kn``); ``mass``: ``particles.mass``
    of the discs and of the ODE's m_eff."""
    # lazy: granwaves.dem.reference +20 ms at import (bench_imports.py)
    from granwaves.dem.reference import normal_collision

    t_start = time.perf_counter()
    base = ScenarioModel.from_spec({"particles": {"mass": mass}})  # the defaults' discs
    r = base.particles.radius_mean
    side = base.contact if kind == "pair" else base.wall
    m = base.particles.mean_mass
    m_eff = m / 2.0 if kind == "pair" else m
    ref = normal_collision(side.kn, side.gamma_n, 1.0, m_eff, v_impact)
    gap = 50 * dt * v_impact  # touch after ~50 steps
    steps = math.ceil((gap / v_impact + 1.4 * ref.contact_time) / dt)
    length = 2.0
    work = Path(workdir) / f"collision_{kind}_{dt:g}{'' if mass == 'disc' else '_' + mass}"
    work.mkdir(parents=True, exist_ok=True)
    rows = collision_rows(kind, r, v_impact, gap)
    spec = _collision_spec(_write_csv(work / "start.csv", rows), length, r, dt, steps, mass)
    engines = {}
    passed = True
    chosen = _engine_set(True) if labels else _engine_set(gear)
    for label, (engine, integrator) in chosen.items():
        if labels and label not in labels:
            continue
        run_dir = _run_engine(spec, work / label, engine, integrator)
        got = _measure(run_dir / DUMP_FILE, kind, r)
        res = collision_errors(got, dt, {k: getattr(ref, k) for k in COLLISION_KEYS})
        res["passed"] = bool(
            res["restitution_rel_error"] <= tol and res["contact_time_rel_error"] <= tol
        )
        passed &= res["passed"]
        engines[label] = res
    return {
        "name": f"{kind}_collision" if kind == "pair" else "wall_bounce",
        "passed": bool(passed),
        "what": (
            "two mean discs head on" if kind == "pair" else "a mean disc onto the side wall x = 0"
        )
        + f" at {v_impact:g} cm/s, dt = {dt:g} s, vs solve_ivp of the paper's contact ODE",
        "tolerance": tol,
        "dt": dt,
        "impact_speed": v_impact,
        "reference": {
            "restitution": ref.restitution,
            "contact_time": ref.contact_time,
            "max_overlap": ref.max_overlap,
            "kn": side.kn,
            "gamma_n": side.gamma_n,
            "m_eff": m_eff,
        },
        "engines": engines,
        "wall_s": time.perf_counter() - t_start,
    }


# ---- frictional contacts against Coulomb's limit by hand ----------------------------


def friction(workdir: Path, kind: str = "sticking", gear: bool = True) -> dict:
    """A mean disc pressed on the wall x = 0 by a load F_n (``fix addforce`` appended to
    the deck / the numpy engine's external force), pulled along it by gravity m g, with
    the paper's static friction (wall mu = 0.5, gamma_t = 0, k_t = 1e4). It starts at rest
    at the Hertz overlap of the load, so the normal force is F_n from the first step.

    * ``sticking``: mu F_n = 4 m g. The spring holds: the disc swings on it, y0 - y =
      (m g / k_t)(1 - cos w t), w = sqrt(k_t / m), the wall's tangential force
      m g (1 - cos w t) peaks at 2 m g < mu F_n;
    * ``sliding``: mu F_n = m g / 2. The contact slides: the wall's tangential force is
      Coulomb's limit mu F_n and the disc accelerates at -g + mu F_n / m.
    """
    # lazy: granwaves.deck +24 ms, granwaves.engines.numpy_engine +44 ms, granwaves.packing +7.4 ms,
    #   granwaves.validate.drivers +1.5 ms at import (bench_imports.py)
    from granwaves.deck import build_deck, contact_mapping, lammps_equal
    from granwaves.engines.numpy_engine import NumpyEngine
    from granwaves.packing import Packing
    from granwaves.validate.drivers import lammps_trajectory, numpy_trajectory

    t_start = time.perf_counter()
    mu, dt, length = 0.5, COLLISION_DT, 2.0
    steps, every = 7000, 10  # 7 ms: past the spring's first peak (pi / w = 5.6 ms)
    spec = _load(
        [
            f"geometry.length={length!r}",
            "particles.count=1",
            "particles.radius_sd=0.0",
            f"wall.mu={mu!r}",
            "wall.gamma_t=0.0",
            f"contact.mu={mu!r}",
            "contact.gamma_t=0.0",
            f"run.dt={dt!r}",
            f"run.steps={steps}",
            "run.sample_every=1",
            "run.dump=false",
        ]
    )
    scenario = ScenarioModel.from_spec(spec)
    r = scenario.particles.radius_mean
    g = scenario.run.gravity
    k_t = scenario.wall.kt
    m = scenario.particles.mean_mass
    load = (4.0 if kind == "sticking" else 0.5) * m * g / mu
    _, wall = contact_mapping(scenario)
    # at rest at the overlap where LAMMPS's hertz force equals the load (R_eff = r)
    delta = (load / (lammps_equal(wall.k_N) * math.sqrt(r))) ** (2.0 / 3.0)
    y0 = 0.5 * length
    packing = Packing(
        x=np.array([[r - delta, y0]]),
        v=np.zeros((1, 2)),
        radius=np.array([r]),
        density=1.0,
        mass_convention=scenario.particles.mass,
    )
    deck = build_deck(scenario, packing)
    trajs = {
        "lammps": lammps_trajectory(
            deck,
            steps,
            every,
            extra_commands=[f"fix load all addforce {-load!r} 0.0 0.0"],
            workdir=workdir,
        ).arrays()
    }
    labels = {"numpy": "verlet", **({"numpy-gear5": "gear5"} if gear else {})}
    for label, integrator in labels.items():
        engine = NumpyEngine(external_force=np.array([[-load, 0.0]]))
        scenario = ScenarioModel.from_spec(_with(spec, integrator=integrator))
        trajs[label] = numpy_trajectory(
            deck, packing, steps, every, engine=engine, scenario=scenario
        ).arrays()
    t = trajs["lammps"]["steps"] * dt
    w = math.sqrt(k_t / m)
    engines = {}
    passed = True
    for label, tr in trajs.items():
        ft = tr["fwall"][:, 0, 1]  # the wall's tangential (y) force on the disc
        fn = tr["fwall"][:, 0, 0]  # the wall pushes the disc along +x
        y = tr["x"][:, 0, 1]
        res: dict = {"normal_force_rel_error": float(np.abs(fn / load - 1.0).max())}
        if kind == "sticking":
            want = m * g * (1.0 - np.cos(w * t))
            res["peak_tangential_force"] = float(ft.max())
            res["peak_force_rel_error"] = _rel(ft.max(), 2.0 * m * g)
            res["peak_drop_rel_error"] = _rel((y0 - y).max(), 2.0 * m * g / k_t)
            res["force_curve_error"] = float(np.abs(ft - want).max() / (2.0 * m * g))
            res["max_force_over_coulomb"] = float(np.abs(ft).max() / (mu * load))
            errors = [
                res["peak_force_rel_error"],
                res["peak_drop_rel_error"],
                res["force_curve_error"],
                res["normal_force_rel_error"],
            ]
            ok = max(errors) <= FRICTION_TOL and res["max_force_over_coulomb"] < 1.0
        else:
            win = t >= 0.0025  # the spring reaches the limit at sqrt(2 mu F_n / (k_t g)) = 1.8 ms
            vy = tr["v"][:, 0, 1]
            slope = np.polyfit(t[win], vy[win], 1)[0]
            a_hand = -g + mu * load / m
            res["sliding_force_rel_error"] = float(np.abs(ft[win] / (mu * load) - 1.0).max())
            res["acceleration"] = float(slope)
            res["acceleration_rel_error"] = _rel(slope, a_hand)
            res["slid_cm"] = float(y0 - y[-1])
            errors = [
                res["sliding_force_rel_error"],
                res["acceleration_rel_error"],
                res["normal_force_rel_error"],
            ]
            ok = max(errors) <= FRICTION_TOL
        res["passed"] = bool(ok)
        passed &= ok
        engines[label] = res
    hand = {"load": load, "coulomb_limit": mu * load, "push": m * g, "mass": m}
    if kind == "sticking":
        hand |= {"peak_force": 2 * m * g, "peak_drop": 2 * m * g / k_t, "period": 2 * math.pi / w}
    else:
        hand |= {"acceleration": -g + mu * load / m}
    return {
        "name": f"friction_{kind}",
        "passed": bool(passed),
        "what": f"a disc pressed on a wall (mu = {mu}, gamma_t = 0) pulled by gravity: "
        + ("push m g below Coulomb's limit" if kind == "sticking" else "push above the limit"),
        "tolerance": FRICTION_TOL,
        "dt": dt,
        "duration": steps * dt,
        "hand": hand,
        "engines": engines,
        "wall_s": time.perf_counter() - t_start,
    }


# ---- many-body runs: per-disc agreement and how round-off grows ----------------------


def divergence(
    a: dict, b: dict, length: float, periodic: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Largest per-disc position (minimum image in y) and velocity differences per snapshot.

    With an open bottom, discs that have left (y outside [0, 2L): LAMMPS parks them
    far above, the DEM drops them below y = 0) are compared only by *whether* they
    left: a disc that left in one engine and not in the other counts as apart (inf).
    """
    dx = np.abs(a["x"] - b["x"])
    dv = np.abs(a["v"] - b["v"])
    if periodic:
        dx[..., 1] = np.minimum(dx[..., 1], length - dx[..., 1])
    else:
        gone_a = (a["x"][..., 1] < 0) | (a["x"][..., 1] >= 2 * length)
        gone_b = (b["x"][..., 1] < 0) | (b["x"][..., 1] >= 2 * length)
        both = gone_a & gone_b
        dx[both], dv[both] = 0.0, 0.0
        dx[gone_a != gone_b], dv[gone_a != gone_b] = np.inf, np.inf
    return dx.max(axis=(1, 2)), dv.max(axis=(1, 2))


def growth_rate(t: np.ndarray, d: np.ndarray, lo: float = 1e-14, hi: float = 1e-5) -> float:
    """Exponential rate (1/s) of d(t) fitted where lo < d < hi (round-off, before saturation)."""
    sel = (d > lo) & (d < hi)
    if sel.sum() < 3:
        return float("nan")
    return float(np.polyfit(t[sel], np.log(d[sel]), 1)[0])


def many_body(workdir: Path, mu: float = 0.0, steps: int = 6000, every: int = 20) -> dict:
    """30 discs in a tube of length 2 (the paper's line density), the paper's contacts
    (``mu`` > 0: static friction, gamma_t = 0), both engines on the same deck, snapshots in
    double precision every ``every`` steps: when they part, how fast, and whether they
    agree per disc up to :data:`HORIZON_S`."""
    sets = ["particles.count=30", "geometry.length=2.0", "run.dump=false"]
    if mu > 0:
        sets += [f"contact.mu={mu!r}", "contact.gamma_t=0.0", f"wall.mu={mu!r}", "wall.gamma_t=0.0"]
    name = "many_body" + ("_friction" if mu > 0 else "")
    what = f"N=30 tube (L = 2), mu = {mu}"
    return engines_agree(workdir, name, what, sets, steps, every)


def hopper(workdir: Path, steps: int = 6000, every: int = 20) -> dict:
    """An open hopper (theta = 10 deg, W0 = 1, L = 3, 60 discs from a lattice): the
    inclined walls (``fix wall/gran/region`` on two planes) and the open bottom, both
    engines on the same deck, per disc, as :func:`many_body`."""
    sets = [
        'geometry.kind="hopper"',
        "geometry.half_angle_deg=10.0",
        "geometry.length=3.0",
        'geometry.boundary="open"',
        'particles.init="lattice"',
        "particles.count=60",
        "run.dump=false",
        "run.bin_height=0.5",
    ]
    return engines_agree(
        workdir, "hopper_open", "open hopper theta = 10 deg, N = 60", sets, steps, every
    )


def engines_agree(
    workdir: Path, name: str, what: str, sets: list[str], steps: int, every: int
) -> dict:
    """LAMMPS and the numpy engine on one deck: per-disc agreement up to the horizon,
    the divergence growth rate, and a seeded run that measures the amplification."""
    # lazy: granwaves.validate.drivers +1.5 ms at import (bench_imports.py)
    from granwaves.validate.drivers import lammps_trajectory, numpy_trajectory, prepare_both

    t_start = time.perf_counter()
    spec = _load(sets + [f"run.steps={steps}"])
    packing, deck = prepare_both(spec)
    a = lammps_trajectory(deck, steps, every, workdir=workdir).arrays()
    b = numpy_trajectory(deck, packing, steps, every).arrays()
    # the same run with one disc moved by SEED_CM: how fast this system amplifies a
    # difference, measured even when the engines happen to stay bit for bit equal
    seeded = copy.deepcopy(packing)
    seeded.x[0, 0] += SEED_CM
    c = numpy_trajectory(deck, seeded, steps, every).arrays()
    length, dt = deck.model.geometry.length, deck.model.run.dt
    periodic = deck.model.geometry.periodic
    dx, dv = divergence(a, b, length, periodic)
    dx_seed, _ = divergence(b, c, length, periodic)
    step = a["steps"]
    t = step * dt
    horizon = int(round(HORIZON_S / dt))
    upto = step <= horizon
    nonzero = np.flatnonzero((dx > 0) | (dv > 0))
    identical_until = int(step[nonzero[0] - 1]) if len(nonzero) else int(step[-1])
    lam = growth_rate(t, dx)
    lam_seed = growth_rate(t, dx_seed, lo=10 * SEED_CM)
    # a divergence seeded at double rounding (1e-16 of ~1 cm) on every disc from step 1,
    # grown at the measured rate: what the horizon and tolerances must stay above
    worst = 1e-16 * math.exp(max(lam_seed, 0.0) * HORIZON_S) if math.isfinite(lam_seed) else None
    picks = np.unique(np.linspace(0, len(step) - 1, 11).round().astype(int))
    passed = bool(dx[upto].max() <= POSITION_TOL and dv[upto].max() <= VELOCITY_TOL)
    justified = worst is not None and worst <= POSITION_TOL
    passed = passed and justified
    return {
        "name": name,
        "passed": passed,
        "what": f"{what}, {steps} steps of {dt:g} s: lammps vs numpy, per disc",
        "horizon_steps": horizon,
        "position_tolerance": POSITION_TOL,
        "velocity_tolerance": VELOCITY_TOL,
        "max_position_difference_to_horizon": float(dx[upto].max()),
        "max_velocity_difference_to_horizon": float(dv[upto].max()),
        "bit_identical_until_step": identical_until,
        "growth_rate_per_s": lam,
        "e_folding_steps": float(1.0 / (lam * dt)) if lam > 0 else None,
        "saturated_difference": float(dx.max()),
        "seeded_growth_rate_per_s": lam_seed,
        "seed_cm": SEED_CM,
        "worst_case_roundoff_at_horizon": worst,
        "tolerance_justified": bool(justified),
        "divergence": [
            {
                "step": int(step[k]),
                "dx": float(dx[k]),
                "dv": float(dv[k]),
                "dx_seeded": float(dx_seed[k]),
            }
            for k in picks
        ],
        "wall_s": time.perf_counter() - t_start,
    }
