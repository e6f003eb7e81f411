"""Tube and hopper geometry in docs/design.md coordinates: one class per shape.

Flow axis y in [0, L), gravity along -y. A tube has side walls x = 0 and x = W.
A hopper's bottom opening spans x in [0, W0] at y = 0 and its walls are the lines
x = -y tan(theta) and x = W0 + y tan(theta), so W(y) = W0 + 2 y tan(theta)
(paper, section "Density waves in hoppers").
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np


@dataclass(frozen=True)
class Geometry(ABC):
    """The domain of a run: flow axis y in [0, ``length``), ``width`` across at y = 0,
    periodic in y or open at the bottom. One subclass per shape (:data:`GEOMETRIES`);
    each answers for its walls, its cross-section and its packing bounds, so nothing
    else branches on the shape (a 3-D cylinder or cone is one more class)."""

    length: float
    width: float
    periodic: bool = True

    #: ``geometry.kind`` of the class
    kind: ClassVar[str] = ""
    #: positions and velocities are (N, dimension) arrays
    dimension: ClassVar[int] = 2
    #: the flow (and gravity) axis: y
    axis: ClassVar[int] = 1
    #: the box's extent along the axis the 2-d discs do not use (``zlo zhi``)
    z_extent: ClassVar[tuple[float, float]] = (-0.5, 0.5)

    @property
    @abstractmethod
    def half_angle_deg(self) -> float:
        """The walls' angle theta from the vertical (0: parallel walls)."""

    @property
    def tan_theta(self) -> float:
        return math.tan(math.radians(self.half_angle_deg))

    @property
    def boundary(self) -> str:
        """``geometry.boundary``: "periodic" or "open"."""
        return "periodic" if self.periodic else "open"

    @property
    def label(self) -> str:
        """The shape in a picture's title, e.g. "tube" or "hopper 10 deg"."""
        return self.kind

    @property
    def plane_walls(self) -> bool:
        """The deck's walls are LAMMPS ``xplane`` walls and its bins the box's
        (``walls_tube.lmp``): a periodic tube. Otherwise the walls are half-planes through
        (0, 0) and (width, 0) bounded in y, with bins over [0, L) (``walls_hopper.lmp``)."""
        return False

    @property
    def parallel_walls(self) -> bool:
        """Walls parallel to the flow: a start with no agitation never has a contact."""
        return self.half_angle_deg == 0

    @classmethod
    def from_section(cls, table: dict) -> Geometry:
        """The shape of a resolved ``[geometry]`` table of its kind."""
        return cls(table["length"], table["width"], table["boundary"] == "periodic")

    def to_section(self) -> dict[str, object]:
        """The ``[geometry]`` table of the resolved spec."""
        return {
            "kind": self.kind,
            "length": self.length,
            "width": self.width,
            "half_angle_deg": self.half_angle_deg,
            "boundary": self.boundary,
        }

    def x_limits(self, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Left and right wall positions at height ``y``."""
        y = np.asarray(y, dtype=float)
        t = self.tan_theta
        return -y * t, self.width + y * t

    def inner_x_limits(
        self, y: np.ndarray | float, clearance: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Where the centre of a disc of radius ``clearance`` may be at height ``y``
        without touching a wall: the wall positions moved inwards by
        clearance / cos(theta) (the perpendicular distance to an inclined wall is
        the horizontal one times cos(theta)). For a tube this is lo + r, hi - r."""
        lo, hi = self.x_limits(y)
        inset = np.asarray(clearance, dtype=float) / math.cos(math.radians(self.half_angle_deg))
        return lo + inset, hi - inset

    def wall_distances(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed perpendicular distances of points from the left and right walls,
        positive inside the geometry."""
        lo, hi = self.x_limits(y)
        c = math.cos(math.radians(self.half_angle_deg))
        return (np.asarray(x, dtype=float) - lo) * c, (hi - np.asarray(x, dtype=float)) * c

    def width_at(self, y: np.ndarray | float) -> np.ndarray:
        """W(y) = W0 + 2 y tan(theta)."""
        lo, hi = self.x_limits(y)
        return hi - lo

    def bin_edges(self, bin_height: float) -> np.ndarray:
        """Equal bins along y: the number of bins is L / bin_height rounded to the nearest
        integer (at least 1), and the height adjusted so they tile [0, L) exactly."""
        nbins = max(1, round(self.length / bin_height))
        return np.linspace(0.0, self.length, nbins + 1)

    def bin_areas(self, edges: np.ndarray) -> np.ndarray:
        """Area of each bin (the cross-section integrated over it): the integral of W(y)
        (exact for straight walls)."""
        edges = np.asarray(edges, dtype=float)
        mid = 0.5 * (edges[1:] + edges[:-1])
        return np.diff(edges) * self.width_at(mid)

    def x_extent(self) -> tuple[float, float]:
        """Smallest and largest x inside the geometry over y in [0, L]."""
        lo, hi = self.x_limits(self.length)
        return float(min(0.0, lo)), float(max(self.width, hi))

    @property
    def has_lid(self) -> bool:
        """A periodic hopper's top is closed by a lid y = L over its shoulders x < 0
        and x > W0: only the part above the bottom opening continues across the
        periodic seam (``lammps_templates/walls_hopper.lmp``, "a lid over the shoulders")."""
        return self.periodic and self.half_angle_deg > 0

    def lid_clearance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance of points (x, y) in [0, L) from the lid (inf where there is none):
        L - y above the shoulders, the distance to the lid's inner corners (0, L)
        and (W0, L) above the opening."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if not self.has_lid:
            return np.full(np.broadcast(x, y).shape, np.inf)
        below = self.length - y
        left = np.where(x <= 0.0, below, np.hypot(x, below))
        right = np.where(x >= self.width, below, np.hypot(x - self.width, below))
        return np.minimum(left, right)


@dataclass(frozen=True)
class Tube(Geometry):
    """A vertical channel of constant width W: side walls x = 0 and x = W (the paper's
    section "Waves without static friction")."""

    kind: ClassVar[str] = "tube"

    @property
    def half_angle_deg(self) -> float:
        return 0.0

    @property
    def plane_walls(self) -> bool:
        return self.periodic


@dataclass(frozen=True)
class Hopper(Geometry):
    """Two walls opening upward at ``half_angle_deg`` from the bottom opening W0 = ``width``
    (the paper's section "Density waves in hoppers")."""

    half_angle: float = 0.0
    kind: ClassVar[str] = "hopper"

    @property
    def half_angle_deg(self) -> float:
        return self.half_angle

    @classmethod
    def from_section(cls, table: dict) -> Hopper:
        periodic = table["boundary"] == "periodic"
        return cls(table["length"], table["width"], periodic, table["half_angle_deg"])

    @property
    def label(self) -> str:
        return f"{self.kind} {self.half_angle_deg:g} deg"


#: ``geometry.kind`` -> its class
GEOMETRIES: dict[str, type[Geometry]] = {cls.kind: cls for cls in (Tube, Hopper)}


def geometry_from_section(table: dict) -> Geometry:
    """The geometry of a resolved ``[geometry]`` table (its ``kind`` picks the class)."""
    return GEOMETRIES[table["kind"]].from_section(table)


#: ``particles.mass``: how a particle's mass follows from its radius and ``density``.
MASS_CONVENTIONS = ("disc", "sphere")


def particle_mass(radius: np.ndarray, density: float, convention: str = "disc") -> np.ndarray:
    """Mass of each particle: the one place granwaves computes it (``particles.mass``).

    ``"disc"``: ``density * pi r**2`` (areal density), as ``set ... density/disc``
    (src/set.cpp: ``rmass = MY_PI * r * r * density``). ``"sphere"``: ``4/3 pi r**3 *
    density`` (volume density), as ``set ... density`` even with ``dimension 2``
    (``rmass = 4.0 * MY_PI / 3.0 * r * r * r * density``). Both are evaluated in
    LAMMPS's order, so the masses agree bit for bit.
    """
    r = np.asarray(radius, dtype=float)
    if convention == "disc":
        return math.pi * r * r * density
    if convention == "sphere":
        return 4.0 * math.pi / 3.0 * r * r * r * density
    raise ValueError(f"unknown mass convention {convention!r}; known: {MASS_CONVENTIONS}")


def disc_mass(radius: np.ndarray, density: float) -> np.ndarray:
    """Mass of 2-D discs, ``density * pi * r**2``: :func:`particle_mass` of ``"disc"``."""
    return particle_mass(radius, density, "disc")
