"""Helpers shared by the validation cases of every engine (:mod:`granwaves.validate.cases`,
:mod:`granwaves.validate.liggghts_cases`): scenarios, in-process runs, the two-body
measurements (overlap, restitution, contact time) and the JSON form of statistics."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from granwaves.model.schema import DEFAULT_MASS


def load_spec(sets: list[str]) -> dict:
    """The default scenario with ``--set``-style overrides."""
    # lazy: granwaves.scenario +13 ms at import (bench_imports.py)
    from granwaves.scenario import load

    return load(None, sets)


def with_run(spec: dict, **run) -> dict:
    """A copy of ``spec`` with ``run.*`` keys replaced."""
    s = copy.deepcopy(spec)
    s["run"].update(run)
    return s


def run_engine(spec: dict, directory: Path, engine: str, integrator: str) -> Path:
    """``granwaves run`` in process: scenario -> deck -> engine -> run directory."""
    # lazy: granwaves.runner +59 ms at import (bench_imports.py)
    from granwaves.runner import run_scenario

    run_scenario(with_run(spec, integrator=integrator), directory, engine, quiet=True, plot=False)
    return directory


def rel_error(got: float, want: float) -> float:
    """|got / want - 1|."""
    return abs(got / want - 1.0)


def contact_crossings(overlap: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """Times where the overlap turns positive and back to 0, interpolated linearly."""
    pos = np.flatnonzero(overlap > 0.0)
    if len(pos) == 0 or pos[0] == 0 or pos[-1] == len(overlap) - 1:
        raise RuntimeError("the contact must start and end inside the recorded window")
    k0, k1 = pos[0], pos[-1]
    t0 = t[k0 - 1] + (t[k0] - t[k0 - 1]) * (-overlap[k0 - 1]) / (overlap[k0] - overlap[k0 - 1])
    t1 = t[k1] + (t[k1 + 1] - t[k1]) * overlap[k1] / (overlap[k1] - overlap[k1 + 1])
    return float(t0), float(t1)


def write_init_csv(path: Path, rows: list[tuple[float, ...]]) -> Path:
    """A ``particles.init = "file"`` start: rows of x, y, vx, vy, radius."""
    lines = ["x,y,vx,vy,radius"] + [",".join(repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def collision_rows(kind: str, r: float, v_impact: float, gap: float) -> list[tuple]:
    """The start (x, y, vx, vy, radius rows) of a head-on collision of two discs of radius
    ``r`` along y (``kind="pair"``, each at half ``v_impact``) or of one disc onto the wall
    x = 0 (``"wall"``), ``gap`` apart."""
    if kind == "pair":
        return [
            (0.5, 0.5, 0.0, 0.5 * v_impact, r),
            (0.5, 0.5 + 2 * r + gap, 0.0, -0.5 * v_impact, r),
        ]
    return [(r + gap, 1.0, -v_impact, 0.0, r)]


def collision_spec(
    csv: Path,
    length: float,
    r: float,
    dt: float,
    steps: int,
    mass: str = DEFAULT_MASS,
    extra: tuple[str, ...] = (),
) -> dict:
    """Two discs (or one and a wall) from ``csv``: no gravity, every step sampled;
    ``extra``: more ``--set`` assignments (e.g. the 3-d pipe's geometry)."""
    return load_spec(
        [
            f'particles.mass="{mass}"',
            f"geometry.length={length!r}",
            'particles.init="file"',
            f'particles.init_file="{csv}"',
            f"particles.radius_mean={r!r}",
            "particles.radius_sd=0.0",
            "run.gravity=0.0",
            f"run.dt={dt!r}",
            f"run.steps={steps}",
            "run.sample_every=1",
            "run.dump=true",
            *extra,
        ]
    )


def measure_collision(dump: Path, kind: str, r: float) -> dict:
    """Overlap per step and restitution of a two-disc (``pair``, along y) or a
    disc-wall (``wall``, the wall x = 0) collision from its dump."""
    # lazy: granwaves.dumpbins +420 ms at import (bench_imports.py)
    from granwaves.dumpbins import read_dump

    d = read_dump(dump)
    t = d["step"] * 1.0
    if kind == "pair":
        overlap = 2.0 * r - (d["y"][:, 1] - d["y"][:, 0])
        v_rel = d["vy"][:, 1] - d["vy"][:, 0]
        e = -v_rel[-1] / v_rel[0]
    else:
        overlap = r - d["x"][:, 0]
        e = -d["vx"][-1, 0] / d["vx"][0, 0]
    return {"t": t, "overlap": overlap, "restitution": float(e)}


#: what a collision case measures, in its JSON's order
COLLISION_KEYS = ("restitution", "contact_time", "max_overlap")


def collision_errors(got: dict, dt: float, want: dict[str, float]) -> dict:
    """A measured collision (:func:`measure_collision`'s dict, steps of ``dt``): its
    restitution, contact time and deepest overlap, and each one's relative error against
    ``want`` (the same keys)."""
    t0, t1 = contact_crossings(got["overlap"], got["t"] * dt)
    res = {
        "restitution": got["restitution"],
        "contact_time": t1 - t0,
        "max_overlap": float(got["overlap"].max()),
    }
    for key in COLLISION_KEYS:
        res[f"{key}_rel_error"] = rel_error(res[key], want[key])
    return res


def stats_json(s: dict) -> dict:
    """``{key: (mean, stderr)}`` -> ``{key: {"mean", "stderr"}}`` (lists for profiles)."""
    out = {}
    for key, (m, se) in s.items():
        m, se = np.atleast_1d(m), np.atleast_1d(se)
        if m.size == 1:
            out[key] = {"mean": float(m[0]), "stderr": float(se[0])}
        else:
            out[key] = {"mean": m.tolist(), "stderr": se.tolist()}
    return out
