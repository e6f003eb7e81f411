"""Coarse-grained fields of a run's ``dump.lammpstrj`` (read by MDAnalysis through
:func:`granwaves.dumpbins.open_dump`), shaped like MDAnalysis's ``AnalysisBase``:
``_prepare`` starts the list, ``_single_frame`` keeps each frame's
:class:`~granwaves.coarse.frame.Frame`, ``_conclude`` coarse-grains them in blocks of
:data:`BLOCK_FRAMES` (one sparse product per block: the per-frame numpy overhead, 1.5 ms
a frame, was most of the cost).

The dump holds radii (masses follow from ``particles.mass``), the per-disc wall force
(``f_walls[2..3]`` or ``wall_fx``/``wall_fy``) and, with ``run.dump_stress = true``, the
per-disc pair stress ``c_pair_virial[1,2,4]``; without it the contact stress is NaN.
MDAnalysis keeps positions and velocities in float32 (about 7 digits: 1e-6 cm at y ~ 10)
and shifts x so that the box starts at 0: the box's xlo is read back from the dump's
header so that discs are put on the side of their own wall.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from granwaves.coarse.axial import AxialGrid
from granwaves.coarse.frame import CG_FIELDS, Frame, coarse_grain_frames
from granwaves.coarse.kernels import Kernel, make_kernel
from granwaves.deck.model import PAIR_VIRIAL_COLUMNS
from granwaves.dumpbins import WALL_FY_COLUMNS, open_dump
from granwaves.errors import InputError
from granwaves.geometry import Geometry, particle_mass

if TYPE_CHECKING:
    from granwaves.model import ScenarioModel

#: default kernel width (standard deviation) in mean diameters ("a couple of diameters")
DEFAULT_WIDTH_DIAMETERS = 2.0
#: default grid spacing in kernel widths (4 points per standard deviation)
DEFAULT_SPACING_WIDTHS = 0.25
#: frames coarse-grained together (one block-diagonal sparse product; ~25 MB at N = 225)
BLOCK_FRAMES = 128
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


class CoarseGrain(AnalysisBase):
    """Coarse-grain every frame of a dump onto an axial grid."""

    def __init__(
        self,
        universe,
        geometry: Geometry,
        kernel: Kernel,
        grid: AxialGrid,
        density: float,
        mass_convention: str = "disc",
        x_low: float = 0.0,
        **kwargs: Any,
    ):
        super().__init__(universe.trajectory, **kwargs)
        self.geometry, self.kernel, self.grid = geometry, kernel, grid
        self.density, self.mass_convention, self.x_low = density, mass_convention, x_low
        names = set(universe.trajectory.ts.data)
        self.wall_fy = next((c for c in WALL_FY_COLUMNS if c in names), None)
        self.wall_fx = WALL_FX_COLUMNS.get(self.wall_fy or "")
        self.has_stress = all(c in names for c in PAIR_VIRIAL_COLUMNS)
        if "radius" not in names:
            raise InputError("the dump has no radius column: cannot coarse-grain its masses")

    def _prepare(self) -> None:
        self._frames: list[Frame] = []

    def _single_frame(self) -> None:
        ts, data = self._ts, self._ts.data
        pos, vel = ts.positions.astype(float), ts.velocities.astype(float)
        radius = np.asarray(data["radius"], dtype=float)

        def col(name: str | None) -> np.ndarray | None:
            return None if name is None else np.asarray(data[name], dtype=float)

        stress = None
        if self.has_stress:
            stress = np.stack([np.asarray(data[c], dtype=float) for c in PAIR_VIRIAL_COLUMNS], 1)
        self._frames.append(
            Frame(
                int(data.get("step", ts.frame)),
                pos[:, 0] + self.x_low,
                pos[:, 1],
                vel[:, 0],
                vel[:, 1],
                radius,
                particle_mass(radius, self.density, self.mass_convention),
                col(self.wall_fx),
                col(self.wall_fy),
                stress,
            )
        )

    def _conclude(self) -> None:
        """The kernel sums, :data:`BLOCK_FRAMES` frames at a time (one sparse product each)."""
        frames = self._frames
        values = {k: np.empty((len(frames), self.grid.n)) for k in CG_FIELDS}
        for start in range(0, len(frames), BLOCK_FRAMES):
            block = stack_frames(frames[start : start + BLOCK_FRAMES])
            fields = coarse_grain_frames(block, self.grid, self.kernel, self.geometry)
            for name, value in fields.items():
                values[name][start : start + BLOCK_FRAMES] = value
        self.results.fields = values
        self.results.step = np.array([f.step for f in frames], dtype=np.int64)


def stack_frames(frames: list[Frame]) -> Frame:
    """One :class:`Frame` of (F, N) arrays from F frames of N discs."""

    def stack(name: str) -> np.ndarray | None:
        first = getattr(frames[0], name)
        return None if first is None else np.stack([getattr(f, name) for f in frames])

    names = ("x", "y", "vx", "vy", "radius", "mass", "wall_fx", "wall_fy", "pair_stress")
    return Frame(frames[0].step, *(stack(n) for n in names))


def dump_x_low(path: Path) -> float:
    """The box's xlo from the first frame's ``ITEM: BOX BOUNDS`` (line 6 of the dump)."""
    with open(path) as fh:
        lines = [fh.readline() for _ in range(6)]
    try:
        return float(lines[5].split()[0])
    except (IndexError, ValueError):
        raise InputError(f"dump file {path}: no box bounds on line 6") from None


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
    universe = open_dump(path, dt=float(run.dt) * int(run.sample_every))
    try:
        cg = CoarseGrain(
            universe, geom, kernel, grid, float(p.density), p.mass, dump_x_low(path)
        ).run()
    except (ValueError, EOFError, IndexError, KeyError) as exc:
        raise InputError(f"{path}: unreadable or truncated dump: {exc}") from None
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
