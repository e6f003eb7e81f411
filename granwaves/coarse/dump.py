"""Coarse-grained fields of a run's ``dump.lammpstrj``, shaped like MDAnalysis's
``AnalysisBase``: ``_prepare`` starts the lists, ``_single_block`` coarse-grains each
block of :data:`BLOCK_FRAMES` frames (read at once by
:func:`granwaves.coarse.dumpread.read_blocks`; one block-diagonal sparse product each),
``_conclude`` joins them.

The dump holds radii (masses follow from ``particles.mass``), the per-disc wall force
(``f_walls[2..3]`` or ``wall_fx``/``wall_fy``) and, with ``run.dump_stress = true``, the
per-disc pair stress ``c_pair_virial[1,2,4]``; without it the contact stress is NaN.
Positions and velocities are the text's, in double precision and in the box's own x (the
side of its wall is told from x).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from granwaves.coarse.axial import AxialGrid
from granwaves.coarse.dumpread import DumpBlock, dump_layout, read_blocks
from granwaves.coarse.frame import CG_FIELDS, Frame, coarse_grain_frames
from granwaves.coarse.kernels import Kernel, make_kernel
from granwaves.deck.model import PAIR_VIRIAL_COLUMNS
from granwaves.dumpbins import WALL_FY_COLUMNS
from granwaves.errors import InputError
from granwaves.geometry import Geometry, particle_mass

if TYPE_CHECKING:
    from granwaves.model import ScenarioModel

#: default kernel width (standard deviation) in mean diameters ("a couple of diameters")
DEFAULT_WIDTH_DIAMETERS = 2.0
#: default grid spacing in kernel widths (4 points per standard deviation)
DEFAULT_SPACING_WIDTHS = 0.25
#: frames read and coarse-grained together (one block-diagonal sparse product; 32: its
#: arrays, 1.4 MB each at N = 225, stay in the L2 cache, 20 % faster than 128)
BLOCK_FRAMES = 32
#: y wall-force column -> its x partner
WALL_FX_COLUMNS = {"f_walls[3]": "f_walls[2]", "wall_fy": "wall_fx", "fwy": "fwx"}


@dataclass(frozen=True)
class CGOptions:
    """Kernel ("gaussian" | "lucy"), its width and the grid spacing (cm; None: defaults
    of :data:`DEFAULT_WIDTH_DIAMETERS` mean diameters and a quarter width)."""

    kernel: str = "gaussian"
    width: float | None = None
    spacing: float | None = None

    def resolve(self, mean_diameter: float) -> tuple[str, float, float]:
        width = self.width if self.width is not None else DEFAULT_WIDTH_DIAMETERS * mean_diameter
        spacing = self.spacing if self.spacing is not None else DEFAULT_SPACING_WIDTHS * width
        return self.kernel, float(width), float(spacing)


@dataclass(frozen=True)
class CGFields:
    """Coarse-grained fields: ``time`` (nt) s, ``step`` (nt), ``y`` (n) cm, ``width``
    W(y) (n) cm, ``values`` field -> (nt, n) (:data:`CG_FIELDS`), the kernel used."""

    time: np.ndarray
    step: np.ndarray
    y: np.ndarray
    width: np.ndarray
    values: dict[str, np.ndarray]
    kernel: Kernel
    grid: AxialGrid
    has_contact_stress: bool
    source: str = "<memory>"


class CoarseGrain:
    """Coarse-grain every frame of a dump onto an axial grid, shaped like MDAnalysis's
    ``AnalysisBase`` (``run``: ``_prepare``, ``_single_block`` for each block of
    :data:`BLOCK_FRAMES` frames read by :func:`granwaves.coarse.dumpread.read_blocks`,
    ``_conclude``; results in ``results``)."""

    def __init__(
        self,
        path: str | Path,
        geometry: Geometry,
        kernel: Kernel,
        grid: AxialGrid,
        density: float,
        mass_convention: str = "disc",
    ):
        self.path, self.geometry, self.kernel, self.grid = Path(path), geometry, kernel, grid
        self.density, self.mass_convention = density, mass_convention
        names = set(dump_layout(self.path).columns)
        self.wall_fy = next((c for c in WALL_FY_COLUMNS if c in names), None)
        self.wall_fx = WALL_FX_COLUMNS.get(self.wall_fy or "")
        self.has_stress = all(c in names for c in PAIR_VIRIAL_COLUMNS)
        if "radius" not in names:
            raise InputError("the dump has no radius column: cannot coarse-grain its masses")
        self.columns = ["x", "y", "vx", "vy", "radius"]
        if self.wall_fy is not None and self.wall_fx in names:
            self.columns += [self.wall_fx, self.wall_fy]
        if self.has_stress:
            self.columns += list(PAIR_VIRIAL_COLUMNS)
        self.results = SimpleNamespace()

    def run(self) -> CoarseGrain:
        self._prepare()
        for block in read_blocks(self.path, self.columns, BLOCK_FRAMES):
            self._single_block(block)
        self._conclude()
        return self

    def _prepare(self) -> None:
        self._fields: list[dict[str, np.ndarray]] = []
        self._steps: list[np.ndarray] = []

    def _single_block(self, block: DumpBlock) -> None:
        """The kernel sums of one block of frames (one block-diagonal sparse product)."""
        c = block.columns
        walls = self.wall_fy is not None and self.wall_fx in c
        frames = Frame(
            int(block.step[0]),
            c["x"],
            c["y"],
            c["vx"],
            c["vy"],
            c["radius"],
            particle_mass(c["radius"], self.density, self.mass_convention),
            c[self.wall_fx] if walls else None,
            c[self.wall_fy] if walls else None,
            np.stack([c[k] for k in PAIR_VIRIAL_COLUMNS], -1) if self.has_stress else None,
        )
        self._fields.append(coarse_grain_frames(frames, self.grid, self.kernel, self.geometry))
        self._steps.append(block.step)

    def _conclude(self) -> None:
        if not self._fields:
            raise InputError(f"dump file {self.path} holds no frame")
        self.results.fields = {k: np.concatenate([f[k] for f in self._fields]) for k in CG_FIELDS}
        self.results.step = np.concatenate(self._steps)


def coarse_grain_dump(
    path: str | Path, scenario: ScenarioModel, options: CGOptions | None = None
) -> CGFields:
    """The coarse-grained fields of every frame of ``path`` (a run's dump) under its
    resolved ``scenario``."""
    path = Path(path)
    options = options or CGOptions()
    geom, run, p = scenario.geometry, scenario.run, scenario.particles
    name, width, spacing = options.resolve(2.0 * float(p.radius_mean))
    kernel = make_kernel(name, width)
    grid = AxialGrid.with_spacing(geom.length, spacing, geom.periodic)
    cg = CoarseGrain(path, geom, kernel, grid, float(p.density), p.mass).run()
    res = cg.results
    return CGFields(
        time=res.step * float(run.dt),
        step=res.step,
        y=grid.y,
        width=np.asarray(geom.width_at(grid.y), dtype=float),
        values=res.fields,
        kernel=kernel,
        grid=grid,
        has_contact_stress=cg.has_stress,
        source=str(path),
    )
