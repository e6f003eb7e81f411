"""Validation cases of the liggghts engine (``granwaves validate``).

* ``liggghts_pair_collision`` / ``liggghts_wall_bounce``: two mean discs head on, a mean
  disc onto the side wall, run by ``granwaves run --engine liggghts`` (the deck of
  :func:`granwaves.liggghts.deck.render_liggghts_deck`) at several impact speeds,
  against an independent solve_ivp integration of the law LIGGGHTS applies
  (manual and ``normal_model_hertz_stiffness.h``: ``k_n sqrt(R* delta) delta +
  gamma_n M* sqrt(R* delta) v_n``) with the deck's coefficients. The paper's
  restitution at the same speed is reported next to it: the mapping error, measured.
* ``liggghts_tube_225``: the paper's tube on LIGGGHTS and on LAMMPS; mean flow, its
  fluctuation, the discs' velocity fluctuation and the density profiles compared
  within their block-average errors (as ``tube_225``), and the impact speeds of
  the LIGGGHTS run measured, with the mapping's restitution error at them.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from granwaves.errors import InputError
from granwaves.geometry import disc_mass
from granwaves.model import ScenarioModel
from granwaves.rundir import read_manifest
from granwaves.validate import cases, common, tube_cases

#: impact speeds of the collision cases (cm/s): below, at and above the reference speed
SPEEDS = (3.0, 10.0, 30.0, 100.0)
COLLISION_TOL = 1.0e-3
COLLISION_DT = 1.0e-6


def liggghts_available() -> str | None:
    """None when the binary is there, else the reason it is not."""
    # lazy: granwaves.liggghts.engine +52 ms at import (bench_imports.py)
    from granwaves.liggghts.engine import liggghts_binary

    try:
        liggghts_binary()
    except InputError as exc:
        return str(exc)
    return None


def collision_row(run_dir: Path, kind: str, v: float, got: dict, dt: float, pair, paper):
    """One impact of a LIGGGHTS collision case (2-d or 3-d): the measured restitution and
    contact time against solve_ivp of the law LIGGGHTS applies with the deck's
    coefficients, at ``pair = (R*, M*)``, and the paper's restitution beside them; returns
    the row and those coefficients."""
    # lazy: granwaves.liggghts.mapping +2.4 ms at import (bench_imports.py)
    from granwaves.liggghts.mapping import collision as ode

    coeff = (read_manifest(run_dir, strict=True) or {})["liggghts_coefficients"]
    c = coeff["1-1"] if kind == "pair" else coeff["1-2"]
    ref = ode("liggghts", c["k_n"], c["gamma_n"], *pair, v)
    t0, t1 = common.contact_crossings(got["overlap"], got["t"] * dt)
    row = {
        "impact_speed": v,
        "restitution": got["restitution"],
        "restitution_ode": ref.restitution,
        "restitution_rel_error": common.rel_error(got["restitution"], ref.restitution),
        "contact_time": t1 - t0,
        "contact_time_ode": ref.duration,
        "contact_time_rel_error": common.rel_error(t1 - t0, ref.duration),
        "restitution_paper": paper.restitution,
        "mapping_restitution_error": got["restitution"] - paper.restitution,
    }
    return row, c


def passes(row: dict) -> bool:
    """A collision row within :data:`COLLISION_TOL` in restitution and contact time."""
    return bool(
        row["restitution_rel_error"] <= COLLISION_TOL
        and row["contact_time_rel_error"] <= COLLISION_TOL
    )


def collision(workdir: Path, kind: str = "pair", speeds=SPEEDS, dt: float = COLLISION_DT) -> dict:
    """LIGGGHTS collisions vs solve_ivp of hertz/stiffness, and vs the paper's law."""
    # lazy: granwaves.liggghts.mapping +2.4 ms at import (bench_imports.py)
    from granwaves.liggghts.mapping import collision as ode

    t_start = time.perf_counter()
    base = ScenarioModel.from_spec({})  # the defaults: the paper's discs
    r = base.particles.radius_mean
    m = base.particles.mean_mass
    m_eff, r_eff = (m / 2.0, r / 2.0) if kind == "pair" else (m, r)
    side = base.contact if kind == "pair" else base.wall
    rows, passed = [], True
    for v in speeds:
        paper = ode("paper", side.kn, side.gamma_n, r_eff, m_eff, v)
        gap = 50 * dt * v
        steps = math.ceil((gap / v + 1.4 * paper.duration * 1.5) / dt)
        work = Path(workdir) / f"liggghts_collision_{kind}_{v:.3g}"
        work.mkdir(parents=True, exist_ok=True)
        if kind == "pair":
            start = [(0.5, 0.5, 0.0, 0.5 * v, r), (0.5, 0.5 + 2 * r + gap, 0.0, -0.5 * v, r)]
        else:
            start = [(r + gap, 1.0, -v, 0.0, r)]
        csv = common.write_init_csv(work / "start.csv", start)
        spec = common.collision_spec(csv, 2.0, r, dt, steps)
        run_dir = work / "run"
        common.run_engine(spec, run_dir, "liggghts", "verlet")
        got = common.measure_collision(run_dir / "dump.lammpstrj", kind, r)
        row, _ = collision_row(run_dir, kind, v, got, dt, (r_eff, m_eff), paper)
        row["passed"] = passes(row)
        passed &= row["passed"]
        rows.append(row)
    what = "two mean discs head on" if kind == "pair" else "a mean disc onto the side wall"
    figures = "; ".join(
        f"v {r['impact_speed']:.3g}: e {r['restitution']:.4f} (ode {r['restitution_rel_error']:.1e}"
        f", t_c {r['contact_time_rel_error']:.1e}; paper {r['restitution_paper']:.4f})"
        for r in rows
    )
    return {
        "figures": figures,
        "name": "liggghts_pair_collision" if kind == "pair" else "liggghts_wall_bounce",
        "passed": bool(passed),
        "what": f"{what}, LIGGGHTS at dt = {dt:g} s vs solve_ivp of hertz/stiffness "
        "(restitution, contact time); the paper's restitution reported",
        "tolerance": COLLISION_TOL,
        "speeds": rows,
        "wall_s": time.perf_counter() - t_start,
    }


def tube(workdir: Path, steps: int, blocks: int, cache: dict | None = None) -> dict:
    """The paper's tube, liggghts vs lammps (block-average errors, as ``tube_225``), and
    the impact speeds measured in the LIGGGHTS run with the mapping's restitution error
    there (what the damping law changes)."""
    t_start = time.perf_counter()
    cache = {} if cache is None else cache
    spec = common.load_spec([f"run.steps={steps}", "run.dump=true"])
    scenario = ScenarioModel.from_spec(spec)
    stats, walls, dirs = {}, {}, {}
    for label in ("lammps", "liggghts"):
        key = (label, steps)
        dirs[label] = Path(workdir) / f"tube_{label}_{steps}"
        if key not in cache:
            t0 = time.perf_counter()
            common.run_engine(spec, dirs[label], label, "verlet")
            cache[key] = (
                tube_cases.tube_statistics(dirs[label], scenario, blocks),
                time.perf_counter() - t0,
            )
        stats[label], walls[label] = cache[key]
    _, comparison = tube_cases.compare_statistics(stats["lammps"], stats["liggghts"], blocks)
    ok = all(comparison[k]["passed"] for k in CHECKED if k in comparison)
    speeds = {label: impact_speeds(dirs[label] / "dump.lammpstrj", scenario) for label in dirs}
    contacts = {label: wall_contacts(dirs[label] / "dump.lammpstrj", scenario) for label in dirs}
    figures = "; ".join(
        f"{k} |z| {c['max_abs_z']:.2f}/{c['critical_z']:.2f}" for k, c in comparison.items()
    )
    figures += "; wall contacts/frame " + "/".join(
        f"{contacts[k]['per_frame']:.1f}" for k in ("lammps", "liggghts")
    )
    for side in ("pair", "wall"):
        sp = speeds["lammps"].get(side, {})
        if sp.get("count"):
            q, de = sp["quartiles"], sp["restitution_error_at_quartiles"]
            figures += (
                f"; {side} impacts v25/50/75 {q[0]:.3g}/{q[1]:.3g}/{q[2]:.3g} cm/s, "
                f"e_lig - e_paper {de[0]:+.3f}/{de[1]:+.3f}/{de[2]:+.3f}"
            )
    return {
        "figures": figures,
        "name": "liggghts_tube_225",
        "passed": ok,
        "what": f"N=225 tube, {steps} steps (first {cases.TRANSIENT_S} s dropped, {blocks} "
        "blocks): lammps vs liggghts, |difference| <= t * combined standard error "
        f"(family-wise {cases.FAMILY_ALPHA:g}) checked for {', '.join(CHECKED)}; "
        f"measured, not checked (the damping law changes them): {', '.join(MEASURED)}; "
        "impact speeds (lammps dump: the paper's law) and wall contacts of both runs",
        "checked": list(CHECKED),
        "measured_only": list(MEASURED),
        "steps": steps,
        "blocks": blocks,
        "comparison": comparison,
        "statistics": {label: common.stats_json(s) for label, s in stats.items()},
        "impact_speeds": speeds,
        "wall_contacts": contacts,
        "run_wall_s": walls,
        "wall_s": time.perf_counter() - t_start,
    }


#: tube statistics that must agree within errors: the density waves' own quantities
CHECKED = ("density_profile", "flow_fluctuation")
#: tube statistics the damping law changes (README "LIGGGHTS"): differences measured
MEASURED = ("flow_velocity", "velocity_fluctuation", "transverse_profile")


def wall_contacts(dump: Path, scenario: ScenarioModel) -> dict:
    """Disc-wall contacts per dump frame after the transient, and their mean
    sqrt(R* delta) (the factor LIGGGHTS' damping carries), time-averaged."""
    # lazy: granwaves.dumpbins +435 ms at import (bench_imports.py)
    from granwaves.dumpbins import read_dump

    d = read_dump(dump)
    keep = d["step"] * scenario.run.dt >= cases.TRANSIENT_S
    x, r = d["x"][keep], d["radius"][keep]
    width = scenario.geometry.width
    over = np.concatenate([np.clip(r - x, 0, None), np.clip(x + r - width, 0, None)], axis=1)
    rr = np.concatenate([r, r], axis=1)
    touching = over > 0
    return {
        "per_frame": float(touching.sum() / max(1, keep.sum())),
        "mean_sqrt_r_delta": float(np.sqrt(rr[touching] * over[touching]).mean()),
    }


#: a pair (or a disc and a wall) is "about to touch" within this gap, in mean radii
APPROACH_GAP_RADII = 0.2


def weighted_quartiles(v: np.ndarray) -> np.ndarray:
    """Quartiles of the impact speeds per collision: a snapshot finds a closing pair in
    the gap window with probability ~ 1/v (time spent there), so each sample counts v."""
    order = np.sort(v)
    cum = np.cumsum(order) / order.sum()
    return np.interp([0.25, 0.5, 0.75], cum, order)


def impact_speeds(dump: Path, scenario: ScenarioModel) -> dict:
    """Approach speeds of pairs and wall contacts about to touch (gap < 0.2 r, closing),
    over the dump's frames after the transient: quartiles per collision
    (:func:`weighted_quartiles`), and the mapping's restitution
    error (LIGGGHTS - paper) at them (:func:`granwaves.liggghts.mapping.restitution_table`)."""
    # lazy: scipy.spatial +236 ms at import (bench_imports.py)
    from scipy.spatial import cKDTree

    # lazy: granwaves.dumpbins +435 ms, granwaves.liggghts.mapping +2.4 ms at import
    #   (bench_imports.py)
    from granwaves.dumpbins import read_dump
    from granwaves.liggghts.mapping import map_contact, reference_speed, restitution_table

    d = read_dump(dump)
    r_mean, rho = scenario.particles.radius_mean, scenario.particles.density
    width = scenario.geometry.width
    length = scenario.geometry.length
    gap_max = APPROACH_GAP_RADII * r_mean
    keep = d["step"] * scenario.run.dt >= cases.TRANSIENT_S
    pair_v, wall_v = [], []
    for k in np.flatnonzero(keep):
        x, y, vx, vy, rad = d["x"][k], d["y"][k], d["vx"][k], d["vy"][k], d["radius"][k]
        pts = np.column_stack([x, np.mod(y, length)])
        tree = cKDTree(pts, boxsize=[1e9, length])
        for i, j in tree.query_pairs(2.0 * rad.max() + gap_max, output_type="ndarray"):
            dx = x[j] - x[i]
            dy = (y[j] - y[i] + 0.5 * length) % length - 0.5 * length
            dist = math.hypot(dx, dy)
            if 0.0 < dist - rad[i] - rad[j] < gap_max:
                vn = ((vx[j] - vx[i]) * dx + (vy[j] - vy[i]) * dy) / dist
                if vn < 0:
                    pair_v.append(-vn)
        near_lo = (x - rad < gap_max) & (x - rad > 0) & (vx < 0)
        near_hi = (width - x - rad < gap_max) & (width - x - rad > 0) & (vx > 0)
        wall_v.extend(np.abs(vx[near_lo | near_hi]).tolist())
    m = float(disc_mass(r_mean, rho))  # LIGGGHTS with dimension 2: m = density pi r^2
    out = {}
    for name, vals, law, r_eff, m_eff in (
        ("pair", pair_v, scenario.contact, r_mean / 2, m / 2),
        ("wall", wall_v, scenario.wall, r_mean, m),
    ):
        v_ref = reference_speed(scenario.run.gravity, r_mean, name)
        if not vals:
            out[name] = {"count": 0}
            continue
        q = weighted_quartiles(np.asarray(vals))
        mapped = map_contact(law, r_eff, m_eff, v_ref)
        table = restitution_table(law, mapped, tuple(float(v) for v in q))
        out[name] = {
            "count": len(vals),
            "reference_speed": v_ref,
            "quartiles": q.tolist(),
            "restitution_error_at_quartiles": [row["de"] for row in table],
            "e_paper_at_quartiles": [row["e_paper"] for row in table],
        }
    return out
