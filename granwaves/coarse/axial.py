"""The axial grid and the banded kernel sum sum_i w_i phi(y_g - y_i) of one frame.

Each particle reaches the grid points within the kernel's cutoff: a fixed stencil of
2 k + 1 points around it (k = ceil(cutoff / h + 1/2) - 1). The sum over particles for every
quantity at once is one sparse (grid x particles) product, the CSC matrix built straight
from the stencil (0.54 ms a frame of 225 discs and 14 quantities on 150 points; 2.8 ms
with one np.bincount over (quantity, point), 1.7 ms through scipy's COO constructor).
Periodic seam: the stencil's grid indices are taken modulo the number of points, which
adds each particle's images at y +- L (exact while the cutoff is below L / 2, checked).
Open bottom: stencil points outside [0, L) carry nothing (no field there; the nearby
field lacks the mass beyond the boundary, as the data does). Walls need nothing here:
the 1-D field is integrated over the cross-section.

Measured against freud (``freud.density.GaussianDensity`` grids 2-D/3-D periodic boxes
with a Gaussian only, no Lucy kernel, no walls, no weights per quantity): this plain
numpy / scipy stencil does the 1-D job directly (benchmarks/bench_coarse.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from granwaves.coarse.kernels import Kernel
from granwaves.errors import InputError


@dataclass(frozen=True)
class AxialGrid:
    """``n`` points y_g = (g + 1/2) h, h = length / n, along [0, length) (cm)."""

    length: float
    n: int
    periodic: bool

    @classmethod
    def with_spacing(cls, length: float, spacing: float, periodic: bool) -> AxialGrid:
        """The grid whose spacing is nearest ``spacing`` with points tiling [0, length)."""
        if not (math.isfinite(spacing) and spacing > 0):
            raise InputError(f"the coarse-graining grid spacing must be positive, got {spacing}")
        return cls(float(length), max(1, round(length / spacing)), bool(periodic))

    @property
    def spacing(self) -> float:
        return self.length / self.n

    @property
    def y(self) -> np.ndarray:
        return (np.arange(self.n) + 0.5) * self.spacing


@dataclass(frozen=True)
class Stencil:
    """The kernel weights of one frame: ``matrix`` (grid x particles, CSC: each column
    one particle's stencil) of phi(y_g - y_i) and ``gradient`` of d phi / dy there (the
    exact y derivative of a coarse-grained field)."""

    matrix: sparse.csc_matrix
    gradient: sparse.csc_matrix

    def smear(self, weights: np.ndarray) -> np.ndarray:
        """sum_i w_i phi(y_g - y_i) for each column of ``weights`` (N, q) -> (q, n)."""
        return np.asarray(self.matrix @ weights).T

    def smear_gradient(self, weights: np.ndarray) -> np.ndarray:
        """d/dy sum_i w_i phi(y - y_i) at the grid points -> (q, n)."""
        return np.asarray(self.gradient @ weights).T


def stencil(grid: AxialGrid, kernel: Kernel, y: np.ndarray) -> Stencil:
    """The kernel weights of particles at axial positions ``y`` (cm) on ``grid``; ``y``
    (N,) one frame, or (F, N) a block of F frames: then the matrix is block-diagonal,
    (F n) x (F N), frame f's grid points at rows f n ... f n + n - 1."""
    y = np.asarray(y, dtype=float)
    frames = 1 if y.ndim == 1 else y.shape[0]
    y = y.ravel()
    h = grid.spacing
    # grid points within the cutoff of y_i, with b_i = floor(y_i / h): |(g + 1/2) h - y_i|
    # < c holds only for |g - b_i| <= ceil(c / h + 1/2) - 1 (a hair of margin for rounding)
    k = max(0, math.ceil(kernel.cutoff / h + 0.5 + 1e-9) - 1)
    if grid.periodic and 2 * kernel.cutoff >= grid.length:
        raise InputError(
            f"the coarse-graining kernel reaches {kernel.cutoff:.3g} cm each way, half the "
            f"periodic length {grid.length:.3g} cm or more: use a smaller --cg-width"
        )
    base = np.floor(y / h).astype(np.int64)
    offsets = np.arange(-k, k + 1, dtype=np.int32)
    # y_g - y_i = ((b_i + 1/2) h - y_i) + m h for the stencil's offsets m (the image's
    # shift included): one broadcast sum
    s = ((base + 0.5) * h - y)[:, None] + offsets * h
    phi, dphi = kernel.value_and_derivative(s)
    particle_frame = np.arange(y.size) // (y.size // frames)
    if grid.periodic:
        # grid index modulo n plus the frame's block, by one look-up in a small table
        # (block f: f n + (j mod n) for unwrapped j = -k ... n + k - 1)
        span = grid.n + 2 * k
        table = np.arange(frames)[:, None] * grid.n + np.mod(np.arange(-k, grid.n + k), grid.n)
        table = table.astype(np.int32)
        start = (np.mod(base, grid.n) + k + particle_frame * span).astype(np.int32)
        g = table.ravel()[start[:, None] + offsets]
    else:  # an open bottom: stencil points off the grid carry nothing
        g = base[:, None] + offsets  # unwrapped grid indices
        off = (g < 0) | (g >= grid.n)
        g = np.clip(g, 0, grid.n - 1) + (particle_frame * grid.n)[:, None]
        phi, dphi = np.where(off, 0.0, phi), np.where(off, 0.0, dphi)
    # CSC straight from the stencil: column i holds particle i's 2k + 1 entries (a
    # repeated row, possible only on a grid shorter than the stencil, is summed)
    # int32 indices, as scipy keeps them (int64 ones would be copied to int32)
    shape, rows = (frames * grid.n, y.size), g.ravel().astype(np.int32, copy=False)
    indptr = np.arange(0, g.size + 1, g.shape[1], dtype=np.int32)
    return Stencil(
        sparse.csc_matrix((phi.ravel(), rows, indptr), shape=shape),
        sparse.csc_matrix((dphi.ravel(), rows, indptr), shape=shape),
    )
