"""The 3-d shapes (issue 25): a cylindrical pipe and a conical hopper, in docs/design.md's
coordinates: the flow axis is y in every dimension, gravity along -y.

The pipe (``geometry.kind = "tube"``, ``geometry.dimension = 3``) is the cylinder of
diameter D = ``geometry.width`` about the line x = z = D/2 (so x and z span [0, D], as
the 2-d tube's x spans [0, W]). The cone (``kind = "hopper"``) has its bottom opening of
diameter D0 = ``geometry.width`` at y = 0 and the wall radius R(y) = D0/2 + y tan(theta)
about the same line x = z = D0/2, open at the bottom (its deck: ``walls_cone.lmp``;
a periodic cone is refused, :meth:`Cone.check_section`). Positions are (N, 3) arrays
(x, y, z); the fields' "area" of a bin is its volume, so count / area is a number
density and ``mass / (density area)`` the packing fraction of spheres of
``particles.mass = "sphere"``.

These classes live in the model package (the scenario's typed objects) and not in
:mod:`granwaves.geometry`, which stays the 2-d one (and the base class): importing both
from one place keeps the import graph's layers. :func:`shape_from_section` picks the class
of any ``[geometry]`` table by its kind and dimension.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from granwaves.errors import InputError
from granwaves.geometry import GEOMETRIES, Geometry, OpeningWalls, StraightWalls

#: the golden angle (rad): the azimuths of the spaced start (Vogel's spiral)
GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


@dataclass(frozen=True)
class Round(Geometry):
    """A 3-d shape round about the axis x = z = width/2: R(y) = width/2 + y tan(theta)."""

    dimension: ClassVar[int] = 3
    coordinates: ClassVar[tuple[str, ...]] = ("x", "y", "z")
    #: x and z are bounded by the round wall (its region in the box), y periodic
    lammps_boundary: ClassVar[str] = "f p f"
    space_template: ClassVar[str] = "space3d.lmp"
    width_name: ClassVar[str] = "diameter"
    #: the deck model's ``Walls.style`` (granwaves.deck.model)
    wall_style: ClassVar[str] = ""

    @property
    def centre(self) -> float:
        """x = z of the axis."""
        return 0.5 * self.width

    @property
    def plane_walls(self) -> bool:
        return False

    @property
    def has_lid(self) -> bool:
        return False

    def radius_at(self, y: np.ndarray | float) -> np.ndarray:
        """The wall's radius at height ``y``: D/2 + y tan(theta)."""
        return 0.5 * self.width + np.asarray(y, dtype=float) * self.tan_theta

    def radial(self, x: np.ndarray) -> np.ndarray:
        """Distance of points (N, 3) from the axis."""
        return np.hypot(x[:, 0] - self.centre, x[:, 2] - self.centre)

    def wall_distance(self, x: np.ndarray) -> np.ndarray:
        """Signed perpendicular distance of points (N, 3) from the wall, positive inside:
        (R(y) - rho) cos(theta)."""
        return (self.radius_at(x[:, 1]) - self.radial(x)) * self._cos_theta

    def x_limits(self, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The cross-section's extent along x at height ``y`` (the same along z)."""
        r = self.radius_at(y)
        return self.centre - r, self.centre + r

    def width_at(self, y: np.ndarray | float) -> np.ndarray:
        """The wall's diameter 2 R(y)."""
        return 2.0 * self.radius_at(y)

    def cross_section(self, y: np.ndarray | float) -> np.ndarray:
        """pi R(y)^2."""
        return math.pi * self.radius_at(y) ** 2

    @property
    def area(self) -> float:
        """The domain's volume over [0, L) (a cylinder, or the cone's frustum)."""
        return float(self.bin_areas(np.array([0.0, self.length]))[0])

    def bin_areas(self, edges: np.ndarray) -> np.ndarray:
        """The volume of each slice: pi h (R0^2 + R0 R1 + R1^2) / 3 (exact for a frustum;
        pi R^2 h for the pipe)."""
        edges = np.asarray(edges, dtype=float)
        r0, r1 = self.radius_at(edges[:-1]), self.radius_at(edges[1:])
        return math.pi * np.diff(edges) * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0

    def covered_fraction(self, radii: np.ndarray) -> float:
        """The packing fraction: sum of 4/3 pi r^3 over the volume."""
        return float(4.0 / 3.0 * np.pi * (np.asarray(radii) ** 3).sum()) / self.area

    def expected_fraction(self, count: int, radius_mean: float, radius_sd: float) -> float:
        """4/3 pi N <r^3> / volume, <r^3> = mean^3 + 3 mean sd^2 (Gaussian radii)."""
        r3 = radius_mean**3 + 3.0 * radius_mean * radius_sd**2
        return count * 4.0 / 3.0 * math.pi * r3 / self.area

    def _inner_radius(self, y: np.ndarray, clearance: np.ndarray | float) -> np.ndarray:
        """How far from the axis the centre of a sphere of radius ``clearance`` may be."""
        return self.radius_at(y) - np.asarray(clearance, dtype=float) / self._cos_theta

    def spaced_start(self, ys: np.ndarray, clearance: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(N, 3) positions at heights ``ys``: across the free disc by Vogel's spiral,
        rho = rho_max sqrt(u) (``u`` in [0, 1): equal areas), azimuth i x golden angle, so
        consecutive spheres land far apart."""
        rho = np.maximum(self._inner_radius(ys, clearance), 0.0) * np.sqrt(u)
        phi = np.arange(len(ys)) * GOLDEN_ANGLE
        c = self.centre
        return np.column_stack([c + rho * np.cos(phi), ys, c + rho * np.sin(phi)])

    def lattice_layer(self, y: float, spacing: float) -> list[tuple[float, ...]]:
        """The sites of a square lattice of ``spacing`` at height ``y`` that keep a sphere
        of diameter ``spacing`` inside the wall, centred on the axis."""
        reach = float(self._inner_radius(np.array([y]), 0.5 * spacing)[0])
        k = int(np.floor(reach / spacing + 1e-9))
        offsets = np.arange(-k, k + 1) * spacing
        sites = []
        for dx in offsets:
            for dz in offsets:
                if math.hypot(dx, dz) <= reach + 1e-12:
                    sites.append((self.centre + dx, y, self.centre + dz))
        return sites

    def rows_start(self, radii: np.ndarray, gap: float) -> np.ndarray:
        """The lattice start's fallback: layers of a square lattice of the largest
        diameter plus ``gap`` (overlap-free for any radii). InputError when too few fit."""
        spacing = 2.0 * float(np.max(radii)) + gap
        sites: list[tuple[float, ...]] = []
        y = 0.5 * spacing
        while len(sites) < len(radii) and y < self.length - 0.5 * spacing:
            sites.extend(self.lattice_layer(y, spacing))
            y += spacing
        if len(sites) < len(radii):
            raise InputError(
                f"particles.count={len(radii)} spheres do not fit in layers below "
                f"geometry.length = {self.length:g}; reduce particles.count"
            )
        return np.array(sites[: len(radii)], dtype=float)

    def confine(self, x: np.ndarray, radii: np.ndarray, gap: float) -> bool:
        """Move centres (in place) radially to at least ``radii`` + ``gap`` from the wall."""
        limit = np.maximum(self._inner_radius(x[:, 1], radii + gap), 0.0)
        rho = self.radial(x)
        out = rho > limit
        if not out.any():
            return False
        scale = limit[out] / rho[out]
        for k in (0, 2):
            x[out, k] = self.centre + (x[out, k] - self.centre) * scale
        return True

    def outside(self, x: np.ndarray, reach: np.ndarray) -> np.ndarray:
        """Which centres lie outside [0, L) or closer than ``reach`` to the wall."""
        y = x[:, 1]
        bad = (y < 0) | (y >= self.length)
        return bad | (self.radial(x) > self._inner_radius(y, reach))

    def touches_lid(self, x: np.ndarray, clearance: np.ndarray) -> np.ndarray:
        return np.zeros(len(x), dtype=bool)

    def off_the_lid(self, x: np.ndarray, clearance: np.ndarray) -> np.ndarray | None:
        return None

    def lid_clearance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.full(np.shape(y), np.inf)

    def deck_parameters(self) -> dict[str, float]:
        return {"length": self.length, "diameter": self.width, "half_angle": self.half_angle_deg}


@dataclass(frozen=True)
class Pipe(StraightWalls, Round):
    """A vertical cylinder of diameter D = ``width`` (Raafat, Hansen & Nagel's pipe)."""

    kind: ClassVar[str] = "tube"
    wall_style: ClassVar[str] = "cylinder"

    @property
    def label(self) -> str:
        return "pipe"

    @property
    def wall_template(self) -> str:
        return "walls_cylinder.lmp"

    def wall_r_eff(self, radius: float) -> float:
        """LAMMPS's R_eff at the pipe's wall: region cylinder gives its concave inside the
        contact radius -2 (D/2) = -D, and R_eff = r rho / (r + rho) = r D / (D - r)."""
        return radius * self.width / (self.width - radius)


@dataclass(frozen=True)
class Cone(OpeningWalls, Round):
    """A conical hopper: bottom opening of diameter D0 = ``width`` at y = 0, the wall at
    ``half_angle_deg`` from the axis (``walls_cone.lmp``: a region cone with open ends
    under fix wall/gran/region, the open bottom's parking in x, y and z)."""

    kind: ClassVar[str] = "hopper"
    wall_style: ClassVar[str] = "cone"

    @classmethod
    def check_section(cls, table: dict, largest_diameter: float) -> None:
        """The cone's bottom is open: a periodic cone (the 2-d hopper's re-feed through
        its seam) needs a lid over the top's shoulders with a rim at the opening's radius,
        which this deck does not build, so it is refused naming the key."""
        super().check_section(table, largest_diameter)
        if table["boundary"] == "periodic":
            raise InputError(
                'geometry.boundary = "periodic" is not available with geometry.kind = '
                '"hopper" and geometry.dimension = 3 (a conical hopper: its periodic '
                "re-feed needs a lid over the top's shoulders, not built); use "
                'geometry.boundary = "open" (the discharge)'
            )

    @property
    def label(self) -> str:
        return f"cone {self.half_angle_deg:g} deg"

    @property
    def wall_template(self) -> str:
        return "walls_cone.lmp"

    def wall_r_eff(self, radius: float) -> float:
        """LAMMPS's R_eff at the cone's wall, mapped at the opening: region cone gives its
        inside the contact radius -2 R(y) at the contact's height, and at the opening
        R_eff = r D0 / (D0 - r) (walls_cone.lmp says what this means higher up)."""
        return radius * self.width / (self.width - radius)

    def wall_distance(self, x: np.ndarray) -> np.ndarray:
        """Signed distance of points (N, 3) from the wall, positive inside, as region cone
        measures it: to the nearest point of the generator from the rim (D0/2, 0) up
        (the deck continues it above L), so below the rim's normal it is the distance to
        the rim itself (the perpendicular (R(y) - rho) cos(theta) elsewhere)."""
        rho, y = self.radial(x), x[:, 1]
        r0, h = 0.5 * self.width, self.length
        dr, dy = h * self.tan_theta, h  # the generator's direction (dr, dy)
        s = np.maximum(((rho - r0) * dr + y * dy) / (dr * dr + dy * dy), 0.0)
        dist = np.hypot(rho - (r0 + s * dr), y - s * dy)
        return np.where(self.radius_at(y) >= rho, dist, -dist)

    def height_of_volume(self, volume: np.ndarray | float) -> np.ndarray:
        """The height y whose cone below holds ``volume``: pi ((R0 + t y)^3 - R0^3) / (3 t)
        = volume (t = tan(theta); pi R0^2 y for t = 0)."""
        r0, t = 0.5 * self.width, self.tan_theta
        v = np.asarray(volume, dtype=float)
        if t == 0:
            return v / (math.pi * r0 * r0)
        return (np.cbrt(3.0 * t * v / math.pi + r0**3) - r0) / t


#: (``geometry.kind``, ``geometry.dimension``) -> its class
SHAPES: dict[tuple[str, int], type[Geometry]] = {
    **{(kind, 2): cls for kind, cls in GEOMETRIES.items()},
    ("tube", 3): Pipe,
    ("hopper", 3): Cone,
}
#: ``geometry.dimension`` values
DIMENSIONS = (2, 3)


def shape_class(table: dict) -> type[Geometry]:
    """The class of a ``[geometry]`` table (kind and dimension)."""
    return SHAPES[(table["kind"], int(table.get("dimension", 2)))]


def shape_from_section(table: dict) -> Geometry:
    """The geometry of a resolved ``[geometry]`` table of any dimension."""
    return shape_class(table).from_section(table)
