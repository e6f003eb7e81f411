"""ASCII STL meshes of a hopper's walls and lid for ``fix mesh/surface``.

LIGGGHTS' primitive walls are axis-aligned planes and cylinders only, so the
inclined hopper walls x = -y tan(theta) and x = W0 + y tan(theta) (paper, section
"Density waves in hoppers") are meshes: each a strip of two triangles spanning
the box's z extent (the discs sit at z = 0, ``dimension 2``). A periodic
hopper's lid (y = L over the shoulders x < 0 and x > W0, see
``lammps_templates/hopper.lmp``) is two more strips.
"""

from __future__ import annotations

from granwaves.geometry import Geometry

#: the strips span z in [-Z_HALF, Z_HALF] (inside the data file's z box [-0.5, 0.5])
Z_HALF = 0.4


def strip_stl(name: str, p0: tuple[float, float], p1: tuple[float, float]) -> str:
    """A planar strip through the x-y segment p0 -> p1, two facets, as ASCII STL."""
    (x0, y0), (x1, y1) = p0, p1
    dx, dy = x1 - x0, y1 - y0
    norm = (dx * dx + dy * dy) ** 0.5
    nx, ny = -dy / norm, dx / norm
    a, b = (x0, y0, -Z_HALF), (x1, y1, -Z_HALF)
    c, d = (x1, y1, Z_HALF), (x0, y0, Z_HALF)
    lines = [f"solid {name}"]
    for tri in ((a, b, c), (a, c, d)):
        lines += [f"  facet normal {nx!r} {ny!r} 0.0", "    outer loop"]
        lines += [f"      vertex {v[0]!r} {v[1]!r} {v[2]!r}" for v in tri]
        lines += ["    endloop", "  endfacet"]
    lines.append(f"endsolid {name}")
    return "\n".join(lines) + "\n"


def hopper_meshes(
    geom: Geometry, y_lo: float, y_hi: float, x_box: tuple[float, float]
) -> dict[str, str]:
    """File name -> STL text: the two walls over y in [y_lo, y_hi] and, for a
    periodic hopper with a lid, the lid over x_box[0] <= x <= 0 and W0 <= x <= x_box[1]."""
    t, w0 = geom.tan_theta, geom.width
    out = {
        "wall_left.stl": strip_stl("wall_left", (-y_lo * t, y_lo), (-y_hi * t, y_hi)),
        "wall_right.stl": strip_stl("wall_right", (w0 + y_lo * t, y_lo), (w0 + y_hi * t, y_hi)),
    }
    if geom.has_lid:
        L = geom.length
        out["lid_left.stl"] = strip_stl("lid_left", (x_box[0], L), (0.0, L))
        out["lid_right.stl"] = strip_stl("lid_right", (w0, L), (x_box[1], L))
    return out
