"""Initial packings: ``spaced``, ``lattice`` and ``file`` (docs/design.md, "The scenario");
``settled`` starts from ``spaced`` and settles it (:mod:`granwaves.engines.settle`).

All packings are seeded and reproducible (same spec => identical arrays) and
overlap-free with a small gap, inside the walls (a ``file`` may hold the overlaps of a
settled column, :data:`FILE_MAX_OVERLAP_FRACTION`). Radii are Gaussian
(``radius_mean``, ``radius_sd``), redrawn until inside
:func:`granwaves.model.schema.radius_bounds` (mean +- 3 sd, and at least 0.2 mean),
so they stay positive and the truncated tails are symmetric for sd < mean / 3.75.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granwaves.errors import InputError
from granwaves.geometry import Geometry, particle_mass
from granwaves.model import ScenarioModel
from granwaves.model.schema import radius_bounds
from granwaves.pour import area_heights, pour_geometry

#: ``init = "file"`` accepts discs overlapping each other or a wall by up to this fraction
#: of the mean diameter: a settled column's contacts (``init = "settled"``; the paper's
#: tube settled at mu_wp = 1.2 has 0.105 between discs, 0.038 at a wall), so a settled
#: state can be saved (x, y, vx, vy, radius) and restarted. Below the validity limit 0.25.
FILE_MAX_OVERLAP_FRACTION = 0.15
#: Initial clearance between neighbours and to walls, as a fraction of the mean radius.
GAP_FRACTION = 1e-3
GOLDEN = (5**0.5 - 1) / 2


@dataclass
class Packing:
    """Particle arrays in cgs units: positions and velocities (N, dimension), radii, masses."""

    x: np.ndarray
    v: np.ndarray
    radius: np.ndarray
    density: float
    mass_convention: str  # particles.mass

    @property
    def count(self) -> int:
        return len(self.radius)

    @property
    def mass(self) -> np.ndarray:
        """Masses by ``particles.mass`` (:func:`granwaves.geometry.particle_mass`)."""
        return particle_mass(self.radius, self.density, self.mass_convention)


def draw_radii(rng: np.random.Generator, n: int, mean: float, sd: float) -> np.ndarray:
    """Gaussian radii redrawn until inside the truncation interval."""
    lo, hi = radius_bounds(mean, sd)
    radii = rng.normal(mean, sd, n) if sd > 0 else np.full(n, mean)
    bad = (radii < lo) | (radii > hi)
    while bad.any():
        radii[bad] = rng.normal(mean, sd, bad.sum())
        bad = (radii < lo) | (radii > hi)
    return radii


def make_packing(model: ScenarioModel) -> Packing:
    """The initial packing the scenario asks for."""
    p, geom = model.particles, model.geometry
    if p.init == "file":
        return read_packing_csv(Path(p.init_file), geom, p.density, p.mass)
    rng = np.random.default_rng(p.seed)
    radii = draw_radii(rng, p.count, p.radius_mean, p.radius_sd)
    if p.init == "settled":  # poured from a spaced start, in a taller column if needed
        x = spaced_positions(pour_geometry(geom, radii), radii, rng, by_area=True)
    elif p.init == "spaced":
        x = spaced_positions(geom, radii, rng)
    else:
        x = lattice_positions(geom, radii, 2.0 * p.radius_mean)
    rng_v = np.random.default_rng([p.seed, 1])
    v = initial_velocities(rng_v, len(radii), p.init_velocity_sd, geom.dimension)
    return Packing(x=x, v=v, radius=radii, density=p.density, mass_convention=p.mass)


def initial_velocities(
    rng: np.random.Generator, n: int, sd: float, dimension: int = 2
) -> np.ndarray:
    """Gaussian velocity components of sd ``init_velocity_sd``, centre-of-mass motion removed.

    The paper does not give its initial velocities; with none at all, equally
    spaced discs fall side by side and never touch. The default (10 cm/s, a tenth
    of the flow speeds in the paper) seeds the collisions; it is a granwaves key.
    """
    v = rng.normal(0.0, sd, (n, dimension))
    if n > 1:
        v -= v.mean(axis=0)
    return v


def spaced_positions(
    geom: Geometry, radii: np.ndarray, rng: np.random.Generator, by_area: bool = False
) -> np.ndarray:
    """The paper's tube start: particles equally spaced along y, y_i = (i + 1/2) L / N.

    With N / L above 1 / diameter, vertical neighbours overlap unless offset
    sideways, so x follows the golden-ratio sequence across the free width
    (x_i ~ frac(i phi + u0), u0 seeded): consecutive particles land far apart.
    Discs that still overlap (large radii, dense tubes) are pushed apart by
    :func:`relax_overlaps`; the y spacing is then only nearly equal (the largest
    shift from y_i is reported by :func:`max_y_shift`). ``by_area`` (the pour of a
    settled start, :mod:`granwaves.pour`): y at equal steps of the area below instead,
    the same in a tube, sparser at a hopper's narrow bottom; a 3-d cone's spaced start
    is always at equal steps of the volume below (equal heights would pack its narrow
    bottom far denser than its top).
    """
    n = len(radii)
    if (by_area or geom.dimension == 3) and geom.tan_theta > 0:
        ys = area_heights(geom, n)
    else:
        ys = (np.arange(n) + 0.5) * geom.length / n
    gap = GAP_FRACTION * radii.mean()
    frac = (np.arange(n) * GOLDEN + rng.random()) % 1.0
    placed = geom.spaced_start(ys, radii + gap, frac)
    on_lid = geom.touches_lid(placed, radii + gap)  # a periodic hopper's top
    if len(overlapping_pairs(placed, radii, geom, gap)) or on_lid.any():
        placed = relax_overlaps(placed, radii, geom)
    return placed


def lattice_positions(geom: Geometry, radii: np.ndarray, spacing: float) -> np.ndarray:
    """Square lattice of spacing = mean diameter, filled row by row from the bottom.

    The paper's "lattice constant 0.1" gives its "25 particles per unit area" only
    as spacing = diameter 0.2, so that is what is used. Polydisperse discs on such a
    lattice overlap, so the sites are then relaxed apart (:func:`relax_overlaps`):
    an overlap-free packing close to the square lattice. More particles than the
    lattice has sites in the geometry is an InputError.
    """
    n = len(radii)
    sites = []
    rows = int(np.floor(geom.length / spacing))
    for row in range(rows):
        sites.extend(geom.lattice_layer((row + 0.5) * spacing, spacing))
        if len(sites) >= n:
            break
    if len(sites) < n:
        raise InputError(
            f"particles.count={n} is more than the {len(sites)} sites of a square lattice "
            f"of spacing {spacing:g} (= 2 radius_mean) in this geometry"
        )
    x = np.array(sites[:n], dtype=float)
    try:
        return relax_overlaps(x, radii, geom)
    except InputError:
        # polydisperse rows of the square lattice can be too wide to relax (the paper's
        # N = 225 tube, seeds 2-6): rows filled with the discs' own sizes instead
        return relax_overlaps(row_positions(geom, radii), radii, geom)


def row_positions(geom: Geometry, radii: np.ndarray) -> np.ndarray:
    """Discs in id order, left to right in rows from the bottom, each at its own
    diameter (plus the gap) from the last (:meth:`Geometry.rows_start`). The lattice
    start's fallback: as dense as a square lattice of the mean diameter, and
    overlap-free by construction. InputError when the rows do not fit below L."""
    return geom.rows_start(radii, GAP_FRACTION * radii.mean())


def close_pairs(x: np.ndarray, cutoff: float, length: float, periodic: bool) -> np.ndarray:
    """Index pairs (i < j) closer than ``cutoff`` in y-sorted sweep order (periodic in y).

    Sort by y and compare each disc with the next k = 1, 2, ... in that order until
    no pair at offset k is within ``cutoff`` in y: O(N k) without a tree library.
    """
    n = len(x)
    order = np.argsort(x[:, 1], kind="stable")
    ys = x[order, 1]
    if periodic:  # append the discs again one period up, so pairs across y = L are seen
        order = np.concatenate([order, order])
        ys = np.concatenate([ys, ys + length])
    pairs = []
    for k in range(1, n):
        dy = ys[k:] - ys[:-k]
        first = order[:-k][: n if periodic else None]
        second = order[k:][: n if periodic else None]
        dy = dy[: len(first)]
        near = dy < cutoff
        if not near.any():
            break
        i, j = first[near], second[near]
        d = x[i] - x[j]
        if periodic:
            d[:, 1] -= length * np.round(d[:, 1] / length)
        close = (d**2).sum(axis=1) < cutoff**2
        pairs.append(np.column_stack([np.minimum(i, j), np.maximum(i, j)])[close])
    if not pairs:
        return np.empty((0, 2), dtype=np.int64)
    return np.unique(np.concatenate(pairs), axis=0)


def relax_overlaps(x: np.ndarray, radii: np.ndarray, geom: Geometry, max_iter: int = 5000):
    """Push overlapping discs apart (Jacobi sweeps of half-overlap displacements,
    walls enforced, y periodic) until every gap exceeds GAP_FRACTION of the mean radius."""
    x = x.copy()
    axis = geom.axis
    gap = GAP_FRACTION * radii.mean()
    margin = 0.5 * radii.mean()  # Verlet-list skin: pairs are re-found after moves > margin/2
    cutoff = 2 * radii.max() + gap + margin
    pairs, since_rebuild = None, np.inf
    for _ in range(max_iter):
        if since_rebuild > 0.5 * margin:
            if geom.periodic:
                x[:, axis] %= geom.length
            pairs = close_pairs(x, cutoff, geom.length, geom.periodic)
            anchor, since_rebuild = x.copy(), 0.0
        moved = False
        disp = np.zeros_like(x)
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            d = x[i] - x[j]
            if geom.periodic:
                d[:, axis] -= geom.length * np.round(d[:, axis] / geom.length)
            dist = np.linalg.norm(d, axis=1)
            overlap = radii[i] + radii[j] + gap - dist
            hit = overlap > 1e-6 * gap
            if hit.any():
                moved = True
                u = d[hit] / np.maximum(dist[hit], 1e-12)[:, None]
                push = 0.5 * (overlap[hit, None] + 0.01 * gap) * u
                np.add.at(disp, i[hit], push)
                np.add.at(disp, j[hit], -push)
        x += disp
        moved |= geom.confine(x, radii, gap)
        if geom.has_lid:
            push = geom.off_the_lid(x, radii + gap)
            if push is not None:
                moved = True
                x += push
        if not geom.periodic:
            # an open bottom and top: keep the discs inside [0, L) where the bins are
            bottom, top = radii + gap, geom.length - radii - gap
            if ((x[:, axis] < bottom) | (x[:, axis] > top)).any():
                moved = True
                x[:, axis] = np.clip(x[:, axis], bottom, top)
        if not moved:
            if geom.periodic:
                x[:, axis] %= geom.length
            return x
        since_rebuild = float(np.abs(x - anchor).max())
    raise InputError(_no_packing_reason(radii, geom))


def _no_packing_reason(radii: np.ndarray, geom: Geometry) -> str:
    """Why the relaxation failed: too many particles, or (few of them) the walls' shape."""
    phi = geom.covered_fraction(radii)
    what, of = ("spheres", "the volume") if geom.dimension == 3 else ("discs", "the area")
    if phi > 0.5:
        return (
            f"the initial packing cannot be made overlap-free (the {what} would cover "
            f"{phi:.2g} of {of[4:]}: particles.count too high for the geometry); reduce "
            "particles.count"
        )
    if geom.dimension == 3 and geom.half_angle_deg == 0:  # a straight pipe
        return (
            f"the initial packing cannot be made overlap-free: the {len(radii)} {what} cover "
            f"{phi:.2g} of {of}, more than this start's relaxation places in a narrow pipe "
            "(its limit depends on the seed's radii); reduce particles.count or use "
            'particles.init = "settled"'
        )
    return (
        f"the initial packing cannot be made overlap-free although the {len(radii)} {what} "
        f"cover only {phi:.2g} of {of} (so particles.count is not the cause): the walls "
        f"(geometry.half_angle_deg={geom.half_angle_deg:g}"
        + (", and the periodic top's lid" if geom.has_lid else "")
        + ') leave no room where this start puts them; try particles.init = "spaced", a '
        'smaller geometry.half_angle_deg, or geometry.boundary = "open"'
    )


def read_packing_csv(path: Path, geom: Geometry, density: float, mass_convention: str) -> Packing:
    """``init = "file"``: CSV with a header and columns x,y,vx,vy,radius; masses by
    ``mass_convention`` (``particles.mass``)."""
    names = geom.coordinates
    columns = (*names, *(f"v{c}" for c in names), "radius")
    try:
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise InputError(f"particles.init_file {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:  # random bytes, UTF-16
        raise InputError(
            f"particles.init_file {path} is not UTF-8 text (a CSV): {exc.reason} at byte "
            f"{exc.start}"
        ) from None
    if rows == [] and _header(path) is not None and set(columns) <= set(_header(path)):
        raise InputError(f"particles.init_file {path} has a header but no particle rows")
    if not rows or any(c not in rows[0] for c in columns):
        raise InputError(
            f"particles.init_file {path} must be a CSV with a header naming the columns "
            f"{','.join(columns)}"
        )
    try:
        data = np.array([[float(r[c]) for c in columns] for r in rows])
    except (TypeError, ValueError):
        raise InputError(f"particles.init_file {path} has a value that is not a number") from None
    bad = ~np.isfinite(data)
    if bad.any():  # NaN or inf would reach LAMMPS, which fails without naming the file
        row, col = (int(k) for k in np.argwhere(bad)[0])
        raise InputError(
            f"particles.init_file {path}, line {row + 2} (particle {row + 1}): "
            f"{columns[col]} = {data[row, col]} is not a finite number"
        )
    dim = len(names)
    x, v, radius = data[:, :dim].copy(), data[:, dim : 2 * dim].copy(), data[:, 2 * dim].copy()
    if (radius <= 0).any():
        raise InputError(f"particles.init_file {path}: every radius must be positive")
    tol = FILE_MAX_OVERLAP_FRACTION * 2.0 * float(radius.mean())
    check_inside(x, radius, geom, str(path), tol)
    check_no_overlap(x, radius, geom, str(path), tol)
    return Packing(x=x, v=v, radius=radius, density=density, mass_convention=mass_convention)


def _header(path: Path) -> list[str] | None:
    """The column names of a CSV file's first line (None if it has none)."""
    with path.open(newline="") as fh:
        return next(csv.reader(fh), None)


def check_inside(
    x: np.ndarray, radius: np.ndarray, geom: Geometry, where: str, tol: float = 0.0
) -> None:
    """Every disc inside [0, L) and inside the walls (overlapping them by at most ``tol``)."""
    bad = geom.outside(x, radius - tol)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        at = "(" + ", ".join(f"{float(c):.6g}" for c in x[k]) + ")"
        raise InputError(f"{where}: particle {k + 1} at {at} is outside the geometry")


def overlapping_pairs(
    x: np.ndarray, radius: np.ndarray, geom: Geometry, gap: float = 0.0
) -> np.ndarray:
    """Index pairs (i, j) of discs closer than touching + ``gap`` (periodic in y if so)."""
    if len(x) < 2:
        return np.empty((0, 2), dtype=np.int64)
    pairs = close_pairs(x, 2 * radius.max() + gap, geom.length, geom.periodic)
    if not len(pairs):
        return pairs
    i, j = pairs[:, 0], pairs[:, 1]
    d = x[i] - x[j]
    if geom.periodic:
        d[:, 1] -= geom.length * np.round(d[:, 1] / geom.length)
    hit = (d**2).sum(axis=1) < (radius[i] + radius[j] + gap) ** 2
    return pairs[hit]


def check_no_overlap(
    x: np.ndarray, radius: np.ndarray, geom: Geometry, where: str, tol: float = 0.0
) -> None:
    """No two discs overlapping by more than ``tol``."""
    pairs = overlapping_pairs(x, radius, geom, -tol)
    if len(pairs):
        i, j = pairs[0] + 1
        what = "overlap" if tol == 0 else f"overlap by more than {tol:.3g} cm"
        raise InputError(f"{where}: particles {i} and {j} {what} ({len(pairs)} such pairs)")
