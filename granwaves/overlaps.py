"""The largest overlaps a run reached, as the engine recorded them: the measured validity.

The paper's normal law (eq. ``eq:fnormal``) is a small-strain law; a run whose discs
overlap by a sizeable fraction of a diameter (or lose a disc through a wall, LAMMPS
"Lost atoms") describes no granular medium (:mod:`granwaves.analysis.validity`).
Each engine records


* the numpy engine, every step: the exact largest pair overlap ``r_i + r_j - |x_i - x_j|`` and
  wall overlap ``r_i - (distance to the wall)`` (:class:`granwaves.dem.ReferenceDEM`,
  ``overlap_record``);
* LAMMPS (``lammps_templates/flow.lmp``, "the largest contact forces"): at its deepest
  a contact has v_n = 0, so its normal force is elastic there, ``F = k_N sqrt(R_eff)
  delta^1.5``. Every ``run.overlap_every`` steps (1: every step, so no peak is missed,
  at 2.4x the run time, ``benchmarks/bench_overlaps.py``; the default 0: once per
  sample, 1.06x, within the noise, so a peak between samples can be missed and the record says
  so), the deck takes the largest eigenvalue of each disc's pair
  virial (at least d F / 2 for each of its contacts) and turns it into a bound on the
  disc's overlaps with the softest partner it could have (``ov_w``), and the wall force
  on each disc; ``fix ave/histo`` keeps their extremes since the start, written to
  ``overlaps.dat`` every sample (:func:`pair_overlap_bound`, :func:`wall_overlap_bound`).
  An upper bound, not the exact value: aligned contacts of one disc add up (a disc in a
  vertical chain has lambda = d F: a factor 2^(2/3) = 1.6 on delta), the partner is
  taken as the smallest disc, and delta <= x (r_max + r_min). Not caught: a disc whose
  other contact pulls at the peak (the normal damping at separation makes F_n < 0; it
  lowers the virial by at most that pull). Measured against the numpy engine's exact
  record on the same trajectory in tests/test_overlap_record.py.

Runs made during issue 21's sweeps also recorded, at the samples, the largest normal force
of the touching pairs (``compute pair/local``; ``pair_sampled`` = (F_max / kn)^(2/3) over
the mean diameter); the decks no longer do (its neighbour list changed frictional
trajectories at round-off), but such records are still read. Where the per-step pair
bound exceeds the validity limit and no sampled estimate exists, the record is
inconclusive (:mod:`granwaves.analysis.validity` then infers).

With ``run.overlap_record = "exact"`` the LAMMPS engine also takes the exact largest
overlaps every step (:mod:`granwaves.engines.exact_overlaps`, a ``fix external`` callback
that leaves the trajectory alone); they decide, and this bound stands beside them
(``bound``).

The manifest and ``analysis.json`` carry ``max_overlap_over_diameter`` = {"pair",
"wall", "method"}, overlaps over the mean diameter 2 ``particles.radius_mean``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from granwaves.normal_law import normal_law

#: the LAMMPS record (lammps_templates/flow.lmp): step, pair ov_w, wall force extremes,
#: sampled pair force
OVERLAP_FILE = "overlaps.dat"
#: the names the record's deck commands define (flow.lmp, walls_*.lmp)
DECK_NAMES = (
    "pair_virial",
    "ov_w",
    "pair_wmax",
    "wall_fmax",
    "wall_fmin",
    "wall_fmag",
    "pair_hist",
    "wall_hist",
    "pair_contacts",
    "pair_fmax",
    "overlaps",
    "r_min",
    "kN_pair_min",
    "overlap_every",
    "overlap_repeat",
)


def without_record(commands: list[str]) -> list[str]:
    """Canonical deck commands (granwaves.deck.canonical) less those of the overlap record:
    the deck as it was before issue 21 (the golden-deck tests)."""

    names = re.compile(r"\b(" + "|".join(DECK_NAMES) + r")\b")
    return [c for c in commands if not names.search(c)]


METHOD_EXACT = "exact, every step (numpy engine)"
METHOD_SAMPLED = (
    "estimate (F_max / kn)^(2/3) from the largest pair normal force at the samples "
    "(LAMMPS compute pair/local)"
)
METHOD_BOUND = (
    "upper bound from the largest normal forces, every step (LAMMPS: per-disc pair "
    "virial and wall force through fix ave/histo)"
)
#: run.overlap_every > 1: the same bound, looked at every k steps only
METHOD_BOUND_EVERY = (
    "upper bound from the largest normal forces every {k} steps (LAMMPS: per-disc pair "
    "virial and wall force through fix ave/histo; a peak between those steps can be "
    "missed: run.overlap_every = 1 catches every one)"
)


def read_overlap_file(path: Path) -> tuple[float, float, float, float] | None:
    """(largest pair ov_w, min wall fx, max wall fx) of the last line and the largest
    sampled pair normal force over all lines; None without a record."""
    try:
        lines = [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    except OSError:
        return None
    try:
        rows = [[float(w) for w in ln.split()] for ln in lines]
    except ValueError:
        return None
    rows = [r for r in rows if len(r) >= 4]
    if not rows:
        return None
    _, w_max, fmin, fmax = rows[-1][:4]
    if len(rows[-1]) < 5:  # radius classes: no sampled pair force
        return w_max, fmin, fmax, None
    sampled = max(max(r[4] for r in rows), 0.0)  # -1e20: no touching pair then
    return w_max, fmin, fmax, sampled


def pair_overlap_ratio(w_max: float, exponent: float = 1.5) -> float:
    """The root x in [0, e / (e + 1)] of ``x^e (1 - x) = w_max``, e the normal law's
    exponent (lammps_templates/flow.lmp's ``ov_w``: for every contact of a disc,
    x = delta / (r_i + r_min) satisfies ``x^e (1 - x) <= ov_w_i``); inf when ``w_max``
    exceeds the peak (Hertz: 0.6^1.5 0.4)."""
    w = max(0.0, float(w_max))
    if w == 0.0:
        return 0.0
    e = exponent
    lo, hi = 0.0, e / (e + 1.0)
    if hi**e * (1 - hi) < w:
        return math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid**e * (1 - mid) < w:
            lo = mid
        else:
            hi = mid
    return hi


def pair_overlap_bound(w_max: float, r_min: float, r_max: float, exponent: float = 1.5) -> float:
    """Upper bound on the largest pair overlap (cm): x (r_max + r_min), x from
    :func:`pair_overlap_ratio` (each disc's own bound is x (r_i + r_min))."""
    return pair_overlap_ratio(w_max, exponent) * (r_max + r_min)


def wall_overlap_bound(force_max: float, c_soft: float, exponent: float = 1.5) -> float:
    """Upper bound on the largest wall overlap (cm): ``c_soft delta^e = F_max``."""
    f = max(0.0, float(force_max))
    return (f / c_soft) ** (1.0 / exponent) if f > 0 else 0.0


def lammps_record(directory: Path, model) -> dict | None:
    """``max_overlap_over_diameter`` from the run's ``overlaps.dat`` (None if absent)."""
    raw = read_overlap_file(Path(directory) / OVERLAP_FILE)
    if raw is None:
        return None
    w_max, fmin, fmax, f_sampled = raw
    p, c = model.particles, model.contacts
    types = p.types
    wall_k = (
        np.full(len(p.radius), c.wall.k_N)
        if c.wall_k_N is None
        else np.asarray(c.wall_k_N)[types - 1]
    )
    law = normal_law(model.laws[0].normal)
    c_wall = float(np.min(law.elastic(wall_k, p.radius, 1.0)))  # F_e = c delta^e at a wall
    e = law.exponent
    pair = pair_overlap_bound(w_max, float(p.radius.min()), float(p.radius.max()), e)
    wall = wall_overlap_bound(max(fmax, -fmin), c_wall, e)
    k = model.run.overlap_every
    method = METHOD_BOUND if k == 1 else METHOD_BOUND_EVERY.format(k=k)
    out = record(pair, wall, model.r_mean, method)
    out["every_steps"] = k
    if f_sampled is not None:
        kn = model.laws[0].kn  # the paper's kn: F = kn delta^e for the mean pair
        out["pair_sampled"] = (f_sampled / kn) ** (1.0 / e) / (2.0 * model.r_mean)
        out["pair_sampled_method"] = METHOD_SAMPLED
    return out


def record(pair_cm: float, wall_cm: float, r_mean: float, method: str) -> dict:
    """The manifest's ``max_overlap_over_diameter``: overlaps over the mean diameter."""
    d = 2.0 * r_mean

    def frac(x: float) -> float | None:
        return None if not math.isfinite(x) else float(x) / d

    return {"pair": frac(pair_cm), "wall": frac(wall_cm), "method": method}
