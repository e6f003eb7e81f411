"""The pour of ``particles.init = "settled"`` (:mod:`granwaves.engines.settle`): the column the
discs are poured into, and where in it they start.

A geometry whose discs cover more than :data:`POUR_MAX_FRACTION` of its area cannot
start a pour (the open hoppers of Fig. mdohop: their lattice counts cover 74-76 %): the
discs are then poured from a taller temporary column, the same walls continued above
y = L (:func:`pour_length`). In a hopper the pour is spaced by area, not by height
(:func:`area_heights`), so its narrow bottom is not packed as densely as its wide top.
Only numpy and the geometry here: :mod:`granwaves.packing` places the discs.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from granwaves.geometry import Geometry

#: the pour covers at most this fraction of its column's area (else the column is taller)
POUR_MAX_FRACTION = 0.5


def height_of_area(geom: Geometry, area: np.ndarray | float) -> np.ndarray:
    """The height y whose cross-section below holds ``area``: W0 y + tan(theta) y^2 = area
    (straight walls, continued above L)."""
    w0, t = geom.width, geom.tan_theta
    area = np.asarray(area, dtype=float)
    return area / w0 if t == 0 else (-w0 + np.sqrt(w0 * w0 + 4.0 * t * area)) / (2.0 * t)


def pour_length(geom: Geometry, radii: np.ndarray) -> float:
    """The pour column's height: ``geom.length`` when the discs cover at most
    :data:`POUR_MAX_FRACTION` of the geometry's area, else the height h (a whole number of
    centimetres) whose area, the walls continued above L, holds them at that fraction:
    h W0 + h^2 tan(theta) = sum(pi r^2) / POUR_MAX_FRACTION."""
    need = float(np.sum(np.pi * np.asarray(radii) ** 2)) / POUR_MAX_FRACTION
    if geom.dimension != 2 or need <= geom.length * (geom.width + geom.length * geom.tan_theta):
        return float(geom.length)
    return float(np.ceil(height_of_area(geom, need)))


def pour_geometry(geom: Geometry, radii: np.ndarray) -> Geometry:
    """The column the discs are poured into (:func:`pour_length`): the run's geometry,
    taller when needed (its walls continued above y = L)."""
    length = pour_length(geom, radii)
    return geom if length == geom.length else replace(geom, length=length)


def area_heights(geom: Geometry, n: int) -> np.ndarray:
    """The heights of n discs at equal steps of the area below them: y_i solves
    W0 y + tan(theta) y^2 = (i + 1/2) A / N (for a tube: (i + 1/2) L / N); in a 3-d
    cone at equal steps of the volume below them (``Cone.height_of_volume``)."""
    h = geom.length
    if geom.dimension == 3:
        return geom.height_of_volume((np.arange(n) + 0.5) / n * geom.area)
    return height_of_area(geom, (np.arange(n) + 0.5) / n * h * (geom.width + h * geom.tan_theta))
