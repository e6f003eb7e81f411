"""Why a dense frictionless tube flows at the speed it does: the wall-contact drag law.

Without static friction the only vertical force on the column besides gravity is the
walls' tangential damping, ``F = -gamma_t m v_y`` on each disc touching a wall (LAMMPS
``fix wall/gran``, ``damping mass_velocity``: the wall's effective mass is the disc's;
forces between discs cancel in the sum). In a steady state the weight is carried by
the discs in wall contact, so with ``f`` the fraction of discs touching a wall and
``v_w`` their mean vertical velocity,

    g N m  =  gamma_t f N m |v_w|     =>     |v_w| = g / (gamma_t f),

independent of the mass. The mean flow is therefore set by ``f``, and ``f`` (collision
rate times contact duration at the wall) is where kn / m enters: lighter (or softer)
discs spend less time on the walls. :func:`wall_contact` measures f, v_w, the mean flow
and the force balance from a run's dump (``dump.lammpstrj`` with the wall force on
each disc), transient skipped::

    python -m granwaves.calibrate.walls RUN_DIR [RUN_DIR ...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from granwaves import scenario
from granwaves.geometry import particle_mass
from granwaves.model import ScenarioModel


def wall_contact(run_dir: str | Path, skip: float = 0.1) -> dict[str, Any]:
    """Fraction of discs touching a wall, their speed, the drag law and the force balance."""
    # lazy: granwaves.dumpbins +495 ms at import (bench_imports.py)
    from granwaves.dumpbins import read_dump

    run_dir = Path(run_dir)
    model = ScenarioModel.from_spec(scenario.load(run_dir / "spec.toml"))
    d = read_dump(run_dir / "dump.lammpstrj")
    fx_key = next(k for k in d if k in ("f_walls[2]", "wall_fx"))
    fy_key = next(k for k in d if k in ("f_walls[3]", "wall_fy"))
    start = int(len(d["step"]) * skip)
    fx, fy, vy = d[fx_key][start:], d[fy_key][start:], d["vy"][start:]
    r = d["radius"][start:]
    p = model.particles
    mass = particle_mass(r, p.density, p.mass)
    touching = (fx != 0.0) | (fy != 0.0)
    f = float(touching.mean())
    v_w = float((vy * touching).sum() / max(touching.sum(), 1))
    g, gamma_t = model.run.gravity, model.wall.gamma_t
    weight = float((mass * g).sum(axis=1).mean())
    wall_up = float(fy.sum(axis=1).mean())
    return {
        "run": run_dir.name,
        "density": p.density,
        "count": p.count,
        "wall_contact_fraction": f,
        "mean_vy": float(vy.mean()),
        "wall_discs_vy": v_w,
        "drag_law_speed": -g / (gamma_t * f) if f > 0 else None,
        "wall_force_over_weight": wall_up / weight,
        "mean_wall_normal_force_per_contact": float(np.abs(fx[touching]).mean())
        if touching.any()
        else None,
    }


def main(argv: list[str]) -> int:
    for path in argv:
        print(json.dumps(wall_contact(path)))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main(sys.argv[1:]))
