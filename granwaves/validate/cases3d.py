"""The 3-d collision cases of ``granwaves validate`` (issue 25): LAMMPS's spheres in the pipe
against the contact ODE of the paper's law, as the 2-d ``pair_collision`` and
``wall_bounce`` cases (:func:`granwaves.validate.cases.collision`) do for discs.

* ``pipe_pair_collision``: two mean spheres head on along the pipe's axis (far from its
  wall), m_eff = m/2 with m = 4/3 rho pi r^3, R_eff = r/2 = the mapping's R_ref;
* ``pipe_wall_bounce``: one mean sphere moving radially (at 30 degrees to the x axis in
  the x-z cross-section) onto the cylinder's wall. LAMMPS gives the concave wall the
  contact radius -D (R_eff = r D / (D - r)); granwaves maps the wall's k_N at that R_eff
  (:meth:`granwaves.model.shapes3d.Pipe.wall_r_eff`), so the force is the paper's kn
  delta^1.5 exactly: a wrong R_eff would show as a contact time off by about
  1 - (R_eff / R_ref)^(-1/5) (2.1 % for the flat wall's r at D = 10 r: 20x the
  tolerance; tests/test_pipe3d.py).

Each compares the restitution, the contact time and the peak overlap with
``solve_ivp`` of ``m_eff d'' = -kn d^1.5 - gamma_n m_eff d'`` (no gravity), within the
2-d cases' tolerance (:data:`granwaves.validate.cases.COLLISION_TOL`) at their dt.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from granwaves.model import ScenarioModel
from granwaves.rundir import DUMP_FILE
from granwaves.validate.common import (
    COLLISION_KEYS,
    collision_errors,
    collision_spec,
    load_spec,
    run_engine,
)

#: the pipe of the cases: diameter (cm), length (cm)
PIPE_DIAMETER = 1.0
PIPE_LENGTH = 2.0
#: the direction of the wall bounce in the x-z cross-section (degrees from x)
WALL_AZIMUTH_DEG = 30.0


def _write_csv(path: Path, rows: list[tuple[float, ...]]) -> Path:
    """A 3-d ``particles.init = "file"`` start: rows of x, y, z, vx, vy, vz, radius."""
    lines = ["x,y,z,vx,vy,vz,radius"] + [",".join(repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def collision_rows3d(kind: str, r: float, v_impact: float, gap: float) -> list[tuple]:
    """Two spheres on the axis closing along y at ``v_impact`` (``"pair"``), or one sphere
    ``gap`` from the wall moving radially onto it (``"wall"``)."""
    c = 0.5 * PIPE_DIAMETER
    if kind == "pair":
        return [
            (c, 0.5, c, 0.0, 0.5 * v_impact, 0.0, r),
            (c, 0.5 + 2 * r + gap, c, 0.0, -0.5 * v_impact, 0.0, r),
        ]
    a = math.radians(WALL_AZIMUTH_DEG)
    u = (math.cos(a), math.sin(a))
    rho = c - r - gap
    return [(c + rho * u[0], 1.0, c + rho * u[1], v_impact * u[0], 0.0, v_impact * u[1], r)]


def collision_spec3d(csv: Path, r: float, dt: float, steps: int) -> dict:
    """The spheres of ``csv`` in the periodic pipe: no gravity, every step in the dump."""
    pipe = ("geometry.dimension=3", f"geometry.width={PIPE_DIAMETER!r}")
    return collision_spec(csv, PIPE_LENGTH, r, dt, steps, "sphere", pipe)


def measure3d(dump: Path, kind: str, r: float) -> dict:
    """Overlap per step and restitution of the pair (along y) or of the wall bounce (the
    radial distance from the axis: delta = r + rho - D/2)."""
    # lazy: granwaves.dumpbins +504 ms at import (bench_imports.py)
    from granwaves.dumpbins import read_dump

    d = read_dump(dump)
    if kind == "pair":
        overlap = 2.0 * r - (d["y"][:, 1] - d["y"][:, 0])
        v_rel = d["vy"][:, 1] - d["vy"][:, 0]
        e = -v_rel[-1] / v_rel[0]
    else:
        c = 0.5 * PIPE_DIAMETER
        dx, dz = d["x"][:, 0] - c, d["z"][:, 0] - c
        rho = np.hypot(dx, dz)
        overlap = r + rho - c
        v_rad = (d["vx"][:, 0] * dx + d["vz"][:, 0] * dz) / rho
        e = -v_rad[-1] / v_rad[0]
    return {"t": d["step"] * 1.0, "overlap": overlap, "restitution": float(e)}


def collision3d(
    workdir: Path, kind: str = "pair", v_impact: float = 100.0, dt: float = 1.0e-6, tol=1.0e-3
) -> dict:
    """One 3-d collision in LAMMPS against the contact ODE (see the module docstring)."""
    # lazy: granwaves.dem.reference +19.7 ms at import (bench_imports.py)
    from granwaves.dem.reference import normal_collision

    t_start = time.perf_counter()
    base = ScenarioModel.from_spec(
        load_spec(["geometry.dimension=3", 'particles.mass="sphere"', "run.gravity=0.0"])
    )
    r = base.particles.radius_mean
    side = base.contact if kind == "pair" else base.wall
    m = base.particles.mean_mass
    m_eff = m / 2.0 if kind == "pair" else m
    ref = normal_collision(side.kn, side.gamma_n, 1.0, m_eff, v_impact)
    gap = 50 * dt * v_impact  # touch after ~50 steps
    steps = math.ceil((gap / v_impact + 1.4 * ref.contact_time) / dt)
    work = Path(workdir) / f"collision3d_{kind}_{dt:g}"
    work.mkdir(parents=True, exist_ok=True)
    csv = _write_csv(work / "start.csv", collision_rows3d(kind, r, v_impact, gap))
    run_dir = run_engine(collision_spec3d(csv, r, dt, steps), work / "lammps", "lammps", "verlet")
    got = measure3d(run_dir / DUMP_FILE, kind, r)
    res = collision_errors(got, dt, {k: getattr(ref, k) for k in COLLISION_KEYS})
    res["passed"] = bool(
        res["restitution_rel_error"] <= tol
        and res["contact_time_rel_error"] <= tol
        and res["max_overlap_rel_error"] <= tol
    )
    what = (
        "two mean spheres head on along the pipe's axis"
        if kind == "pair"
        else f"a mean sphere radially onto the pipe's wall (D = {PIPE_DIAMETER:g} cm)"
    )
    return {
        "name": "pipe_pair_collision" if kind == "pair" else "pipe_wall_bounce",
        "passed": res["passed"],
        "what": what + f" at {v_impact:g} cm/s, dt = {dt:g} s, vs solve_ivp of the contact ODE",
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
        "engines": {"lammps": res},
        "wall_s": time.perf_counter() - t_start,
    }
