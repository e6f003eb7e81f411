"""The walls of a geometry as a surface mesh (points, quads) for viewers.

The coordinates are docs/design.md's: the flow axis is y, gravity along -y.

* the 2-d tube (paper, Fig. mdtube): the planes x = 0 and x = W over 0 <= y <= L;
* the 2-d wedge hopper (section "Density waves in hoppers"): the planes x = -y tan(theta)
  and x = W0 + y tan(theta) over 0 <= y <= L, and a periodic hopper's lid y = L over its
  shoulders (from each wall's top to the opening's edge, as the decks' lid);
* the 3-d pipe (and any shape round about x = z = D/2): the surface of radius R(y) about
  that axis over 0 <= y <= L, as :data:`SEGMENTS` quads around.

The discs of a 2-d run sit at z = 0; their walls are drawn as strips of the largest
disc's diameter across z, so a viewer shows discs (as spheres) between two strips.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granwaves.geometry import Geometry

#: quads around a round wall (the chord's sag, 1 - cos(pi/64) = 0.12 % of the radius)
SEGMENTS = 64


@dataclass(frozen=True)
class WallSurface:
    """Points (P, 3) and quads (Q, 4, point indices); ``names`` per quad, which wall."""

    points: np.ndarray
    quads: np.ndarray
    names: tuple[str, ...]

    @property
    def wall_ids(self) -> np.ndarray:
        """Per quad: the index of its wall's name in ``sorted(set(names))``."""
        order = sorted(set(self.names))
        return np.array([order.index(n) for n in self.names], dtype=np.int32)


def _strips(segments: list[tuple[str, tuple[float, float], tuple[float, float]]], half: float):
    """Each x-y segment (name, p0, p1) as one quad spanning z in [-half, half]."""
    points, quads, names = [], [], []
    for name, (x0, y0), (x1, y1) in segments:
        k = len(points)
        points += [(x0, y0, -half), (x1, y1, -half), (x1, y1, half), (x0, y0, half)]
        quads.append((k, k + 1, k + 2, k + 3))
        names.append(name)
    return WallSurface(np.array(points, dtype=float), np.array(quads, dtype=np.int64), tuple(names))


def _round(geom: Geometry) -> WallSurface:
    """The surface of radius R(y) about x = z = D/2 between y = 0 and L."""
    phi = np.arange(SEGMENTS) * (2.0 * math.pi / SEGMENTS)
    c = geom.centre
    rings = []
    for y in (0.0, geom.length):
        r = float(geom.radius_at(y))
        rings.append(
            np.column_stack([c + r * np.cos(phi), np.full(SEGMENTS, y), c + r * np.sin(phi)])
        )
    i = np.arange(SEGMENTS)
    j = (i + 1) % SEGMENTS
    quads = np.column_stack([i, j, j + SEGMENTS, i + SEGMENTS])
    return WallSurface(np.vstack(rings), quads, ("wall",) * SEGMENTS)


def wall_surface(geom: Geometry, largest_radius: float) -> WallSurface:
    """The walls of ``geom`` (2-d strips ``largest_radius`` either side of z = 0)."""
    if geom.dimension == 3:
        return _round(geom)
    length = geom.length
    lo, hi = geom.x_limits(0.0)
    top_lo, top_hi = geom.x_limits(length)
    segments = [
        ("left", (float(lo), 0.0), (float(top_lo), length)),
        ("right", (float(hi), 0.0), (float(top_hi), length)),
    ]
    if geom.has_lid:  # the lid over the shoulders x < 0 and x > W0 at y = L
        segments += [
            ("lid", (float(top_lo), length), (float(lo), length)),
            ("lid", (float(hi), length), (float(top_hi), length)),
        ]
    return _strips(segments, largest_radius)
