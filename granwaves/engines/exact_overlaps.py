"""The exact largest overlaps of a LAMMPS run, every step (``run.overlap_record = "exact"``).

The deck's own record (``lammps_templates/flow.lmp``, :mod:`granwaves.overlaps`) is an upper
bound from the largest contact forces: a disc in a chain sums its contacts, so a static
column's bound can pass the validity limit while no contact comes near it. This record is
the quantity itself, ``max(r_i + r_j - |x_i - x_j|)`` over every touching pair and
``max(r_i - (distance to a wall))`` over every disc inside the container, taken at every
step, as the numpy engine's :class:`granwaves.dem.ReferenceDEM` takes it.

It rides on ``fix external pf/callback 1 1``: LAMMPS calls :meth:`ExactOverlaps.__call__`
after the forces of every step (and once at the set-up of the first ``run``) with the
positions it integrates. The callback adds a zero force (``f += 0`` is exact), so the
trajectory is bit for bit the run without it (``tests/test_exact_overlaps.py``). It adds no
neighbour list to LAMMPS (``compute pair/local`` did, and perturbed frictional runs at
round-off): the pairs come from a k-d tree over the positions (:class:`scipy.spatial.cKDTree`,
periodic along y where the box is). Its cost is measured in ``benchmarks/bench_overlaps.py``.

A Python callback needs the ``lammps`` module in one process: one rank, not ``mpiexec``
(:func:`granwaves.engines.base.check_capabilities` refuses ``--np > 1`` naming the key).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree

from granwaves.overlaps import record

if TYPE_CHECKING:
    from granwaves.geometry import Geometry

#: the fix the record adds to the deck (after every fix of the deck: the last to add forces)
FIX_ID = "exact_overlaps"
#: how the manifest names the method (granwaves.overlaps.record)
METHOD = (
    "exact, every step (LAMMPS: fix external callback over the integrated positions, "
    "run.overlap_record = exact)"
)
#: a period along x the tree never wraps (the box is not periodic across the walls)
_NO_PERIOD = 1.0e9


class ExactOverlaps:
    """Largest pair and wall overlap (cm) over the steps LAMMPS shows it.

    ``radius_by_id[i]`` is the radius of atom id ``i``; ``geometry`` answers for the walls
    (``wall_distances``, ``lid_clearance``); ``y_period`` is the box's length along y where it
    is periodic (None for an open bottom) and ``y_lo`` its lower edge.

    The pairs that can touch are listed as LAMMPS lists its neighbours: every pair closer
    than ``r_i + r_j + skin`` when the list is built, rebuilt once some disc has moved more
    than ``skin / 2`` relative to the discs' mean displacement since then (a common
    translation, such as a free fall, changes no distance). A pair left out was farther
    apart than ``r_i + r_j + skin`` and has since closed by at most ``skin``: it cannot touch.
    """

    def __init__(
        self,
        radius_by_id: np.ndarray,
        geometry: Geometry,
        y_lo: float,
        y_period: float | None,
    ) -> None:
        self.radius_by_id = np.asarray(radius_by_id, dtype=float)
        self.geometry = geometry
        self.y_lo, self.y_period = float(y_lo), y_period
        r_max = float(self.radius_by_id.max(initial=0.0))
        self.cut, self.skin = 2.0 * r_max, 0.5 * r_max
        self.pair = 0.0
        self.wall = 0.0
        self.steps = 0
        self.builds = 0
        self._pairs: np.ndarray | None = None  # (P, 2) atom ids
        self._built_at: np.ndarray | None = None  # positions by id at the last build
        self._reach: np.ndarray | None = None  # r_i + r_j of the listed pairs
        self._by_id = np.full((len(self.radius_by_id), 2), np.nan)  # this step's positions
        self._count = -1

    def __call__(self, caller, step: int, nlocal: int, tag, x, fexternal) -> None:
        """``fix external`` callback: add no force; raise the record to this step's overlaps."""
        fexternal[:nlocal] = 0.0
        self.observe(np.asarray(tag[:nlocal]), np.array(x[:nlocal, :2], dtype=float))

    def observe(self, ids: np.ndarray, pos: np.ndarray) -> None:
        """Raise the record to the overlaps of discs ``ids`` at positions ``pos`` (N, 2)."""
        self.steps += 1
        if not len(ids):
            return
        if self.y_period is not None:
            pos[:, 1] = self.y_lo + np.mod(pos[:, 1] - self.y_lo, self.y_period)
        if len(ids) != self._count:  # discs came or went: no stale position may remain
            self._by_id[:] = np.nan
            self._count = len(ids)
        by_id = self._by_id
        by_id[ids] = pos
        if self._stale(ids, by_id):
            self._build(ids, by_id)
        self.pair = max(self.pair, self._largest_pair_overlap(by_id))
        self.wall = max(self.wall, self._largest_wall_overlap(pos, self.radius_by_id[ids]))

    def _nearest_image(self, d: np.ndarray) -> np.ndarray:
        if self.y_period is not None:
            d[..., 1] -= self.y_period * np.round(d[..., 1] / self.y_period)
        return d

    def _stale(self, ids: np.ndarray, by_id: np.ndarray) -> bool:
        if self._pairs is None or self._built_at is None:
            return True
        moved = self._nearest_image(by_id[ids] - self._built_at[ids])
        if np.isnan(moved).any():  # a disc came or went: list again
            return True
        relative = moved - moved.mean(axis=0)
        return bool(np.max(np.einsum("ij,ij->i", relative, relative)) > (0.5 * self.skin) ** 2)

    def _build(self, ids: np.ndarray, by_id: np.ndarray) -> None:
        pos = by_id[ids]
        if self.y_period is not None:
            shifted = np.column_stack((pos[:, 0] - pos[:, 0].min(), pos[:, 1] - self.y_lo))
            shifted[:, 1] = np.minimum(shifted[:, 1], np.nextafter(self.y_period, 0))
            tree = cKDTree(shifted, boxsize=(_NO_PERIOD, self.y_period))
        else:
            tree = cKDTree(pos)
        pairs = ids[tree.query_pairs(self.cut + self.skin, output_type="ndarray")]
        i, j = pairs[:, 0], pairs[:, 1]
        d = self._nearest_image(by_id[i] - by_id[j])
        reach = self.radius_by_id[i] + self.radius_by_id[j] + self.skin
        near = np.einsum("ij,ij->i", d, d) < reach**2  # within r_i + r_j + skin
        self._pairs, self._reach = pairs[near], reach[near] - self.skin
        self._built_at = by_id.copy()
        self.builds += 1

    def _largest_pair_overlap(self, by_id: np.ndarray) -> float:
        if self._pairs is None or not len(self._pairs):
            return 0.0
        d = self._nearest_image(by_id[self._pairs[:, 0]] - by_id[self._pairs[:, 1]])
        overlap = self._reach - np.hypot(d[:, 0], d[:, 1])
        return max(0.0, float(overlap.max()))

    def _largest_wall_overlap(self, pos: np.ndarray, r: np.ndarray) -> float:
        g = self.geometry
        x, y = pos[:, 0], pos[:, 1]
        if not g.periodic:  # below an open bottom (and parked above the box): no walls
            inside = (y >= 0.0) & (y <= g.length)
            if not inside.any():
                return 0.0
            x, y, r = x[inside], y[inside], r[inside]
        left, right = g.wall_distances(x, y)
        gap = np.minimum(left, right)
        if g.has_lid:
            gap = np.minimum(gap, g.lid_clearance(x, y))
        return max(0.0, float(np.max(r - gap)))

    def record(self, r_mean: float) -> dict:
        """The manifest's ``max_overlap_over_diameter`` (:func:`granwaves.overlaps.record`:
        over the mean diameter ``2 r_mean``), as the numpy engine gives it."""
        return record(self.pair, self.wall, r_mean, METHOD)


def attach(lmp, geometry: Geometry) -> ExactOverlaps:
    """Add the record's ``fix external`` to a set-up LAMMPS instance ``lmp`` (the deck run
    up to its ``run``) and register its callback; the record fills as the run goes."""
    n = lmp.get_natoms()
    ids = np.asarray(lmp.numpy.extract_atom("id")[:n])
    radius_by_id = np.zeros(int(ids.max()) + 1)
    radius_by_id[ids] = np.asarray(lmp.numpy.extract_atom("radius")[:n])
    boxlo, boxhi, _, _, _, periodicity, _ = lmp.extract_box()
    y_period = boxhi[1] - boxlo[1] if periodicity[1] else None
    record = ExactOverlaps(radius_by_id, geometry, boxlo[1], y_period)
    lmp.command(f"fix {FIX_ID} all external pf/callback 1 1")
    lmp.set_fix_external_callback(FIX_ID, record, None)
    return record
