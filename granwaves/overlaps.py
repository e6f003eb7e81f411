"""The largest overlaps a run reached, recorded every step: the measured validity.

The paper's normal law (eq. ``eq:fnormal``) is a small-strain law; a run whose discs
overlap by a sizeable fraction of a diameter (or lose a disc through a wall, LAMMPS
"Lost atoms") describes no granular medium (:mod:`granwaves.analysis.validity`).
Each engine records, for every step of the run,

* the numpy engine: the exact largest pair overlap ``r_i + r_j - |x_i - x_j|`` and
  wall overlap ``r_i - (distance to the wall)`` (:class:`granwaves.dem.ReferenceDEM`,
  ``overlap_record``);
* LAMMPS (``lammps_templates/flow.lmp``, "the largest contact forces"): the extremes of
  the per-disc pair virial and of the wall force, seen by ``fix ave/histo`` every step
  and written to ``overlaps.dat`` every sample. At its deepest a contact has v_n = 0,
  so its normal force is elastic there, ``F = k_N sqrt(R_eff) delta^1.5``; the largest
  force bounds the largest overlap through the softest ``k_N sqrt(R_eff)`` of the discs
  (:func:`pair_overlap_bound`, :func:`wall_overlap_bound`). A bound, not the exact
  value (the softest pair a disc could be in). Not caught: a
  disc whose other contact pulls at the peak (the normal damping at separation makes
  F_n < 0; it lowers the virial by at most that pull).

The manifest and ``analysis.json`` carry ``max_overlap_over_diameter`` = {"pair",
"wall", "method"}, overlaps over the mean diameter 2 ``particles.radius_mean``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

#: the LAMMPS record (lammps_templates/flow.lmp): step, min pair virial, wall force extremes
OVERLAP_FILE = "overlaps.dat"

METHOD_EXACT = "exact, every step (numpy engine)"
METHOD_BOUND = (
    "upper bound from the largest normal forces, every step (LAMMPS: per-disc pair "
    "virial and wall force through fix ave/histo)"
)


def read_overlap_file(path: Path) -> tuple[float, float, float] | None:
    """(largest pair_q, min wall fx, max wall fx) of the last line, or None."""
    try:
        lines = [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    except OSError:
        return None
    if not lines:
        return None
    try:
        _, smin, fmin, fmax = (float(w) for w in lines[-1].split()[:4])
    except ValueError:
        return None
    return smin, fmin, fmax


def _solve(c: float, rhs, upper: float) -> float:
    """Bisection: the smallest delta in [0, upper] with ``c delta^1.5 >= rhs(delta)``
    (``rhs`` decreasing or constant); inf when even ``upper`` falls short."""
    lo, hi = 0.0, upper
    if c * upper**1.5 < rhs(upper):
        return math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if c * mid**1.5 < rhs(mid):
            lo = mid
        else:
            hi = mid
    return hi


def pair_overlap_bound(q_max: float, k_N_min: float, r_min: float) -> float:
    """Upper bound on the largest pair overlap (cm) from the largest ``pair_q`` (dyn^(1/2)...
    see lammps_templates/flow.lmp) a run reached: for every contact of disc i,
    ``k_N delta^1.5 (1 - delta / (r_i + r_min)) / 2 <= q_i``, and r_i >= r_min, so
    ``delta^1.5 (1 - delta / (2 r_min)) <= 2 q_max / k_N_min`` (rising up to 1.2 r_min;
    inf past that: the record cannot exclude a squashed smallest pair)."""
    q = max(0.0, float(q_max))
    if q == 0.0:
        return 0.0
    return _solve(k_N_min, lambda d: 2.0 * q / max(1e-300, 1.0 - d / (2.0 * r_min)), 1.2 * r_min)


def wall_overlap_bound(force_max: float, c_soft: float) -> float:
    """Upper bound on the largest wall overlap (cm): ``c_soft delta^1.5 = F_max``."""
    f = max(0.0, float(force_max))
    return (f / c_soft) ** (2.0 / 3.0) if f > 0 else 0.0


def lammps_record(directory: Path, model) -> dict | None:
    """``max_overlap_over_diameter`` from the run's ``overlaps.dat`` (None if absent)."""
    raw = read_overlap_file(Path(directory) / OVERLAP_FILE)
    if raw is None:
        return None
    q_max, fmin, fmax = raw
    p, c = model.particles, model.contacts
    types = p.types
    k_min = float(c.pair.k_N if c.pair_k_N is None else np.min(c.pair_k_N))
    wall_k = (
        np.full(len(p.radius), c.wall.k_N)
        if c.wall_k_N is None
        else np.asarray(c.wall_k_N)[types - 1]
    )
    c_wall = float(np.min(wall_k * np.sqrt(p.radius)))
    pair = pair_overlap_bound(q_max, k_min, float(p.radius.min()))
    wall = wall_overlap_bound(max(fmax, -fmin), c_wall)
    return record(pair, wall, model.r_mean, METHOD_BOUND)


def record(pair_cm: float, wall_cm: float, r_mean: float, method: str) -> dict:
    """The manifest's ``max_overlap_over_diameter``: overlaps over the mean diameter."""
    d = 2.0 * r_mean

    def frac(x: float) -> float | None:
        return None if not math.isfinite(x) else float(x) / d

    return {"pair": frac(pair_cm), "wall": frac(wall_cm), "method": method}
