"""``particles.init = "settled"``: a column poured onto a temporary floor and settled with
the run's own contact law and friction, the floor removed at t = 0 (DESIGN.md).

The paper's criterion for a static column, mu > rho g W / P_s, depends on the stress a
column starts with: a column that settled against walls with friction starts with the
walls carrying part of its weight (issue 21: 42-54 % at mu_wp = 1.2). The settling is
part of the run:

* the pour (:mod:`granwaves.pour`): the spaced start (seeded,
  :func:`granwaves.packing.spaced_positions`; in a hopper spaced by area, not by height)
  with the run's initial velocities, kept clear of the floor at y = 0 and of the top, in the
  same geometry when its discs cover at most half its area, else in a taller temporary
  column (:func:`granwaves.pour.pour_length`: the same walls continued above
  y = L, e.g. the open hoppers of Fig. mdohop, whose lattice starts fill 74-76 % of the
  area), where the discs first fall against a drag (terminal speed :data:`POUR_SPEED`)
  so that they land gently; the settled column must lie below y = L (an InputError
  naming ``particles.count`` otherwise);
* the settling: the run's own deck (same pair_style, same wall fixes) with y made
  non-periodic (shrink-wrapped above: a disc kicked upwards is not lost) and a floor
  ``fix wall/gran ... yplane 0.0 NULL`` of the wall law
  (``lammps_templates/settle.lmp``), or the reference DEM with the same floor (numpy
  engine), until the kinetic energy per disc falls below :data:`KE_FRACTION` m g d (m, d
  of the mean disc: a speed of about 0.2 cm/s for the paper's discs), checked every
  :data:`CHECK_EVERY` steps, at most :data:`MAX_STEPS` steps;
* the record: ``settle.log`` (LAMMPS log or the DEM's lines) in the run directory, the
  settled discs with the side walls' force on each (``settled.csv``: x, y, vx, vy, radius,
  wall_fx, wall_fy; a valid ``init = "file"``; :mod:`granwaves.analysis.janssen`), and the
  manifest's ``settled``: steps, final KE ratio, the side walls' share of the weight at
  t = 0 (``wall_fraction``), the cache key;
* reuse: the settled discs are cached under a hash of everything that decides them
  (:func:`settle_inputs`: geometry, particles, contact, wall, gravity, dt, integrator,
  radius classes, the engine), so a sweep's points that share them settle once. The
  cache lives in ``$GRANWAVES_SETTLE_CACHE`` or ``~/.cache/granwaves/settled``.

Deterministic: the same inputs give the same discs bit for bit (one LAMMPS rank; numpy).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from granwaves import templates
from granwaves.deck import build_deck
from granwaves.errors import InputError, RunFailed
from granwaves.geometry import Geometry
from granwaves.model import ScenarioModel
from granwaves.normal_law import normal_law
from granwaves.pour import height_of_area, pour_geometry, pour_length

#: the settling ends when the kinetic energy per disc is below this x m g d (mean disc)
KE_FRACTION = 1e-4
#: steps between the checks of the kinetic energy
CHECK_EVERY = 500
#: the settling stops here even if the kinetic energy is still above the threshold
MAX_STEPS = 30000
#: bump when the settling procedure changes (old cache entries are then not reused)
SETTLE_VERSION = 2

#: a pour from a taller column first falls against a drag, at this terminal speed (cm/s)
POUR_SPEED = 50.0

SETTLE_LOG = "settle.log"
SETTLED_CSV = "settled.csv"
SETTLED_JSON = "settled.json"


def settle_inputs(model: ScenarioModel, engine: str) -> dict:
    """Everything that decides the settled discs (the cache key's contents: the resolved
    tables as ``spec.toml`` holds them, so the keys of earlier runs stay valid; a taller
    pour column adds its height)."""
    tables = model.to_spec()
    particles = {k: v for k, v in tables["particles"].items() if k not in ("init", "init_file")}
    run = model.run
    extra = {}
    if model.particles.init == "settled":
        # lazy: granwaves.packing +3.7 ms at import (bench_imports.py)
        from granwaves.packing import draw_radii

        p = model.particles
        radii = draw_radii(np.random.default_rng(p.seed), p.count, p.radius_mean, p.radius_sd)
        length = pour_length(model.geometry, radii)
        if length != model.geometry.length:
            extra.update(pour_length=length, pour_speed=POUR_SPEED, pour_fall="hexagonal")
        if model.geometry.tan_theta > 0:  # hoppers' pours are spaced by area
            extra["pour_spacing"] = "area"
    if model.geometry.dimension == 3:  # settled.csv's 3-d columns (entries before lack them)
        extra["columns"] = settled_header(model.geometry)
    return {
        **extra,
        "version": SETTLE_VERSION,
        "engine": engine,
        "geometry": tables["geometry"],
        "particles": particles,
        "contact": tables["contact"],
        "wall": tables["wall"],
        "run": {
            "gravity": run.gravity,
            "dt": run.dt,
            "integrator": run.integrator,
            "radius_classes": run.radius_classes,
        },
        "ke_fraction": KE_FRACTION,
        "max_steps": MAX_STEPS,
    }


def settle_key(model: ScenarioModel, engine: str) -> str:
    text = json.dumps(settle_inputs(model, engine), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def cache_root() -> Path:
    env = os.environ.get("GRANWAVES_SETTLE_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "granwaves" / "settled"


def pour_packing(geom: Geometry, packing):
    """The pour: ``packing`` (the spaced start of make_packing, in the pour column
    :func:`pour_geometry`) moved clear of the floor y = 0 and of the column's top (an open
    geometry's relaxation keeps y in [r, h - r])."""

    # lazy: granwaves.packing +3.7 ms at import (bench_imports.py)
    from granwaves.packing import relax_overlaps

    open_geom = replace(pour_geometry(geom, packing.radius), periodic=False)
    x = relax_overlaps(packing.x, packing.radius, open_geom)
    return replace(packing, x=x)


def settled_packing(model: ScenarioModel, engine: str, packing):
    """(the settled packing, the manifest's ``settled`` record, the settle log's path)."""
    if engine not in ("lammps", "numpy"):
        raise InputError(
            f'particles.init = "settled" is not available with the {engine} engine (the '
            "settling runs the run's own contact law: use --engine lammps or numpy)"
        )
    geom = model.geometry
    key = settle_key(model, engine)
    entry = cache_root() / key
    reused = (entry / SETTLED_CSV).exists()
    if not reused:
        _settle_into(entry, model, engine, packing)
    info = json.loads((entry / SETTLED_JSON).read_text())
    info["reused"] = reused  # settled by an earlier run with the same settling inputs
    data = np.loadtxt(entry / SETTLED_CSV, delimiter=",", skiprows=1, ndmin=2)

    d = geom.dimension  # columns x.., vx.., radius, wall_fx, wall_fy (settled_header)
    settled = replace(
        packing, x=data[:, :d].copy(), v=data[:, d : 2 * d].copy(), radius=data[:, 2 * d].copy()
    )
    top = float(np.max(settled.x[:, 1] + settled.radius))
    if top >= geom.length:
        why = (
            "periodic in y, its top would overlap its bottom"
            if geom.periodic
            else "its discs must start inside the geometry"
        )
        raise InputError(
            f'particles.init = "settled": the settled column of particles.count = '
            f"{len(settled.radius)} discs reaches y = {top:.4g}, above geometry.length = "
            f"{geom.length:g} ({why}); use fewer discs or a longer geometry"
        )
    info["cache_key"] = key
    return settled, info, entry / SETTLE_LOG


def _settle_into(entry: Path, model: ScenarioModel, engine, packing) -> None:
    """Settle and write the cache entry atomically (a temporary folder renamed)."""
    geom = model.geometry
    entry.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=".settling-", dir=entry.parent))
    try:
        pour = pour_packing(geom, packing)
        column = pour_geometry(geom, packing.radius)
        # the run's own deck from the pour; in a taller column when the geometry cannot
        # hold the pour (the same walls, continued)
        deck = build_deck(model if column is geom else replace(model, geometry=column), pour)
        t0 = time.perf_counter()
        try:
            if engine == "numpy":
                x, v, fw, info = _settle_numpy(deck, work, geom.length)
            else:
                x, v, fw, info = _settle_lammps(deck, work, geom.length)
        except RunFailed as exc:
            raise RunFailed(f'the settling (particles.init = "settled") failed: {exc}') from exc
        info["wall_s"] = time.perf_counter() - t0
        info["ke_fraction"] = KE_FRACTION
        info["pour_length"] = column.length  # the pour column's height (cm)
        rows = np.column_stack([x, v, pour.radius, fw])
        np.savetxt(
            work / SETTLED_CSV,
            rows,
            delimiter=",",
            header=settled_header(geom),
            comments="",
            fmt="%.17g",
        )
        (work / SETTLED_JSON).write_text(json.dumps(info, indent=2))
        for name in list(os.listdir(work)):
            if name not in (SETTLED_CSV, SETTLED_JSON, SETTLE_LOG):
                p = work / name
                shutil.rmtree(p) if p.is_dir() else p.unlink()
        try:
            os.rename(work, entry)
        except OSError:  # another process settled the same inputs first: keep theirs
            shutil.rmtree(work, ignore_errors=True)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise


def _mgd(deck) -> float:
    p, run = deck.model.particles, deck.model.run
    return float(np.mean(p.mass)) * run.gravity * 2.0 * float(np.mean(p.radius))


#: no packing of discs is denser than the hexagonal one
HEXAGONAL_FRACTION = np.pi / (2.0 * np.sqrt(3.0))


def _pour_drag(deck, geom_length: float) -> dict:
    """The drag stage of a pour from a column taller than the geometry (settle.lmp): the
    drag coefficient m g / POUR_SPEED of the mean disc, and the steps for the longest fall
    at that speed, plus the time to reach it (POUR_SPEED / g): the area-spaced pour
    puts a disc at the same area fraction of the column it ends at in the pile, so no
    disc falls further than from the column's top to the top of the densest possible
    pile (hexagonal). None when the geometry holds the pour."""
    model = deck.model
    geom = model.geometry
    if geom.length <= geom_length:
        return {"pour_steps": 0, "pour_gamma": "0.0", "pour_speed": POUR_SPEED}
    mg = float(np.mean(model.particles.mass)) * model.run.gravity
    need = float(np.sum(np.pi * model.particles.radius**2)) / HEXAGONAL_FRACTION
    pile = float(height_of_area(geom, need))
    fall = (geom.length - pile) / POUR_SPEED + POUR_SPEED / model.run.gravity
    steps = int(np.ceil(fall / model.run.dt))
    return {"pour_steps": steps, "pour_gamma": repr(mg / POUR_SPEED), "pour_speed": POUR_SPEED}


def _settle_lammps(deck, work: Path, geom_length: float):
    # lazy: granwaves.engines.lammps_engine +21 ms, granwaves.engines.lammps_session +8.6 ms at
    #   import (bench_imports.py)
    from granwaves.engines.lammps_engine import split_run
    from granwaves.engines.lammps_session import LammpsSession

    deck.write(work)
    model = deck.model
    fx, fy = model.walls.force_columns
    axes, dim = model.geometry.coordinates, model.geometry.dimension
    values = {
        "wall_fx": fx,
        "normal": normal_law(model.contacts.wall.normal).lammps_word,
        "floor_k_N": repr(float(model.contacts.wall.k_N)),
        "mgd": repr(_mgd(deck)),
        "ke_fraction": repr(KE_FRACTION),
        "check_every": CHECK_EVERY,
        "max_steps": MAX_STEPS,
        "wall_fy": fy,
        # the space's flags with y fixed at the floor, shrink-wrapped at the top (2-d
        # "f fm p", 3-d "f fm f"); the settled positions and velocities in every dimension
        "settle_boundary": _floor_flags(model.geometry.lammps_boundary),
        "settled_columns": " ".join(["id", *axes, *(f"v{a}" for a in axes), "radius"]),
        **_settled_extra(dim),
        **_pour_drag(deck, geom_length),
    }
    stage = templates.render("settle.lmp", values)
    setup = split_run(deck.input_text) + stage
    session = LammpsSession(work, setup, log_file=SETTLE_LOG)
    session.close()
    info = json.loads((work / "settled.json").read_text())
    info["pour_steps"] = values["pour_steps"]  # of info["steps"]: the drag stage's
    dump = (work / "settled.dump").read_text().splitlines()
    start = next(i for i, ln in enumerate(dump) if ln.startswith("ITEM: ATOMS")) + 1
    data = np.array([[float(w) for w in ln.split()] for ln in dump[start:]])
    data = data[np.argsort(data[:, 0])]
    if info["ke_ratio"] >= KE_FRACTION:
        info["note"] = f"stopped at {MAX_STEPS} steps before the kinetic energy threshold"
    x, v, walls = data[:, 1 : 1 + dim], data[:, 1 + dim : 1 + 2 * dim], data[:, 2 + 2 * dim :]
    return x, v, walls, info


#: 3-d: ``settled.csv``'s columns after wall_fy: the wall force's z part and each sphere's
#: pair stress (LAMMPS compute stress/atom NULL pair: minus the pair virial, dyn cm)
SETTLED_3D_EXTRA = ("wall_fz", *(f"pair_stress_{c}" for c in ("xx", "yy", "zz", "xy", "xz", "yz")))


def settled_header(geom) -> str:
    """``settled.csv``'s columns: the positions and velocities of the geometry's
    coordinates (2-d: x,y,vx,vy), the radius and the side walls' force (3-d: its three
    parts and the pair stress, :data:`SETTLED_3D_EXTRA`)."""
    axes = geom.coordinates
    extra = SETTLED_3D_EXTRA if geom.dimension == 3 else ()
    return ",".join([*axes, *(f"v{a}" for a in axes), "radius", "wall_fx", "wall_fy", *extra])


def _settled_extra(dimension: int) -> dict[str, str]:
    """settle.lmp's 3-d additions (2-d: none, the 2-d stage is unchanged): the pair stress
    held by a fix ave/atom at the last step and the dumped columns of SETTLED_3D_EXTRA."""
    if dimension != 3:
        return {"settled_stress": "", "settled_extra": ""}
    fix = "fix             settled_stress all ave/atom 1 1 1 c_pair_virial[*]\n"
    columns = " v_wall_fz" + "".join(f" f_settled_stress[{k}]" for k in range(1, 7))
    return {"settled_stress": fix, "settled_extra": columns}


def _floor_flags(flags: str) -> str:
    """The ``boundary`` flags of the settling: y fixed at the floor and shrink-wrapped
    at the top (``f fm``), x and z as the run has them."""
    x, _, z = flags.split()
    return f"{x} fm {z}"


def _settle_numpy(deck, work: Path, geom_length: float):
    # lazy: granwaves.dem.walls +19 ms, granwaves.engines.numpy_engine +30 ms at import
    #   (bench_imports.py)
    from granwaves.dem.walls import WALL_GRAN, StraightWall
    from granwaves.engines.numpy_engine import build_dem

    model = deck.model
    probe = build_dem(model)
    side = list(probe.walls)
    floor = StraightWall((0.0, 0.0), (0.0, 1.0), WALL_GRAN, "floor")
    dem = build_dem(model, walls=[*side, floor], periodic_length=None)
    mgd, n = _mgd(deck), dem.n
    lines, done, ratio = [], 0, np.inf
    drag = _pour_drag(deck, geom_length)  # settle.lmp's drag stage, the same force -gamma v
    if drag["pour_steps"]:
        gamma = float(drag["pour_gamma"])
        dem.external_force = lambda d: -gamma * d.velocities
        dem.run(drag["pour_steps"], setup=True)
        dem.external_force = None
        done = drag["pour_steps"]
        lines.append(f"{done} {dem.kinetic_energy():.10g} drag stage ends")
    first = done
    while done < first + MAX_STEPS:
        dem.run(CHECK_EVERY, setup=done == first)  # a new setup after the drag, as LAMMPS
        done += CHECK_EVERY
        ratio = dem.kinetic_energy() / (n * mgd)
        lines.append(f"{done} {dem.kinetic_energy():.10g} {ratio:.10g}")
        if not np.isfinite(ratio):
            raise RunFailed("the settling diverged (non-finite kinetic energy)")
        if ratio < KE_FRACTION:
            break
    weight = float(np.sum(dem.mass)) * dem.gravity
    side_fy = float(np.sum(dem.wall_forces_per_wall[: len(side), :, 1]))
    (work / SETTLE_LOG).write_text(
        "# granwaves settling (numpy engine): step ke ke/(N m g d)\n" + "\n".join(lines) + "\n"
    )
    info = {"steps": done, "ke_ratio": ratio, "wall_fraction": side_fy / weight}
    info["pour_steps"] = drag["pour_steps"]
    if ratio >= KE_FRACTION:
        info["note"] = f"stopped at {MAX_STEPS} steps before the kinetic energy threshold"
    walls = dem.wall_forces_per_wall[: len(side)].sum(axis=0)
    return dem.positions.copy(), dem.velocities.copy(), walls, info
