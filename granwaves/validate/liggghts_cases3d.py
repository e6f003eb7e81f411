"""The 3-d collision cases of the liggghts engine (issue 25): LIGGGHTS's spheres in the pipe
(``liggghts_templates/pipe.lmp``, a primitive ``ycylinder`` wall) at several impact speeds.

* ``liggghts_pipe_pair_collision``: two mean spheres head on along the pipe's axis
  (R* = r/2, M* = m/2, m = 4/3 rho pi r^3);
* ``liggghts_pipe_wall_bounce``: one mean sphere moving radially onto the cylinder's wall.

Each is compared with an independent solve_ivp integration of the law LIGGGHTS applies
(:func:`granwaves.liggghts.mapping.collision`, ``hertz/stiffness``) with the deck's
coefficients: restitution and contact time within :data:`COLLISION_TOL`. At the wall the
integration uses the flat wall's R* = r (what LIGGGHTS's primitive walls use); the same
integration with the concave wall's R_eff = r D / (D - r) (LAMMPS's region cylinder) is
reported as a negative control, its contact time ~2 % away at D = 10 r. The paper's law
at the same speed (what LAMMPS's pipe reproduces to 1.5e-4, ``pipe_*`` cases) is
reported next to it: the mapping's error in 3-d, measured (docs/liggghts.md).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from granwaves.liggghts.mapping import collision as ode
from granwaves.model import ScenarioModel
from granwaves.model.shapes3d import Pipe
from granwaves.rundir import DUMP_FILE
from granwaves.validate.cases3d import (
    PIPE_DIAMETER,
    PIPE_LENGTH,
    _write_csv,
    collision_rows3d,
    collision_spec3d,
    measure3d,
)
from granwaves.validate.common import load_spec, rel_error, run_engine
from granwaves.validate.liggghts_cases import (
    COLLISION_DT,
    COLLISION_TOL,
    SPEEDS,
    collision_row,
    passes,
)


def collision3d(workdir: Path, kind: str = "pair", speeds=SPEEDS, dt: float = COLLISION_DT) -> dict:
    """LIGGGHTS 3-d collisions vs solve_ivp of hertz/stiffness, and vs the paper's law."""
    t_start = time.perf_counter()
    base = ScenarioModel.from_spec(
        load_spec(["geometry.dimension=3", 'particles.mass="sphere"', "run.gravity=0.0"])
    )
    r, m = base.particles.radius_mean, base.particles.mean_mass
    m_eff, r_eff = (m / 2.0, r / 2.0) if kind == "pair" else (m, r)
    r_concave = Pipe(PIPE_LENGTH, PIPE_DIAMETER).wall_r_eff(r)
    side = base.contact if kind == "pair" else base.wall
    rows, passed = [], True
    for v in speeds:
        paper = ode("paper", side.kn, side.gamma_n, r_eff, m_eff, v)
        gap = 50 * dt * v
        steps = math.ceil((gap / v + 1.4 * paper.duration * 1.5) / dt)
        work = Path(workdir) / f"liggghts_collision3d_{kind}_{v:.3g}"
        work.mkdir(parents=True, exist_ok=True)
        csv = _write_csv(work / "start.csv", collision_rows3d(kind, r, v, gap))
        run_dir = run_engine(
            collision_spec3d(csv, r, dt, steps), work / "run", "liggghts", "verlet"
        )
        got = measure3d(run_dir / DUMP_FILE, kind, r)
        row, c = collision_row(run_dir, kind, v, got, dt, (r_eff, m_eff), paper)
        row["contact_time_paper"] = paper.duration
        row["mapping_contact_time_error"] = row["contact_time"] / paper.duration - 1.0
        if kind == "wall":  # the negative control: LIGGGHTS with a concave wall's R_eff
            concave = ode("liggghts", c["k_n"], c["gamma_n"], r_concave, m_eff, v)
            row["contact_time_rel_error_concave"] = rel_error(row["contact_time"], concave.duration)
        row["passed"] = passes(row)
        passed &= row["passed"]
        rows.append(row)
    what = (
        "two mean spheres head on along the pipe's axis"
        if kind == "pair"
        else f"a mean sphere radially onto the pipe's wall (D = {PIPE_DIAMETER:g} cm)"
    )
    figures = "; ".join(
        f"v {r['impact_speed']:.3g}: e {r['restitution']:.4f} (ode {r['restitution_rel_error']:.1e}"
        f", t_c {r['contact_time_rel_error']:.1e}; paper e {r['restitution_paper']:.4f}, "
        f"t_c {r['mapping_contact_time_error']:+.1e})"
        for r in rows
    )
    return {
        "figures": figures,
        "name": f"liggghts_pipe_{'pair_collision' if kind == 'pair' else 'wall_bounce'}",
        "passed": bool(passed),
        "what": f"{what}, LIGGGHTS at dt = {dt:g} s vs solve_ivp of hertz/stiffness "
        "(restitution, contact time); the paper's law reported",
        "tolerance": COLLISION_TOL,
        "speeds": rows,
        "wall_s": time.perf_counter() - t_start,
    }
