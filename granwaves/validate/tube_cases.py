"""The validation cases on the paper's tube: both engines' statistics (mean flow, its
fluctuation, density profiles) within their block errors, and the paper's Gear
integrator against Verlet. One function per case, returning ``{"name", "passed", ...}``
like :mod:`granwaves.validate.cases`, whose constants they share.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from granwaves.errors import InputError
from granwaves.model import ScenarioModel
from granwaves.rundir import DUMP_FILE, FIELDS_FILE
from granwaves.validate.cases import ENGINES, FAMILY_ALPHA, GEAR, TRANSIENT_S, X_BINS, collision
from granwaves.validate.common import load_spec as _load
from granwaves.validate.common import run_engine as _run_engine
from granwaves.validate.common import stats_json as _stats_json

# ---- the paper's tube: statistics of both engines ----------------------------------


def _blocks(a: np.ndarray, nb: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean and its standard error from ``nb`` contiguous block means (axis 0 = time)."""
    a = np.asarray(a, dtype=float)
    n = len(a) // nb * nb
    means = a[:n].reshape(nb, n // nb, *a.shape[1:]).mean(axis=1)
    return means.mean(axis=0), means.std(axis=0, ddof=1) / math.sqrt(nb)


def tube_statistics(run_dir: Path, scenario: ScenarioModel, blocks: int) -> dict:
    """Block-averaged flow statistics of one tube run (after :data:`TRANSIENT_S`).

    ``flow_velocity``: u(t) = mean vy of all discs (fields), lab frame; ``flow_fluctuation``:
    rms of u(t) about its mean within a block; ``velocity_fluctuation``: rms over discs of
    |v - <v>| per frame (dump); ``density_profile``: mean discs per bin along y (fields);
    ``transverse_profile``: discs per unit width in X_BINS bins across the tube (dump).
    """
    # lazy: granwaves.dumpbins +460 ms, granwaves.fields +7.5 ms at import (bench_imports.py)
    from granwaves.dumpbins import read_dump
    from granwaves.fields import Fields

    f = Fields.load(run_dir / FIELDS_FILE)
    keep = f.time >= TRANSIENT_S
    count = f.count[keep].astype(float)
    u = f.cm_velocity()[keep]
    n = len(u) // blocks * blocks
    per_block_sd = u[:n].reshape(blocks, -1).std(axis=1, ddof=1)
    out = {
        "flow_velocity": _blocks(u, blocks),
        "flow_fluctuation": (per_block_sd.mean(), per_block_sd.std(ddof=1) / math.sqrt(blocks)),
        "density_profile": _blocks(count, blocks),
    }
    dump = run_dir / DUMP_FILE
    if dump.is_file():
        d = read_dump(dump)
        sel = d["step"] * scenario.run.dt >= TRANSIENT_S
        vx, vy = d["vx"][sel], d["vy"][sel]
        dvx = vx - vx.mean(axis=1, keepdims=True)
        dvy = vy - vy.mean(axis=1, keepdims=True)
        out["velocity_fluctuation"] = _blocks(np.sqrt((dvx**2 + dvy**2).mean(axis=1)), blocks)
        width = scenario.geometry.width
        edges = np.linspace(0.0, width, X_BINS + 1)
        xs = d["x"][sel]
        hist = np.stack([np.histogram(row, edges)[0] for row in xs]).astype(float)
        out["transverse_profile"] = _blocks(hist / (width / X_BINS), blocks)
    return out


def _t_crit(m: int, df: int) -> float:
    # lazy: scipy.stats +738 ms at import (bench_imports.py)
    from scipy.stats import t as student

    return float(student.ppf(1.0 - FAMILY_ALPHA / (2 * m), df))


def compare_statistics(a: dict, b: dict, blocks: int) -> tuple[bool, dict]:
    """Each quantity (or profile, as a Bonferroni family) of ``a`` against ``b``."""
    out, ok = {}, True
    for key in a:
        if key not in b:
            continue
        (ma, sa), (mb, sb) = a[key], b[key]
        ma, sa, mb, sb = map(np.atleast_1d, (ma, sa, mb, sb))
        z = (ma - mb) / np.hypot(sa, sb)
        crit = _t_crit(len(z), blocks - 1)
        good = bool(np.all(np.abs(z) <= crit))
        ok &= good
        out[key] = {
            "max_abs_z": float(np.abs(z).max()),
            "critical_z": crit,
            "passed": good,
        }
    return ok, out


def tube(
    workdir: Path,
    steps: int = 30000,
    blocks: int = 10,
    labels: tuple[str, ...] = ("lammps", "numpy"),
    cache: dict | None = None,
    name: str = "tube_225",
) -> dict:
    """The paper's tube (N = 225, W = 1, L = 15), the same scenario on two engines:
    mean flow velocity, its fluctuation, the velocity fluctuation of the discs and the mean
    density profiles (along and across the tube) agree within their standard errors."""
    t_start = time.perf_counter()
    cache = {} if cache is None else cache
    spec = _load([f"run.steps={steps}", "run.dump=true"])
    scenario = ScenarioModel.from_spec(spec)
    run = scenario.run
    if steps * run.dt <= TRANSIENT_S + blocks * run.sample_every * run.dt:
        raise InputError(f"a tube validation run needs more than {TRANSIENT_S} s")
    every = {**ENGINES, **GEAR}
    stats, walls = {}, {}
    for label in labels:
        key = (label, steps)
        if key not in cache:
            engine, integrator = every[label]
            t0 = time.perf_counter()
            run_dir = _run_engine(spec, Path(workdir) / f"tube_{label}_{steps}", engine, integrator)
            cache[key] = (tube_statistics(run_dir, scenario, blocks), time.perf_counter() - t0)
        stats[label], walls[label] = cache[key]
    a, b = labels
    ok, comparison = compare_statistics(stats[a], stats[b], blocks)
    return {
        "name": name,
        "passed": ok,
        "what": f"N=225 tube, {steps} steps (first {TRANSIENT_S} s dropped, {blocks} blocks): "
        f"{a} vs {b}, |difference| <= t * combined standard error (family-wise "
        f"{FAMILY_ALPHA:g})",
        "steps": steps,
        "blocks": blocks,
        "comparison": comparison,
        "statistics": {label: _stats_json(s) for label, s in stats.items()},
        "run_wall_s": walls,
        "wall_s": time.perf_counter() - t_start,
    }


# ---- the paper's integrator --------------------------------------------------------


def gear_integrator(workdir: Path, tube_steps: int = 100000, blocks: int = 20, cache=None) -> dict:
    """Gear (the paper's) against Verlet: both converge on a collision (dt = 1e-6, passed
    = both within the collision tolerance), and what Gear changes at the production
    dt = 5e-5: restitution of a mean pair and the tube's flow statistics (reported)."""
    t_start = time.perf_counter()
    fine = collision(workdir, "pair", gear=True)
    coarse_dt = _load([])["run"]["dt"]
    coarse = collision(workdir, "pair", dt=coarse_dt, gear=True, tol=math.inf)
    flow = tube(workdir, tube_steps, blocks, ("numpy", "numpy-gear5"), cache, "gear5_tube")
    fine_ok = all(e["passed"] for e in fine["engines"].values())
    return {
        "name": "gear5_integrator",
        "passed": bool(fine_ok),
        "what": "numpy engine, velocity Verlet vs the paper's fifth-order Gear predictor-"
        "corrector: collision at dt = 1e-6 (checked) and at dt = 5e-5, tube flow (reported)",
        "collision_dt_1e-6": fine["engines"],
        f"collision_dt_{coarse_dt:g}": coarse["engines"],
        "reference": fine["reference"],
        "tube": {
            "statistics": flow["statistics"],
            "comparison": flow["comparison"],
            "consistent": flow["passed"],
        },
        "wall_s": time.perf_counter() - t_start,
    }
