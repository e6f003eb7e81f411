"""The coarse-grained fields of one frame, integrated over the cross-section (2-d).

With phi the axial kernel (:mod:`granwaves.coarse.kernels`) and W(y) the cross-section
width (``Geometry.width_at``: a hopper's W0 + 2 y tan(theta)), the line fields (per unit
height, integrated across x) are sums over discs i (Weinhart et al. 2012, eqs. 9-13):

    mass         M(y) = sum m_i phi(y - y_i)             [g/cm]
    momentum     P(y) = sum m_i v_i phi                  [g/s]
    flux         sum m_i v_i v_i phi                     [dyn]
    contact      sum W_i phi,  W_i = 1/2 sum_j r_ij F_ij [dyn]   (particle-centred, below)
    wall force   sum F^wall_i phi                        [dyn/cm]

and the areal fields are these over W(y): density rho = M / W, velocity V = P / M,
kinetic stress sigma^k = (sum m v v phi - P P / M) / W (Weinhart's sum m v' v' phi with
v' = v_i - V(y)), contact stress sigma^c = sum W_i phi / W, pressure (tr sigma) / 2 and
granular temperature T = tr sigma^k / (2 rho). Stresses are positive in compression
(minus the mechanical stress). Mass and momentum satisfy the continuity equation
dM/dt + dP/dy = 0 exactly (phi is smooth); the momentum balance is
dP/dt + d/dy (sum m v_y v_y phi + sigma^c_yy W) = -g M + sum F^wall_y phi.

Contact stress: Weinhart's sum over contacts of r_ij F_ij times the kernel integrated
along the branch vector is approximated by the per-disc pair virial W_i placed at the
disc centre (LAMMPS ``compute stress/atom NULL pair`` is -W_i): each contact's r_ij
F_ij is split half and half between its two ends, the trapezoid rule for the branch
integral. Its integral over y is exact; locally it differs by about d^2 / 12 times the
field's curvature (d the branch length), tested in tests/test_coarse_stress.py.

Wall stresses: each disc's wall force (the dump's per-atom wall-force columns, the sum
over the walls) is resolved on the wall on its side (x left or right of the axis)
into the inward normal and the upward tangent of that wall; per unit wall length
(cos theta per unit height) and averaged over the two walls: ``wall_normal_stress``
and ``wall_shear_stress`` (positive: the wall pushes the grains inward and up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granwaves.coarse.axial import AxialGrid, stencil
from granwaves.coarse.kernels import Kernel
from granwaves.geometry import Geometry

#: field -> (units, description); the dataset's attributes (granwaves.coarse.dataset)
CG_FIELDS: dict[str, tuple[str, str]] = {
    "density": ("g/cm^2", "mass per area rho (particles.mass over the cross-section)"),
    "number_density": ("1/cm^2", "discs per area n (the paper's n)"),
    "packing_fraction": ("1", "area fraction of the discs (pi r^2 per area)"),
    "velocity_x": ("cm/s", "mass-weighted velocity V_x = P_x / M"),
    "velocity_y": ("cm/s", "mass-weighted velocity V_y = P_y / M (positive upward)"),
    "momentum_y": ("g/(cm s)", "momentum density rho V_y"),
    "kinetic_stress_xx": ("dyn/cm", "sum m v'_x v'_x phi / W (compression positive)"),
    "kinetic_stress_yy": ("dyn/cm", "sum m v'_y v'_y phi / W"),
    "kinetic_stress_xy": ("dyn/cm", "sum m v'_x v'_y phi / W"),
    "contact_stress_xx": ("dyn/cm", "particle-centred pair virial sum W_i phi / W"),
    "contact_stress_yy": ("dyn/cm", "particle-centred pair virial sum W_i phi / W"),
    "contact_stress_xy": ("dyn/cm", "particle-centred pair virial (r_x F_y) sum W_i phi / W"),
    "pressure": ("dyn/cm", "(sigma_xx + sigma_yy) / 2, kinetic plus contact"),
    "temperature": ("cm^2/s^2", "granular temperature tr sigma^k / (2 rho)"),
    "wall_normal_stress": ("dyn/cm", "normal wall force per wall length, mean of 2 walls"),
    "wall_shear_stress": ("dyn/cm", "upward wall friction per wall length, mean of 2 walls"),
    "mass_line": ("g/cm", "mass per unit height M = sum m phi (integrated across)"),
    "momentum_y_line": ("g/s", "momentum per unit height P_y = sum m v_y phi"),
    "wall_fy_line": ("dyn/cm", "y wall force per unit height sum F^wall_y phi"),
    "dmomentum_y_dy_line": ("g/(cm s)", "d P_y / dy (exact kernel derivative)"),
    "dflux_yy_dy_line": ("dyn/cm", "d/dy (sum m v_y v_y phi + sum W_yy phi)"),
}


@dataclass(frozen=True)
class Frame:
    """One dump frame: positions (cm, the box's own x), velocities, radii, masses, the
    per-disc wall force (or None) and LAMMPS's per-disc pair stress S = -W (N, 3: xx,
    yy, xy; or None without ``run.dump_stress``)."""

    step: int
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    wall_fx: np.ndarray | None = None
    wall_fy: np.ndarray | None = None
    pair_stress: np.ndarray | None = None


def wall_frames(geometry: Geometry, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each disc's wall (by side of the axis): inward normals and upward tangents (..., 2)."""
    t = math.radians(geometry.half_angle_deg)
    c, s = math.cos(t), math.sin(t)
    left = (x < 0.5 * geometry.width)[..., None]
    return np.where(left, [c, s], [-c, s]), np.where(left, [-s, c], [s, c])


def coarse_grain_frame(
    frame: Frame, grid: AxialGrid, kernel: Kernel, geometry: Geometry
) -> dict[str, np.ndarray]:
    """The fields of :data:`CG_FIELDS` on ``grid`` for one frame (NaN where undefined)."""
    return {k: v[0] for k, v in coarse_grain_frames(frame, grid, kernel, geometry).items()}


def coarse_grain_frames(
    frames: Frame, grid: AxialGrid, kernel: Kernel, geometry: Geometry
) -> dict[str, np.ndarray]:
    """:data:`CG_FIELDS` (F, n) of a block of F frames: a :class:`Frame` whose arrays are
    (F, N) (or (N,) for one frame), all frames in one block-diagonal kernel sum."""
    y = np.atleast_2d(frames.y)
    nf = y.shape[0]
    per = lambda a: None if a is None else np.asarray(a, dtype=float).reshape(nf, -1)  # noqa: E731
    x, vx, vy, radius, m = (
        per(a) for a in (frames.x, frames.vx, frames.vy, frames.radius, frames.mass)
    )
    if grid.periodic:
        y, inside = np.mod(y, grid.length), np.ones(y.shape, bool)
    else:  # discs below the bottom or parked above the top: weight 0
        inside = (y >= 0) & (y < grid.length)
        y = np.where(inside, y, 0.5 * grid.length)
    m = np.where(inside, m, 0.0)
    zero = np.zeros(y.shape)
    stress = frames.pair_stress
    virial = [zero] * 3 if stress is None else [-per(stress[..., c]) for c in range(3)]
    fwx, fwy = per(frames.wall_fx), per(frames.wall_fy)
    has_walls = fwx is not None and fwy is not None
    fwx, fwy = (zero, zero) if not has_walls else (fwx * inside, fwy * inside)
    normal, tangent = wall_frames(geometry, x)
    per_wall = math.cos(math.radians(geometry.half_angle_deg)) / 2.0
    columns = np.stack(
        (
            m,
            math.pi * radius**2 * inside,
            inside.astype(float),
            m * vx,
            m * vy,
            m * vx * vx,
            m * vy * vy,
            m * vx * vy,
            *(w * inside for w in virial),
            fwy,
            per_wall * (fwx * normal[..., 0] + fwy * normal[..., 1]),
            per_wall * (fwx * tangent[..., 0] + fwy * tangent[..., 1]),
        ),
        axis=-1,
    ).reshape(-1, 14)
    st = stencil(grid, kernel, y)
    sums = st.smear(columns).reshape(14, nf, grid.n)
    (M, A, N, Px, Py, Kxx, Kyy, Kxy, Wxx, Wyy, Wxy, Fy, Wn, Wt) = sums
    dPy, dKyy, dWyy = st.smear_gradient(columns[:, [4, 6, 9]]).reshape(3, nf, grid.n)
    width = geometry.width_at(grid.y)
    with np.errstate(invalid="ignore", divide="ignore"):
        filled = M > 0
        inv_m = np.where(filled, 1.0 / np.where(filled, M, 1.0), np.nan)
        sk = [(Kxx - Px * Px * inv_m), (Kyy - Py * Py * inv_m), (Kxy - Px * Py * inv_m)]
        sk = [np.where(filled, s, np.nan) / width for s in sk]
    nan = np.full(M.shape, np.nan)
    contact = [w / width for w in (Wxx, Wyy, Wxy)] if stress is not None else [nan] * 3
    if not has_walls:
        Fy, Wn, Wt = nan, nan, nan
    rho = M / width
    return {
        "density": rho,
        "number_density": N / width,
        "packing_fraction": A / width,
        "velocity_x": Px * inv_m,
        "velocity_y": Py * inv_m,
        "momentum_y": Py / width,
        "kinetic_stress_xx": sk[0],
        "kinetic_stress_yy": sk[1],
        "kinetic_stress_xy": sk[2],
        "contact_stress_xx": contact[0],
        "contact_stress_yy": contact[1],
        "contact_stress_xy": contact[2],
        "pressure": 0.5 * (sk[0] + sk[1] + contact[0] + contact[1]),
        "temperature": 0.5 * (sk[0] + sk[1]) / np.where(filled, rho, np.nan),
        "wall_normal_stress": Wn,
        "wall_shear_stress": Wt,
        "mass_line": M,
        "momentum_y_line": Py,
        "wall_fy_line": Fy,
        "dmomentum_y_dy_line": dPy,
        "dflux_yy_dy_line": dKyy + (dWyy if stress is not None else np.nan),
    }
