"""The one reader of ``dump.lammpstrj`` (MDAnalysis's LAMMPSDUMP reader, docs/design.md
"Run directory"), and the fields, wall forces included, binned from it.

:func:`open_dump` is the MDAnalysis Universe on a dump; :func:`read_dump` asks it for
every column in double precision (MDAnalysis keeps positions and velocities in float32,
shifted to the box's origin, but parses columns it is asked for by name as float64 from
the text), for comparisons of trajectories number for number.
:class:`DumpFields` is an MDAnalysis ``AnalysisBase``: ``_prepare`` allocates,
``_single_frame`` bins one frame with ``np.bincount`` into ``count``, mean ``vy``,
the summed wall force ``wall_fy`` (the per-atom ``fix wall/gran ... contacts``
y column, ``f_walls[3]``) and the summed ``mass`` (from the ``radius`` column by
``particles.mass``: rho pi r^2 or 4/3 rho pi r^3, :func:`granwaves.geometry.particle_mass`),
``_conclude`` turns sums into means. Positions and velocities are MDAnalysis's (N, 3);
the flow coordinate is the geometry's ``axis`` (y), the others are not read.
It cross-checks the in-run bins and is the fallback for a run without
``fields.npz``. MDAnalysis stores coordinates in float32 and shifts them so the
box starts at 0; y starts at 0 in granwaves boxes, so y is unchanged, and a disc
within float32 resolution (~1e-6 cm) of a bin edge may fall in the next bin.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import MDAnalysis as mda
import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from granwaves.errors import InputError
from granwaves.fields import Fields, validate
from granwaves.geometry import Geometry, particle_mass

if TYPE_CHECKING:
    from granwaves.model import ScenarioModel


def open_dump(path: str | Path, dt: float | None = None, columns: list[str] | None = None):
    """An MDAnalysis Universe on a LAMMPS text dump (granwaves columns). Every column
    MDAnalysis does not parse itself is in ``ts.data`` (float64), or only ``columns``."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"dump file {path} does not exist")
    kwargs: dict[str, Any] = {"format": "LAMMPSDUMP", "additional_columns": columns or True}
    if dt is not None:
        kwargs["dt"] = dt
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return mda.Universe(str(path), **kwargs)
        except Exception as exc:
            raise InputError(f"dump file {path} cannot be read: {exc}") from None


def read_dump(path: str | Path) -> dict[str, np.ndarray]:
    """``{"step": (nt,), column: (nt, N), ...}``: every column of a dump whose frames all
    hold N atoms, in id order and double precision (read by :func:`open_dump`; a dump cut
    short is an InputError, :func:`check_dump_complete`)."""
    path = Path(path)
    columns = _atom_columns(path)
    universe = open_dump(path, dt=1.0, columns=columns)
    check_dump_complete(path, universe.atoms.n_atoms, None)
    frames: dict[str, list[np.ndarray]] = {c: [] for c in columns}
    steps = []
    for ts in universe.trajectory:
        steps.append(ts.data["step"])
        for c in columns:
            frames[c].append(ts.data[c])
    out = {"step": np.array(steps)}
    out.update({c: np.array(v) for c, v in frames.items()})
    return out


def _atom_columns(path: Path) -> list[str]:
    """The column names of the first frame's ``ITEM: ATOMS`` line."""
    with path.open() as fh:
        head = [fh.readline() for _ in range(DUMP_HEADER_LINES)]
    if head[0].strip() != "ITEM: TIMESTEP" or not head[-1].startswith("ITEM: ATOMS"):
        raise InputError(f"dump file {path} is not a LAMMPS text dump")
    return head[-1].split()[2:]


#: dump columns that may hold the y wall force, in order of preference
WALL_FY_COLUMNS = ("f_walls[3]", "wall_fy", "fwy")


class DumpFields(AnalysisBase):
    """Bin a dump into count, vy, wall_fy, mass per frame (vectorised per frame)."""

    def __init__(
        self,
        universe,
        edges: np.ndarray,
        geometry: Geometry,
        density: float,
        mass_convention: str,
        wall_column: str | None = None,
        **kwargs: Any,
    ):
        """``density`` and ``mass_convention``: ``particles.density`` (a mass per area for
        discs, per volume for spheres) and ``particles.mass``."""
        super().__init__(universe.trajectory, **kwargs)
        self.edges = np.asarray(edges, dtype=float)
        self.length = float(geometry.length)
        self.periodic = bool(geometry.periodic)
        self.axis = geometry.axis  # the flow coordinate of MDAnalysis's (N, 3) arrays
        self.density = float(density)
        self.wall_column = wall_column
        self.mass_convention = mass_convention

    def _prepare(self) -> None:
        shape = (self.n_frames, self.edges.size - 1)
        self._count = np.zeros(shape)
        self._vsum = np.zeros(shape)
        self._wall = np.zeros(shape)
        self._mass = np.zeros(shape)
        self._step = np.zeros(self.n_frames, dtype=np.int64)
        self._has_radius = True

    def _single_frame(self) -> None:
        ts = self._ts
        nb = self.edges.size - 1
        y = ts.positions[:, self.axis].astype(float)
        if self.periodic:
            y = np.mod(y, self.length)
        h = (self.edges[-1] - self.edges[0]) / nb
        idx = np.floor((y - self.edges[0]) / h).astype(np.int64)
        keep = (idx >= 0) & (idx < nb)
        i = self._frame_index
        b = idx[keep]
        self._count[i] = np.bincount(b, minlength=nb)
        self._vsum[i] = np.bincount(b, weights=ts.velocities[keep, self.axis], minlength=nb)
        if self.wall_column is not None:
            self._wall[i] = np.bincount(b, weights=ts.data[self.wall_column][keep], minlength=nb)
        radius = ts.data.get("radius")
        if radius is None:
            self._has_radius = False
        else:
            m = particle_mass(np.asarray(radius)[keep], self.density, self.mass_convention)
            self._mass[i] = np.bincount(b, weights=m, minlength=nb)
        self._step[i] = ts.data.get("step", ts.frame)

    def _conclude(self) -> None:
        with np.errstate(invalid="ignore", divide="ignore"):
            self.results.vy = np.where(self._count > 0, self._vsum / self._count, np.nan)
        self.results.count = self._count
        self.results.wall_fy = self._wall if self.wall_column is not None else None
        self.results.mass = self._mass if self._has_radius else None
        self.results.step = self._step


def _wall_column(universe) -> str | None:
    names = set(universe.trajectory.ts.data)
    return next((c for c in WALL_FY_COLUMNS if c in names), None)


#: header lines of one frame of a LAMMPS text dump (ITEM: TIMESTEP ... ITEM: ATOMS)
DUMP_HEADER_LINES = 9


def check_dump_complete(path: Path, n_atoms: int, frames: int | None) -> None:
    """A dump cut short (a lost frame, a frame or line cut in the middle) is an InputError
    naming the file, the frame and the line; MDAnalysis alone would drop it silently."""
    per_frame = DUMP_HEADER_LINES + n_atoms
    lines, last = 0, b"\n"
    with open(path, "rb") as fh:
        while block := fh.read(1 << 20):
            lines += block.count(b"\n")
            last = block[-1:]
    whole, rest = divmod(lines, per_frame)
    if rest or last != b"\n":
        raise InputError(
            f"dump file {path}: frame {whole + 1} is cut at line {lines + 1} "
            f"({rest} of its {per_frame} lines; truncated?)"
        )
    if frames is not None and whole != frames:
        raise InputError(
            f"dump file {path} has {whole} frames, the deck writes {frames} "
            "(run.steps / run.sample_every + 1): truncated or from another run"
        )


def fields_from_dump(path: str | Path, scenario: ScenarioModel) -> Fields:
    """Fields (with wall_fy, mass, gravity when the dump has them) from ``dump.lammpstrj``
    (every sample a frame: ``run.samples`` of them, checked when the spec gives them)."""
    path = Path(path)
    geom, run = scenario.geometry, scenario.run
    edges = geom.bin_edges(run.bin_height)
    dt, every = float(run.dt), int(run.sample_every)
    density = float(scenario.particles.density)
    convention = scenario.particles.mass
    gravity = run.gravity
    universe = open_dump(path, dt=dt * every)
    known = not {"run.steps", "run.sample_every"} & scenario.defaulted
    check_dump_complete(path, universe.atoms.n_atoms, run.samples if known else None)
    try:
        binning = DumpFields(
            universe, edges, geom, density, convention, _wall_column(universe)
        ).run()
    except (ValueError, EOFError, IndexError, KeyError) as exc:
        raise InputError(f"{path}: unreadable or truncated dump: {exc}") from None
    res = binning.results
    raw: dict[str, Any] = {
        "time": res.step * dt,
        "edges": edges,
        "count": res.count,
        "vy": res.vy,
        "area": geom.bin_areas(edges),
        "length": np.asarray(geom.length),
        "periodic": np.asarray(geom.periodic),
        "step": res.step,
    }
    if res.wall_fy is not None and res.mass is not None:
        raw.update(wall_fy=res.wall_fy, mass=res.mass, gravity=np.asarray(float(gravity)))
    return validate(raw, str(path))
