"""A run directory as VTK XML files for ParaView or OVITO (``granwaves export DIR --vtk``).

Written with meshio (a well-kept reader/writer of mesh formats; it also reads the files
back, which pyevtk does not):

* ``particles_NNNNNN.vtu``, one per dump frame: each disc or sphere a vertex at (x, y, z)
  (2-d: z = 0) with point data ``id``, ``type``, ``radius`` (cm), ``velocity`` (cm/s,
  3 components), ``wall_fx``, ``wall_fy`` (dyn; the dump's wall force, whatever the
  engine called its columns) and ``parked`` (1 for a disc of an open bottom that has
  left: below y = 0 or parked above y_out, :meth:`granwaves.deck.model.Parking.left_height`;
  viewers hide them with a threshold on ``parked``);
* ``walls.vtu``: the walls as quads (:mod:`granwaves.export.walls`), cell data ``wall``;
* ``particles.pvd``: the time series, one ``DataSet`` per frame at t = step dt (s).

The trajectory is read through :func:`granwaves.dumpbins.read_dump` (MDAnalysis), the
one reader of ``dump.lammpstrj``. Each file is written to a temporary name and renamed.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from granwaves import scenario as scenario_io
from granwaves.deck.model import Parking
from granwaves.dumpbins import read_dump
from granwaves.errors import InputError
from granwaves.export.walls import wall_surface
from granwaves.model import ScenarioModel
from granwaves.rundir import DUMP_FILE, SPEC_FILE, atomic_write_text

#: the wall force's dump columns as each deck names them -> one name (docs/design.md):
#: LAMMPS's 2-d tube and every LIGGGHTS deck ``f_walls[2..3]``, the other LAMMPS decks
#: ``wall_fx/wall_fy``, the numpy engine's ``fwx/fwy``
WALL_FORCE_COLUMNS = (("f_walls[2]", "f_walls[3]"), ("wall_fx", "wall_fy"), ("fwx", "fwy"))
PVD_FILE = "particles.pvd"
WALLS_FILE = "walls.vtu"


@dataclass(frozen=True)
class Export:
    """What :func:`export_vtk` wrote: the directory, the frame files, the walls' file."""

    directory: Path
    frames: tuple[Path, ...]
    walls: Path
    pvd: Path


def parked_mask(model: ScenarioModel, y: np.ndarray) -> np.ndarray:
    """Which particles have left an open bottom (y <= 0 or y >= y_out); none if periodic."""
    geom = model.geometry
    if geom.periodic:
        return np.zeros(np.shape(y), dtype=bool)
    return (y <= 0.0) | (y >= Parking.left_height(geom))


def _wall_force(dump: dict, k: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    for fx, fy in WALL_FORCE_COLUMNS:
        if fx in dump and fy in dump:
            return dump[fx][k], dump[fy][k]
    return np.zeros(n), np.zeros(n)


def _write(mesh: meshio.Mesh, path: Path) -> None:
    """meshio's binary VTU (zlib), written to a temporary name and renamed."""
    tmp = path.with_name(f".{path.name}.tmp")
    meshio.write(tmp, mesh, file_format="vtu")
    os.replace(tmp, path)


def frame_mesh(model: ScenarioModel, dump: dict, k: int) -> meshio.Mesh:
    """Frame ``k`` of ``dump`` (:func:`read_dump`) as a point cloud with its point data."""
    n = dump["x"].shape[1]
    z = dump["z"][k] if model.geometry.dimension == 3 else np.zeros(n)
    vz = dump["vz"][k] if model.geometry.dimension == 3 else np.zeros(n)
    points = np.column_stack([dump["x"][k], dump["y"][k], z])
    fx, fy = _wall_force(dump, k, n)
    data = {
        "id": dump["id"][k].astype(np.int64),
        "type": dump["type"][k].astype(np.int32),
        "radius": dump["radius"][k],
        "velocity": np.column_stack([dump["vx"][k], dump["vy"][k], vz]),
        "wall_fx": fx,
        "wall_fy": fy,
        "parked": parked_mask(model, dump["y"][k]).astype(np.uint8),
    }
    return meshio.Mesh(points, [("vertex", np.arange(n).reshape(-1, 1))], point_data=data)


def pvd_text(entries: list[tuple[float, str]]) -> str:
    """A ParaView collection: one ``DataSet`` per (time, file)."""
    rows = "\n".join(
        f'    <DataSet timestep="{t!r}" part="0" file={quoteattr(name)}/>' for t, name in entries
    )
    return (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
        f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n"
    )


def export_vtk(run_dir: str | Path, out_dir: str | Path | None = None, every: int = 1) -> Export:
    """Write ``run_dir``'s dump frames (every ``every``-th), walls and time series to
    ``out_dir`` (default ``run_dir/vtk``). InputError naming the file when the run has
    no spec or no dump (``run.dump = true`` writes it)."""
    run_dir = Path(run_dir)
    spec_path, dump_path = run_dir / SPEC_FILE, run_dir / DUMP_FILE
    if not spec_path.is_file():
        raise InputError(f"{spec_path} does not exist: {run_dir} is not a granwaves run directory")
    if not dump_path.is_file():
        raise InputError(
            f"{dump_path} does not exist: the run has no trajectory to export (run it with "
            "run.dump = true)"
        )
    if every < 1:
        raise InputError(f"--every must be >= 1, got {every}")
    model = ScenarioModel.from_spec(scenario_io.load(spec_path))
    dump = read_dump(dump_path)
    out = Path(out_dir) if out_dir is not None else run_dir / "vtk"
    out.mkdir(parents=True, exist_ok=True)
    dt = float(model.run.dt)
    frames, entries = [], []
    for k in range(0, len(dump["step"]), every):
        step = int(dump["step"][k])
        path = out / f"particles_{step:09d}.vtu"
        _write(frame_mesh(model, dump, k), path)
        frames.append(path)
        entries.append((step * dt, path.name))
    walls = wall_surface(model.geometry, float(np.max(dump["radius"])))
    walls_path = out / WALLS_FILE
    _write(
        meshio.Mesh(walls.points, [("quad", walls.quads)], cell_data={"wall": [walls.wall_ids]}),
        walls_path,
    )
    pvd = out / PVD_FILE
    atomic_write_text(pvd, pvd_text(entries))
    return Export(out, tuple(frames), walls_path, pvd)
