"""Particle arrays of the reference DEM (what LAMMPS keeps in ``atom->x, v, radius, rmass``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwaves.geometry import particle_mass
from granwaves.model.schema import DEFAULT_MASS


@dataclass
class ParticleState:
    """Positions ``x`` (N, 2), velocities ``v`` (N, 2), ``radius``, ``mass``, ``ids``, ``types``.

    ``ids`` are LAMMPS atom tags (1..N by default); particles are always kept in
    increasing id order, so pair keys built from ids sort like pair indices.
    ``types`` are LAMMPS atom types (1 by default; radius classes otherwise).
    """

    x: np.ndarray
    v: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    ids: np.ndarray
    types: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.types is None:
            self.types = np.ones(len(self.x), dtype=np.int64)

    @classmethod
    def from_arrays(
        cls,
        x: np.ndarray,
        v: np.ndarray | None,
        radius: np.ndarray,
        mass: np.ndarray | None = None,
        density: float = 1.0,
        ids: np.ndarray | None = None,
        types: np.ndarray | None = None,
        mass_convention: str = DEFAULT_MASS,
    ) -> ParticleState:
        """Copy and validate arrays; ``mass`` defaults to :func:`particle_mass` of ``density``
        and ``mass_convention`` (``particles.mass``: disc or sphere), ``types`` to 1."""
        x = np.array(x, dtype=float, copy=True).reshape(-1, 2)
        n = len(x)
        v = np.zeros((n, 2)) if v is None else np.array(v, dtype=float, copy=True).reshape(n, 2)
        radius = np.array(radius, dtype=float, copy=True).reshape(n)
        if np.any(radius <= 0):
            raise ValueError("radii must be positive")
        if mass is None:
            mass = particle_mass(radius, density, mass_convention)
        mass = np.array(mass, dtype=float, copy=True).reshape(n)
        if np.any(mass <= 0):
            raise ValueError("masses must be positive")
        ids = np.arange(1, n + 1, dtype=np.int64) if ids is None else np.asarray(ids, np.int64)
        if len(ids) != n or np.any(np.diff(ids) <= 0) or (n and (ids[0] < 0 or ids[-1] >= 2**31)):
            raise ValueError("ids must be strictly increasing in [0, 2**31), one per particle")
        types = np.ones(n, np.int64) if types is None else np.array(types, np.int64, copy=True)
        if types.shape != (n,) or (n and types.min() < 1):
            raise ValueError("types must be one integer >= 1 per particle")
        return cls(x, v, radius, mass, ids.copy(), types)

    @property
    def n(self) -> int:
        return len(self.x)

    def keep(self, mask: np.ndarray) -> None:
        """Drop the particles where ``mask`` is False (order is preserved)."""
        self.x = self.x[mask]
        self.v = self.v[mask]
        self.radius = self.radius[mask]
        self.mass = self.mass[mask]
        self.ids = self.ids[mask]
        self.types = self.types[mask]


def gaussian_radii(
    n: int, mean: float, sd: float, rng: np.random.Generator, clip_sd: float = 3.0
) -> np.ndarray:
    """Radii drawn from N(mean, sd), redrawn outside mean +- clip_sd * sd (paper: 0.1, 0.02)."""
    if mean <= 0 or sd < 0 or clip_sd * sd >= mean:
        raise ValueError("need mean > 0, sd >= 0 and mean - clip_sd * sd > 0")
    r = rng.normal(mean, sd, n)
    bad = np.abs(r - mean) > clip_sd * sd
    while bad.any():
        r[bad] = rng.normal(mean, sd, int(bad.sum()))
        bad = np.abs(r - mean) > clip_sd * sd
    return r


def spread_without_overlap(
    radius: np.ndarray,
    width: float,
    length: float,
    rng: np.random.Generator,
    periodic: bool = True,
    max_tries: int = 20000,
) -> np.ndarray:
    """Random sequential placement of discs inside [0, W] x [0, L) with no overlap.

    Discs are placed largest first, each at up to ``max_tries`` uniform positions
    clear of the walls, of the discs already placed and (``periodic``) of their
    images across y = 0 / L; raises ``ValueError`` when a disc does not fit.
    Placed discs are binned on a grid of cells 2 r_max wide, so each try looks at
    the 3 x 3 cells around it only. The positions (N, 2) follow the order of ``radius``.
    """
    radius = np.asarray(radius, dtype=float)
    n = len(radius)
    order = np.argsort(-radius, kind="stable")
    rad = radius[order]
    placed = np.empty((n, 2))
    if n == 0:
        return placed
    cell = 2.0 * float(rad[0])
    ncx = max(1, int(width / cell))
    ncy = max(1, int(length / cell))
    wx, wy = width / ncx, length / ncy
    grid: dict[tuple[int, int], list[int]] = {}
    for k in range(n):
        rk = rad[k]
        if 2 * rk >= width or (not periodic and 2 * rk >= length):
            raise ValueError(f"a disc of radius {rk} does not fit in {width} x {length}")
        ylo, yhi = (0.0, length) if periodic else (rk, length - rk)
        for _ in range(max_tries):
            p = np.array([rng.uniform(rk, width - rk), rng.uniform(ylo, yhi)])
            cx = min(int(p[0] / wx), ncx - 1)
            cy = min(int(p[1] / wy), ncy - 1)
            near: list[int] = []
            for oy in (-1, 0, 1):
                ky = (cy + oy) % ncy if periodic else cy + oy
                for ox in (-1, 0, 1):
                    near.extend(grid.get((cx + ox, ky), ()))
            if near:
                idx = np.fromiter(set(near), dtype=np.int64)
                d = placed[idx] - p
                if periodic:
                    d[:, 1] -= length * np.round(d[:, 1] / length)
                if np.any(d[:, 0] ** 2 + d[:, 1] ** 2 < (rad[idx] + rk) ** 2):
                    continue
            placed[k] = p
            grid.setdefault((cx, cy), []).append(k)
            break
        else:
            raise ValueError(f"could not place disc {k + 1} of {n} without overlap")
    x = np.empty((n, 2))
    x[order] = placed
    return x
