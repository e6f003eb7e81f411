"""Coarse-grained fields of a run's ``dump.lammpstrj`` (read by MDAnalysis through
:func:`granwaves.dumpbins.open_dump`), shaped like MDAnalysis's ``AnalysisBase``:
``_prepare`` allocates (frames x grid points per field), ``_single_frame`` builds a
:class:`~granwaves.coarse.frame.Frame` and coarse-grains it, ``_conclude`` stacks.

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
from granwaves.coarse.frame import CG_FIELDS, Frame, coarse_grain_frame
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
        self._values = {k: np.empty((self.n_frames, self.grid.n)) for k in CG_FIELDS}
        self._step = np.zeros(self.n_frames, dtype=np.int64)

    def _single_frame(self) -> None:
        ts, data = self._ts, self._ts.data
        pos, vel = ts.positions.astype(float), ts.velocities.astype(float)
        radius = np.asarray(data["radius"], dtype=float)

        def col(name: str | None) -> np.ndarray | None:
            return None if name is None else np.asarray(data[name], dtype=float)

        stress = None
        if self.has_stress:
            stress = np.stack([np.asarray(data[c], dtype=float) for c in PAIR_VIRIAL_COLUMNS], 1)
        frame = Frame(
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
        fields = coarse_grain_frame(frame, self.grid, self.kernel, self.geometry)
        for name, value in fields.items():
            self._values[name][self._frame_index] = value
        self._step[self._frame_index] = frame.step

    def _conclude(self) -> None:
        self.results.fields = self._values
        self.results.step = self._step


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
