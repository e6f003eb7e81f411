"""Space-time fields: particles per bin and mean vertical velocity per bin and sample.

Two independent routes give the same ``count``:

* :func:`granwaves.binsfile.read_chunk_file` reads the bins LAMMPS (or the numpy
  engine) writes *during* the run (``compute chunk/atom bin/1d`` + ``fix ave/chunk``), so fields
  never need the dump;
* :class:`granwaves.dumpbins.DumpFields` bins a ``dump.lammpstrj`` read by
  MDAnalysis, shaped like MDAnalysis's ``AnalysisBase`` (prepare / per frame /
  conclude); it lives in its own module so importing this one stays cheap.

``fields.npz`` keys (docs/design.md): ``time`` (nt), ``edges`` (nb+1), ``count``
(nt, nb), ``vy`` (nt, nb, NaN where empty), ``area`` (nb), ``length``,
``periodic``; granwaves adds ``wall_fy`` (nt, nb: summed y wall force on the
bin's discs, dyn), ``mass`` (nt, nb: summed mass, g), ``gravity``, ``step`` and
``outflow`` (nt: particles that have left through an open bottom up to each
sample, cumulative; all zeros for a periodic run, where nothing leaves). An
open-bottomed run logs its outflow next to the bins in ``outflow.dat``
(``OUTFLOW_FILE``, ``fix ave/time`` in the same samples: step, n_in = discs
in the hopper, n_out = discs that have left).
Every problem with a file is an :class:`~granwaves.errors.InputError` that names
the file and the key or shape at fault.
"""

from __future__ import annotations

import io
import math
import zipfile
import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from granwaves.errors import InputError
from granwaves.rundir import atomic_write_bytes

if TYPE_CHECKING:
    pass

#: keys every fields file has (docs/design.md)
REQUIRED_KEYS = ("time", "edges", "count", "vy", "area", "length", "periodic")
#: keys a real run also writes; needed together for the steady-state bin filter
FORCE_KEYS = ("wall_fy", "mass", "gravity")
#: relative tolerance on equal sampling intervals and equal bin heights
UNIFORM_RTOL = 1e-3
#: outflow log of an open-bottomed run (step, n_in, n_out per sample)


@dataclass(frozen=True)
class Fields:
    """Binned fields of one run: ``count``, ``vy`` (and forces) per sample and bin.

    ``time`` (nt,) s, ``edges`` (nb+1,) cm along y (bin 0 at the bottom), ``count``
    (nt, nb), ``vy`` (nt, nb) cm/s (NaN where empty), ``area`` (nb,) cm^2. Optional
    ``wall_fy`` (nt, nb) dyn, ``mass`` (nt, nb) g and ``gravity`` cm/s^2 (along -y).
    """

    time: np.ndarray
    edges: np.ndarray
    count: np.ndarray
    vy: np.ndarray
    area: np.ndarray
    length: float
    periodic: bool
    wall_fy: np.ndarray | None = None
    mass: np.ndarray | None = None
    gravity: float | None = None
    source: str = "<memory>"
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def nt(self) -> int:
        return int(self.count.shape[0])

    @property
    def nb(self) -> int:
        return int(self.count.shape[1])

    @property
    def dt(self) -> float:
        """Sampling interval (s); the samples are equally spaced (checked on load)."""
        return float((self.time[-1] - self.time[0]) / (self.nt - 1)) if self.nt > 1 else math.nan

    @property
    def dy(self) -> float:
        """Mean bin height (cm)."""
        return float((self.edges[-1] - self.edges[0]) / self.nb)

    @property
    def centers(self) -> np.ndarray:
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    @property
    def density(self) -> np.ndarray:
        """n = count / bin area (paper: the hopper's density; the tube's n_i for W = 1)."""
        return self.count / self.area[None, :]

    @property
    def has_forces(self) -> bool:
        return self.wall_fy is not None and self.mass is not None and self.gravity is not None

    @property
    def uniform_bins(self) -> bool:
        h = np.diff(self.edges)
        return bool(np.allclose(h, h.mean(), rtol=UNIFORM_RTOL, atol=0.0))

    @property
    def translation_invariant(self) -> bool:
        """Periodic with equal bins of equal area (a periodic tube): no mean profile."""
        return bool(
            self.periodic
            and self.uniform_bins
            and np.allclose(self.area, self.area.mean(), rtol=UNIFORM_RTOL, atol=0.0)
        )

    def mean_density(self) -> float:
        """Total count over total area, averaged over samples (<n_i> = N / L for W = 1)."""
        return float(np.mean(self.count.sum(axis=1)) / self.area.sum())

    def cm_velocity(self) -> np.ndarray:
        """The centre-of-mass velocity v_cm(t): count-weighted mean vy per sample (cm/s;
        NaN for a sample with no disc in the bins)."""
        total = self.count.sum(axis=1)
        vsum = (np.where(self.count > 0, self.vy, 0.0) * self.count).sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(total > 0, vsum / total, np.nan)

    def mean_vy(self) -> float:
        """Particle-weighted mean vertical velocity over the record (cm/s)."""
        v = np.where(self.count > 0, self.vy, 0.0)
        total = self.count.sum()
        return float((v * self.count).sum() / total) if total > 0 else math.nan

    def select(self, start: int, stop: int | None = None) -> Fields:
        """Samples ``start:stop`` as a new :class:`Fields`."""
        sl = slice(start, stop)
        return replace(
            self,
            time=self.time[sl],
            count=self.count[sl],
            vy=self.vy[sl],
            wall_fy=None if self.wall_fy is None else self.wall_fy[sl],
            mass=None if self.mass is None else self.mass[sl],
        )

    def skip_transient(self, fraction: float) -> Fields:
        """Drop the first ``fraction`` of the record (the start from a uniform packing)."""
        if not 0.0 <= fraction < 1.0:
            raise InputError(f"skip fraction must be in [0, 1), got {fraction}")
        return self.select(int(round(fraction * self.nt)))

    def to_npz_dict(self) -> dict[str, np.ndarray]:
        """Arrays under the docs/design.md keys (for ``np.savez``)."""
        out = {
            "time": self.time,
            "edges": self.edges,
            "count": self.count,
            "vy": self.vy,
            "area": self.area,
            "length": np.asarray(self.length),
            "periodic": np.asarray(bool(self.periodic)),
        }
        if self.wall_fy is not None:
            out["wall_fy"] = self.wall_fy
        if self.mass is not None:
            out["mass"] = self.mass
        if self.gravity is not None:
            out["gravity"] = np.asarray(self.gravity)
        out.update({k: np.asarray(v) for k, v in self.extra.items()})
        return out

    def save(self, path: str | Path) -> Path:
        """Write ``fields.npz`` atomically."""
        return save_fields(path, self)

    @classmethod
    def load(cls, path: str | Path) -> Fields:
        """Read and validate a ``fields.npz`` (InputError naming the file and key)."""
        return load_fields(path)


def save_fields(path: str | Path, fields: Fields) -> Path:
    """Write ``fields`` as a compressed npz, atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **fields.to_npz_dict())
    return atomic_write_bytes(path, buf.getvalue())


def _scalar(arr: np.ndarray, key: str, src: str) -> float:
    a = np.asarray(arr)
    if a.size != 1:
        raise InputError(f"{src}: key {key!r} must be a scalar, got shape {a.shape}")
    return a.reshape(()).item()


def validate(raw: dict[str, np.ndarray], src: str) -> Fields:
    """Check keys, shapes and values of a fields mapping; return :class:`Fields`."""
    missing = [k for k in REQUIRED_KEYS if k not in raw]
    if missing:
        raise InputError(
            f"{src}: missing key(s) {', '.join(missing)}; a fields file needs "
            f"{', '.join(REQUIRED_KEYS)} (docs/design.md)"
        )
    time = np.asarray(raw["time"], dtype=float)
    edges = np.asarray(raw["edges"], dtype=float)
    if time.ndim != 1 or time.size < 1:
        raise InputError(f"{src}: 'time' must be 1-D with at least one sample, got {time.shape}")
    if edges.ndim != 1 or edges.size < 2:
        raise InputError(f"{src}: 'edges' must be 1-D with at least 2 entries, got {edges.shape}")
    nt, nb = time.size, edges.size - 1
    shape = (nt, nb)
    arrays: dict[str, np.ndarray] = {}
    for key in ("count", "vy") + tuple(k for k in ("wall_fy", "mass") if k in raw):
        a = np.asarray(raw[key])
        if a.shape != shape:
            raise InputError(
                f"{src}: key {key!r} has shape {a.shape}, expected (nt, nb) = {shape} "
                "from 'time' and 'edges'"
            )
        if not np.issubdtype(a.dtype, np.number):
            raise InputError(f"{src}: key {key!r} is not numeric (dtype {a.dtype})")
        arrays[key] = a.astype(float)
    area = np.asarray(raw["area"], dtype=float)
    if area.shape != (nb,):
        raise InputError(f"{src}: 'area' has shape {area.shape}, expected ({nb},)")
    if not np.all(np.isfinite(area)) or np.any(area <= 0):
        raise InputError(f"{src}: 'area' must be finite and positive")
    if not np.all(np.isfinite(time)) or (nt > 1 and np.any(np.diff(time) <= 0)):
        raise InputError(f"{src}: 'time' must be finite and strictly increasing")
    if nt > 2:
        steps = np.diff(time)
        if not np.allclose(steps, steps.mean(), rtol=UNIFORM_RTOL, atol=0.0):
            raise InputError(
                f"{src}: 'time' is not equally spaced (intervals {steps.min():.6g} to "
                f"{steps.max():.6g} s); the wave analysis needs uniform sampling"
            )
    if not np.all(np.isfinite(edges)) or np.any(np.diff(edges) <= 0):
        raise InputError(f"{src}: 'edges' must be finite and strictly increasing")
    count = arrays["count"]
    if not np.all(np.isfinite(count)) or np.any(count < 0):
        raise InputError(f"{src}: 'count' must be finite and non-negative")
    vy = arrays["vy"]
    bad = (count > 0) & ~np.isfinite(vy)
    if np.any(bad):
        t, i = np.argwhere(bad)[0]
        raise InputError(
            f"{src}: 'vy' is not finite in {int(bad.sum())} occupied bin(s), first at "
            f"sample {t}, bin {i}"
        )
    vy = np.where(count > 0, vy, np.nan)
    length = float(_scalar(raw["length"], "length", src))
    if not math.isfinite(length) or length <= 0:
        raise InputError(f"{src}: 'length' must be a positive number, got {length}")
    periodic = bool(_scalar(raw["periodic"], "periodic", src))
    wall_fy = arrays.get("wall_fy")
    mass = arrays.get("mass")
    gravity = None
    if "gravity" in raw:
        gravity = float(_scalar(raw["gravity"], "gravity", src))
        if not math.isfinite(gravity) or gravity < 0:  # 0: a granular gas, no filter
            raise InputError(f"{src}: 'gravity' must be a number >= 0 (cm/s^2), got {gravity}")
    for key, a in (("wall_fy", wall_fy), ("mass", mass)):
        if a is not None and not np.all(np.isfinite(a)):
            raise InputError(f"{src}: {key!r} must be finite")
    if mass is not None and np.any(mass < 0):
        raise InputError(f"{src}: 'mass' must be non-negative")
    extra = {k: raw[k] for k in raw if k not in REQUIRED_KEYS + FORCE_KEYS}
    return Fields(
        time=time,
        edges=edges,
        count=count,
        vy=vy,
        area=area,
        length=length,
        periodic=periodic,
        wall_fy=wall_fy,
        mass=mass,
        gravity=gravity,
        source=src,
        extra=extra,
    )


def load_fields(path: str | Path) -> Fields:
    """Read and validate a fields file; unreadable or malformed files raise InputError."""
    path = Path(path)
    src = str(path)
    if not path.exists():
        raise InputError(f"fields file {src} does not exist")
    if path.is_dir():
        raise InputError(f"{src} is a directory, expected a fields .npz file")
    if not zipfile.is_zipfile(path):
        raise InputError(
            f"{src} is not a readable .npz fields file (not a zip archive: truncated, "
            "corrupt or another kind of file)"
        )
    try:
        with np.load(path, allow_pickle=False) as npz:
            if not hasattr(npz, "files"):
                raise ValueError("a single array, not an archive of named arrays")
            raw = {k: npz[k] for k in npz.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError, zlib.error) as exc:
        reason = "it holds pickled objects" if "pickle" in str(exc) else str(exc)
        raise InputError(
            f"{src} is not a readable .npz fields file (truncated or corrupt?): {reason}"
        ) from None
    return validate(raw, src)


def bin_index(y: np.ndarray, edges: np.ndarray, length: float, periodic: bool) -> np.ndarray:
    """Bin of each y, as LAMMPS ``bin/1d lower`` does: floor((y - lo) / h), y wrapped
    into [0, L) when periodic; -1 for discs outside the bins."""
    nb = len(edges) - 1
    h = length / nb
    if periodic:
        y = np.mod(y, length)
    idx = np.floor((y - edges[0]) / h).astype(np.int64)
    idx[(idx < 0) | (idx >= nb)] = -1
    return idx
