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

from granwaves.errors import InputError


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
    #: the coordinates' names, e.g. the columns x,y,vx,vy of an ``init = "file"`` CSV
    coordinates: ClassVar[tuple[str, ...]] = ("x", "y")
    #: LAMMPS ``boundary`` flags x y z: walls bound x, y is periodic (an open bottom parks
    #: its outflow inside the box, lammps_templates/walls_hopper.lmp), z periodic in 2-d
    lammps_boundary: ClassVar[str] = "f p p"
    #: the template (lammps_templates/) of the deck's lines that depend on the dimension:
    #: sections [boundary] (the flags' line), [planar] (the 2-d-only commands), [particles]
    space_template: ClassVar[str] = "plane.lmp"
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
    def dump_boundary(self) -> str:
        """The boundary flags as a dump's ``ITEM: BOX BOUNDS`` prints them ("ff pp pp")."""
        return " ".join(2 * flag for flag in self.lammps_boundary.split())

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
    def wall_template(self) -> str:
        """The recipe (lammps_templates/) of the deck's walls and bins: ``walls_tube.lmp``
        for :attr:`plane_walls`, else ``walls_hopper.lmp`` (half-planes, lid, parking)."""
        return "walls_tube.lmp" if self.plane_walls else "walls_hopper.lmp"

    def deck_parameters(self) -> dict[str, float]:
        """The numbers of the recipe's ``[parameters]`` section (its index variables)."""
        if self.plane_walls:
            return {"width": self.width}
        return {"length": self.length, "width": self.width, "half_angle": self.half_angle_deg}

    @property
    def parallel_walls(self) -> bool:
        """Walls parallel to the flow: a start with no agitation never has a contact."""
        return self.half_angle_deg == 0

    def wall_r_eff(self, radius: float) -> float:
        """R_eff of a particle of ``radius`` touching the wall as LAMMPS computes it: the
        radius itself at a flat wall (a curved 3-d wall answers its own)."""
        return radius

    #: what ``geometry.width`` is for the shape (in error messages)
    width_name: ClassVar[str] = "width"

    @classmethod
    def check_section(cls, table: dict, largest_diameter: float) -> None:
        """InputError naming the key when a resolved ``[geometry]`` table of this kind is
        impossible: its angle (:meth:`check_angle`), or no room across for the largest
        particle (``largest_diameter`` = 2 (radius_mean + 3 radius_sd))."""
        cls.check_angle(table["half_angle_deg"])
        if table["width"] <= largest_diameter:
            raise InputError(
                f"geometry.width={table['width']} ({cls.width_name}) is not wider than the "
                f"largest particle (diameter {largest_diameter:.4g} = 2 (radius_mean + 3 "
                "radius_sd))"
            )

    @classmethod
    @abstractmethod
    def check_angle(cls, theta: float) -> None:
        """InputError unless ``geometry.half_angle_deg`` suits the shape."""

    @property
    def area(self) -> float:
        """The domain's area over [0, L): W0 L + tan(theta) L^2 (a trapezoid for hoppers)."""
        return self.width * self.length + self.tan_theta * self.length**2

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
            "dimension": self.dimension,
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

    # ---- the starts (granwaves.packing asks these; a 3-d shape answers them itself) ----

    def spaced_start(self, ys: np.ndarray, clearance: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(N, dimension) positions at heights ``ys``, across the free width by the numbers
        ``u`` in [0, 1) (0: touching the left wall at ``clearance``, 1: the right)."""
        lo, hi = self.x_limits(ys)
        inset = np.asarray(clearance, dtype=float) / self._cos_theta  # inclined walls
        xs = lo + inset + u * (hi - lo - 2 * inset)
        return np.column_stack([xs, ys])

    def lattice_layer(self, y: float, spacing: float) -> list[tuple[float, ...]]:
        """The sites of a square lattice of ``spacing`` at height ``y``, centred across."""
        lo, hi = self.x_limits(y)
        cols = int(np.floor((hi - lo) / spacing + 1e-9))
        offset = lo + 0.5 * ((hi - lo) - (cols - 1) * spacing)
        return [(offset + c * spacing, y) for c in range(cols)]

    def rows_start(self, radii: np.ndarray, gap: float) -> np.ndarray:
        """Discs in id order, left to right in rows from the bottom, each at its own
        diameter (plus ``gap``) from the last; a row as high as its largest disc.
        InputError when the rows do not fit below L."""
        x = np.empty((len(radii), self.dimension))
        k, base = 0, 0.0
        while k < len(radii):
            row: list[int] = []
            y = base + float(radii[k]) + gap
            lo, hi = self.inner_x_limits(np.array([y]), np.array([radii[k]]))
            cursor = float(lo[0]) + gap
            while k < len(radii):
                r = float(radii[k])
                lo_k, hi_k = self.inner_x_limits(np.array([y]), np.array([r]))
                cx = max(cursor + r, float(lo_k[0]) + gap)
                if cx > float(hi_k[0]) - gap:
                    break
                row.append(k)
                x[k] = (cx, 0.0)
                cursor, k = cx + r + gap, k + 1
            if not row:
                raise InputError("particles.count: a disc is wider than the geometry")
            top = max(float(radii[i]) for i in row)
            x[row, 1] = base + top + gap
            base += 2.0 * top + 2.0 * gap
            if base > self.length:
                raise InputError(
                    f"particles.count={len(radii)} discs do not fit in rows below "
                    f"geometry.length = {self.length:g}; reduce particles.count"
                )
        return x

    def confine(self, x: np.ndarray, radii: np.ndarray, gap: float) -> bool:
        """Move the centres in ``x`` (in place) to at least ``radii`` + ``gap`` from the walls;
        True if any moved."""
        left, right = self.inner_x_limits(x[:, 1], radii)
        left = left + gap / self._cos_theta
        right = right - gap / self._cos_theta
        if not ((x[:, 0] < left) | (x[:, 0] > right)).any():
            return False
        x[:, 0] = np.clip(x[:, 0], left, right)
        return True

    def outside(self, x: np.ndarray, reach: np.ndarray) -> np.ndarray:
        """Which centres ``x`` lie outside [0, L) or closer than ``reach`` to a wall or lid."""
        y = x[:, 1]
        lo, hi = self.inner_x_limits(y, reach)  # perpendicular clearance from inclined walls
        bad = (y < 0) | (y >= self.length) | (x[:, 0] < lo) | (x[:, 0] > hi)
        return bad | self.touches_lid(x, reach)  # a periodic hopper's lid

    def covered_fraction(self, radii: np.ndarray) -> float:
        """The fraction of the domain's area the discs cover (the sum of pi r^2 over
        W0 L + tan(theta) L^2)."""
        return float(np.pi * (radii**2).sum()) / self.area

    def touches_lid(self, x: np.ndarray, clearance: np.ndarray) -> np.ndarray:
        """Which centres ``x`` are closer than ``clearance`` to a periodic hopper's lid."""
        return self.lid_clearance(x[:, 0], x[:, 1]) < clearance

    def off_the_lid(self, x: np.ndarray, clearance: np.ndarray) -> np.ndarray | None:
        """Displacements that move discs touching a periodic hopper's lid (y = L over
        the shoulders, corners at (0, L) and (W0, L)) just clear of it; None if none does."""
        dist = self.lid_clearance(x[:, 0], x[:, 1])
        hit = dist < clearance
        if not hit.any():
            return None
        push = np.zeros_like(x)
        i = np.flatnonzero(hit)
        for corner in (0.0, self.width):
            d = x[i] - np.array([corner, self.length])
            norm = np.hypot(d[:, 0], d[:, 1])
            # above the opening (0 < x < W0) the nearest point of the lid is a corner
            near = (x[i, 0] > 0.0) & (x[i, 0] < self.width) & np.isclose(norm, dist[i])
            k = i[near]
            u = d[near] / np.maximum(norm[near], 1e-12)[:, None]
            push[k] = u * (clearance[k] - norm[near])[:, None] * 1.01
        flat = (x[i, 0] <= 0.0) | (x[i, 0] >= self.width)
        push[i[flat], 1] = -(clearance[i[flat]] - dist[i[flat]]) * 1.01
        return push

    def expected_fraction(self, count: int, radius_mean: float, radius_sd: float) -> float:
        """The fraction of the area ``count`` discs of Gaussian radii would cover:
        pi N <r^2> / area, <r^2> = mean^2 + sd^2 (:func:`granwaves.scenario.area_fraction`)."""
        return count * math.pi * (radius_mean**2 + radius_sd**2) / self.area

    @property
    def _cos_theta(self) -> float:
        """cos(theta): 1.0 exactly for a tube, so tube packings are unchanged bit for bit."""
        return math.cos(math.radians(self.half_angle_deg))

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


class StraightWalls:
    """Walls parallel to the axis (the 2-d tube, the 3-d pipe): half-angle 0."""

    @classmethod
    def check_angle(cls, theta: float) -> None:
        if theta != 0:
            raise InputError('geometry.half_angle_deg must be 0 for a tube; use kind = "hopper"')

    @property
    def half_angle_deg(self) -> float:
        return 0.0


@dataclass(frozen=True)
class OpeningWalls:
    """Walls opening upward at ``half_angle`` degrees from the bottom opening (the 2-d
    hopper, the 3-d cone)."""

    half_angle: float = 0.0

    @classmethod
    def check_angle(cls, theta: float) -> None:
        if not 0 <= theta < 90:
            raise InputError(f"geometry.half_angle_deg must be in [0, 90), got {theta}")

    @property
    def half_angle_deg(self) -> float:
        return self.half_angle

    @classmethod
    def from_section(cls, table: dict):
        periodic = table["boundary"] == "periodic"
        return cls(table["length"], table["width"], periodic, table["half_angle_deg"])


@dataclass(frozen=True)
class Tube(StraightWalls, Geometry):
    """A vertical channel of constant width W: side walls x = 0 and x = W (the paper's
    section "Waves without static friction")."""

    kind: ClassVar[str] = "tube"

    @property
    def plane_walls(self) -> bool:
        return self.periodic


@dataclass(frozen=True)
class Hopper(OpeningWalls, Geometry):
    """Two walls opening upward at ``half_angle_deg`` from the bottom opening W0 = ``width``
    (the paper's section "Density waves in hoppers")."""

    kind: ClassVar[str] = "hopper"
    width_name: ClassVar[str] = "bottom opening"

    @property
    def label(self) -> str:
        return f"{self.kind} {self.half_angle_deg:g} deg"


#: ``geometry.kind`` -> its class
GEOMETRIES: dict[str, type[Geometry]] = {cls.kind: cls for cls in (Tube, Hopper)}


def geometry_from_section(table: dict) -> Geometry:
    """The 2-d geometry of a resolved ``[geometry]`` table (its ``kind`` picks the class;
    every dimension: :func:`granwaves.model.shapes3d.shape_from_section`)."""
    if table.get("dimension", 2) != 2:
        raise ValueError("a 3-d [geometry] table: use granwaves.model.shapes3d.shape_from_section")
    return GEOMETRIES[table["kind"]].from_section(table)


#: ``particles.mass``: how a particle's mass follows from its radius and ``density`` (the
#: default is :data:`granwaves.model.schema.SCHEMA`'s, the one place defaults live).
MASS_CONVENTIONS = ("disc", "sphere")


def particle_mass(radius: np.ndarray, density: float, convention: str) -> np.ndarray:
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
