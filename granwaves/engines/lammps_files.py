"""The numpy engine's writers of LAMMPS's output files, line for line as LAMMPS writes them.

:class:`ChunkBins` is ``compute chunk/atom bin/1d`` + ``fix ave/chunk ... norm sample ave
one`` (``bins.chunk``), :class:`Outflow` the open bottom's ``fix ave/time`` log
(``outflow.dat``), :class:`DumpWriter` ``dump custom`` (``dump.lammpstrj``); each is
configured by the deck model's :class:`~granwaves.deck.model.Bins`,
:class:`~granwaves.deck.model.Parking` and :class:`~granwaves.deck.model.Dump`.
:func:`per_atom` names the DEM's per-atom arrays as the deck's columns do.
"""

from __future__ import annotations

from typing import TextIO

import numpy as np

from granwaves.deck.model import Bins, Box, Dump, Parking, Walls
from granwaves.errors import RunFailed


def per_atom(dem, walls: Walls) -> dict[str, np.ndarray]:
    """The per-atom quantities the deck's dump and bins may name, as LAMMPS holds them.

    Positions, velocities and wall forces are (N, dimension); the components beyond the
    dimension are 0 (2-d: z = 0, vz = 0, as ``fix enforce2d`` keeps them). Radius classes:
    each class fix ``walls_c`` holds in ``f_walls_c[2..4]`` the wall force on the discs of
    its type and 0 elsewhere; ``v_wall_fx`` / ``v_wall_fy`` are their sums.
    """
    x, v, wf = dem.positions, dem.velocities, dem.wall_forces
    zeros = np.zeros(dem.n)

    def component(a: np.ndarray, k: int) -> np.ndarray:
        return a[:, k] if k < a.shape[1] else zeros

    columns = {}
    for fix, t in walls.fixes:
        mine = np.ones(dem.n, dtype=bool) if t is None else dem.types == t
        for k in range(3):  # wall/gran's f_fix[2..4]: the force's x, y, z
            f = component(wf, k)
            columns[f"f_{fix}[{k + 2}]"] = f if t is None or f is zeros else np.where(mine, f, 0.0)
    return (
        columns
        | {
            "id": dem.ids,
            "type": dem.types,
            **{axis: component(x, k) for k, axis in enumerate("xyz")},
            **{f"v{axis}": component(v, k) for k, axis in enumerate("xyz")},
            "radius": dem.radius,
            "mass": dem.mass,
            "v_wall_fx": wf[
                :, 0
            ],  # walls_hopper.lmp without a lid, or the sum over the class fixes
            "v_wall_fy": wf[:, 1],
        }
        | _pair_virial(dem)
    )


def _pair_virial(dem) -> dict[str, np.ndarray]:
    """``c_pair_virial[1]``, ``[2]``, ``[4]`` (``run.dump_stress``) when the DEM records them."""
    if not getattr(dem, "record_virial", False):
        return {}
    w = dem.pair_virial if dem.pair_virial is not None else np.zeros((dem.n, 3))
    return {f"c_pair_virial[{k}]": w[:, c] for c, k in enumerate((1, 2, 4))}


def need(quantities: dict, names, where: str) -> None:
    """RunFailed unless every column ``names`` of the deck's ``where`` is available."""
    missing = [n for n in names if n not in quantities]
    if missing:
        raise RunFailed(f"deck.lmp {where} asks for {', '.join(missing)}: not in the numpy engine")


class ChunkBins:
    """``compute chunk/atom bin/1d y ...`` + ``fix ave/chunk ... norm sample ave one``.

    Mirrors ``ComputeChunkAtom::setup_xyz_bins`` / ``atom2bin1d`` (remap once into the
    periodic box, ``ibin = int((y - offset) * invdelta)``, then the discard rule:
    ``mixed`` without bounds clamps into the first / last bin, ``yes`` drops discs
    outside the bins) and ``FixAveChunk::end_of_step`` (per-bin sums in atom order
    divided by the count, 0 where empty) and its file layout.
    """

    def __init__(self, fh: TextIO, bins: Bins, box: Box, periodic: bool = True) -> None:
        self.fh = fh
        self.spec = bins
        self.ylo, self.yhi = box.y
        self.prd = self.yhi - self.ylo
        self.periodic = periodic
        self.delta = bins.delta
        self.invdelta = invdelta = 1.0 / self.delta
        binlo, binhi = bins.bound if bins.bound is not None else (self.ylo, self.yhi)
        origin = binlo if bins.origin == "lower" else float(bins.origin)
        if origin < binlo:
            lo = origin + int((binlo - origin) * invdelta) * self.delta
        else:
            lo = origin - int((origin - binlo) * invdelta) * self.delta
            if lo > binlo:
                lo -= self.delta
        if origin < binhi:
            hi = origin + int((binhi - origin) * invdelta) * self.delta
            if hi < binhi:
                hi += self.delta
        else:
            hi = origin - int((origin - binhi) * invdelta) * self.delta
        self.offset = lo
        self.nlayers = int((hi - lo) * invdelta + 0.5)
        if self.nlayers != bins.nbins:
            raise RunFailed(f"bin/1d makes {self.nlayers} bins, the deck expects {bins.nbins}")
        if bins.discard not in ("mixed", "yes", "no") or (
            bins.discard == "mixed" and bins.bound is not None
        ):
            raise RunFailed(f"deck.lmp: chunk/atom discard {bins.discard} is not mirrored")
        self.coord = (self.offset + (np.arange(self.nlayers) + 0.5) * self.delta).tolist()
        fh.write(f"# Chunk-averaged data for fix {bins.fix} and group {bins.group}\n")
        fh.write("# Timestep Number-of-chunks Total-count\n")
        fh.write("# Chunk Coord1 Ncount " + " ".join(bins.values) + "\n")

    def bins(self, y: np.ndarray) -> np.ndarray:
        """Bin index (0-based, -1 = excluded) of each disc: ``atom2bin1d``."""
        yr = y
        if self.periodic:
            yr = np.where(yr < self.ylo, yr + self.prd, yr)
            yr = np.where(yr >= self.yhi, yr - self.prd, yr)
        ibin = ((yr - self.offset) * self.invdelta).astype(np.int64)  # truncation, as C
        ibin = np.where(yr < self.offset, ibin - 1, ibin)
        if self.spec.discard == "yes":
            return np.where((ibin < 0) | (ibin > self.nlayers - 1), -1, ibin)
        return np.clip(ibin, 0, self.nlayers - 1)

    def sample(self, step: int, quantities: dict[str, np.ndarray]) -> None:
        nb = self.nlayers
        ibin = self.bins(quantities["y"])
        inside = ibin >= 0
        if not inside.all():
            ibin = ibin[inside]
        count = np.bincount(ibin, minlength=nb).astype(float)
        columns = []
        for name in self.spec.values:
            w = quantities[name] if inside.all() else quantities[name][inside]
            sums = np.bincount(ibin, weights=w, minlength=nb)
            with np.errstate(invalid="ignore", divide="ignore"):
                columns.append(np.where(count > 0, sums / count, 0.0).tolist())
        total = float(count.sum())
        fmt = self.spec.format
        lines = [f"{step} {nb} {int(total) if total.is_integer() else repr(total)}"]
        counts = count.tolist()
        for m in range(nb):
            vals = "".join(fmt % col[m] for col in columns)
            lines.append("  %d %g %g" % (m + 1, self.coord[m], counts[m]) + vals)  # noqa: UP031
        self.fh.write("\n".join(lines) + "\n")


class Outflow:
    """``fix outflow all ave/time N 1 N v_n_in v_n_out file outflow.dat`` of walls_hopper.lmp:
    discs in the hopper and discs that left (above y_out, region out_zone, inclusive)."""

    def __init__(self, fh: TextIO, parking: Parking):
        self.fh, self.y_out = fh, parking.y_out
        names = " ".join(parking.outflow_values)
        fh.write(f"# Time-averaged data for fix {parking.outflow_fix}\n# TimeStep {names}\n")

    def sample(self, step: int, y: np.ndarray) -> None:
        n_out = float(np.count_nonzero(y >= self.y_out))
        n_in = float(len(y)) - n_out
        self.fh.write(f"{step}" + " %g %g\n" % (n_in, n_out))  # noqa: UP031


class DumpWriter:
    """``dump custom`` text frames with the deck's columns and ``format line``."""

    def __init__(self, fh: TextIO, dump: Dump, box: Box):
        self.fh = fh
        self.columns = dump.columns
        self.fmt = dump.format
        limits = {"x": box.x, "y": box.y, "z": box.z}
        bounds = "".join("%-1.16e %-1.16e\n" % limits[k] for k in "xyz")  # noqa: UP031
        names = " ".join(dump.names)
        self.header_tail = f"ITEM: BOX BOUNDS {box.boundary}\n{bounds}ITEM: ATOMS {names}\n"

    def frame(self, step: int, quantities: dict[str, np.ndarray]) -> None:
        order = np.argsort(quantities["id"], kind="stable")  # dump_modify sort id
        cols = [np.asarray(quantities[name])[order].tolist() for name in self.columns]
        body = "\n".join(self.fmt % row for row in zip(*cols, strict=True))
        n = len(order)
        self.fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n{self.header_tail}")
        self.fh.write(body + ("\n" if n else ""))
