"""The quick set (the test suite's, ~30 s) and the full set (``granwaves validate``).

=====================  =========================================  ==========================
case                   quick                                      full
=====================  =========================================  ==========================
pair_collision         dt = 1e-6, lammps / numpy / numpy-gear5    same
wall_bounce            dt = 1e-6, lammps / numpy / numpy-gear5    same
pipe_pair_collision    3-d spheres, dt = 1e-6, lammps             same
pipe_wall_bounce       a sphere onto the pipe's wall, lammps      same
friction_sticking      dt = 1e-6, 7 ms                            same
friction_sliding       dt = 1e-6, 7 ms                            same
many_body              N = 30, 6000 steps                         20000 steps
many_body_friction     N = 30, mu = 0.5, 6000 steps               20000 steps
hopper_open            open hopper 10 deg, N = 60, 6000 steps     20000 steps
tube_225               40000 steps, 10 blocks                     100000 steps, 20 blocks
gear5_integrator       --                                         collisions at 1e-6 and
                                                                  5e-5, tube Verlet vs Gear
material_*             Hertz-Mindlin (glass): pair / wall         same
                       collisions, e = 1, rolling sphere / disc,
                       rolling friction (~3 s)
liggghts_*             when LIGGGHTS is installed: pair and wall  same, tube 100000 steps
                       collisions at 3, 10, 30, 100 cm/s; tube
                       LIGGGHTS vs LAMMPS (granwaves.validate.liggghts_cases)
liggghts_pipe_*        --                                         3-d pair and wall collisions
                                                                  in the pipe at 3-100 cm/s
                                                                  (liggghts_cases3d, ~18 s)
=====================  =========================================  ==========================
"""

from __future__ import annotations

import tempfile
import time
import traceback
from collections.abc import Callable
from pathlib import Path

from granwaves.errors import InputError
from granwaves.validate import cases, cases3d, tube_cases

QUICK = {"many_body_steps": 6000, "tube_steps": 40000, "tube_blocks": 10, "gear": False}
FULL = {"many_body_steps": 20000, "tube_steps": 100000, "tube_blocks": 20, "gear": True}
#: the LIGGGHTS pipe's collisions (8 LIGGGHTS runs, ~18 s) are in the full set only
QUICK["liggghts_3d"], FULL["liggghts_3d"] = False, True


def plan(quick: bool) -> list[tuple[str, Callable[[Path, dict], dict]]]:
    """(name, f(workdir, cache) -> case dict) in the order they run."""
    p = QUICK if quick else FULL
    steps = p["many_body_steps"]
    out: list[tuple[str, Callable[[Path, dict], dict]]] = [
        ("pair_collision", lambda w, c: cases.collision(w, "pair")),
        ("wall_bounce", lambda w, c: cases.collision(w, "wall")),
        ("pipe_pair_collision", lambda w, c: cases3d.collision3d(w, "pair")),
        ("pipe_wall_bounce", lambda w, c: cases3d.collision3d(w, "wall")),
        ("friction_sticking", lambda w, c: cases.friction(w, "sticking")),
        ("friction_sliding", lambda w, c: cases.friction(w, "sliding")),
        ("many_body", lambda w, c: cases.many_body(w, 0.0, steps)),
        ("many_body_friction", lambda w, c: cases.many_body(w, 0.5, steps)),
        ("hopper_open", lambda w, c: cases.hopper(w, steps)),
        ("tube_225", lambda w, c: tube_cases.tube(w, p["tube_steps"], p["tube_blocks"], cache=c)),
        *_material_plan(),
    ]
    out += _liggghts_plan(p)
    if p["gear"]:
        out.append(
            (
                "gear5_integrator",
                lambda w, c: tube_cases.gear_integrator(w, p["tube_steps"], p["tube_blocks"], c),
            )
        )
    return out


def _material_plan() -> list[tuple[str, Callable[[Path, dict], dict]]]:
    """The Hertz-Mindlin material law's cases (granwaves.validate.material_cases): glass
    grains, LAMMPS against the collision ODE, Hertz's closed forms and rolling by hand."""
    # lazy: granwaves.validate.material_cases +1.92 ms at import (bench_imports.py)
    from granwaves.validate import material_cases as mc

    return [
        ("material_pair_collision_sphere", lambda w, c: mc.collision(w, "pair", "sphere")),
        ("material_wall_bounce_disc", lambda w, c: mc.collision(w, "wall", "disc")),
        (
            "material_pair_collision_sphere_elastic",
            lambda w, c: mc.collision(w, "pair", "sphere", restitution=1.0),
        ),
        ("material_rolling_sphere", lambda w, c: mc.rolling(w, "sphere")),
        ("material_rolling_disc", lambda w, c: mc.rolling(w, "disc")),
        ("material_rolling_sphere_resisted", lambda w, c: mc.rolling(w, "sphere", 0.05)),
    ]


def _liggghts_plan(p: dict) -> list[tuple[str, Callable[[Path, dict], dict]]]:
    """The LIGGGHTS cases, where the binary is installed (else none: the suite says so)."""
    # lazy: granwaves.validate +3.0 ms at import (bench_imports.py)
    from granwaves.validate import liggghts_cases as lc

    # lazy: granwaves.validate.liggghts_cases3d +5.9 ms at import (bench_imports.py)
    from granwaves.validate import liggghts_cases3d as lc3

    if lc.liggghts_available() is not None:
        return []
    out: list[tuple[str, Callable[[Path, dict], dict]]] = [
        ("liggghts_pair_collision", lambda w, c: lc.collision(w, "pair")),
        ("liggghts_wall_bounce", lambda w, c: lc.collision(w, "wall")),
        ("liggghts_tube_225", lambda w, c: lc.tube(w, p["tube_steps"], p["tube_blocks"], c)),
    ]
    if p["liggghts_3d"]:
        out += [
            ("liggghts_pipe_pair_collision", lambda w, c: lc3.collision3d(w, "pair")),
            ("liggghts_pipe_wall_bounce", lambda w, c: lc3.collision3d(w, "wall")),
        ]
    return out


def run_suite(
    quick: bool = True,
    workdir: str | Path | None = None,
    only: list[str] | None = None,
    report: Callable[[dict], None] | None = None,
) -> dict:
    """Run the cases; a case that raises is a failed case carrying the error."""
    t0 = time.perf_counter()
    results = []
    steps = plan(quick)
    if only:
        unknown = sorted(set(only) - {name for name, _ in steps})
        if unknown:
            raise InputError(
                f"unknown validation case(s) {', '.join(unknown)}; "
                f"known: {', '.join(n for n, _ in steps)}"
            )
        steps = [(n, f) for n, f in steps if n in only]
    with tempfile.TemporaryDirectory(prefix="granwaves-validate-") as tmp:
        base = Path(workdir) if workdir is not None else Path(tmp)
        base.mkdir(parents=True, exist_ok=True)
        cache: dict = {}
        for name, fn in steps:
            t = time.perf_counter()
            try:
                case = fn(base, cache)
            except Exception as exc:  # a case that cannot run has failed
                case = {
                    "name": name,
                    "passed": False,
                    "error": f"{type(exc).__name__}: {exc}",
                    "traceback": traceback.format_exc(limit=6),
                }
            case.setdefault("wall_s", time.perf_counter() - t)
            results.append(case)
            if report is not None:
                report(case)
    return {
        "passed": all(c["passed"] for c in results),
        "suite": "quick" if quick else "full",
        "cases": results,
        "wall_s": time.perf_counter() - t0,
    }
