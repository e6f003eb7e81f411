"""Speeds of density waves from binned fields, by two independent methods (and any
further one of the registry, :mod:`.wave_methods`, each measured alone and paired).

* ``xcorr``: the space-time correlation ``C(s, tau) = <dn(y, t) dn(y + s, t + tau)>``
  (periodic wrap in s for periodic runs, band-limited sub-bin interpolation), and its
  slant stack ``R(c) = mean_tau C(c tau, tau)``: every ridge ``s = c tau`` is a wave.
* ``fourier``: peaks of the 2-D power spectrum ``|dn(k, omega)|^2`` at each
  wavenumber k > 0, clustered by phase velocity ``omega / k``.

Both detect all significant waves on the whole record, then measure each in
``n_blocks`` consecutive time blocks: the speed is the block mean and its error the
standard error of the block estimates (block statistics), on blocks at least two
autocorrelation times tau of the pattern long (consecutive blocks merged when tau is
long; :mod:`granwaves.stats`), scaled by Student's t. A record shorter than ten tau
gives speeds without an error ("record shorter than 10 tau" in the notes). Speeds are lab frame,
positive upward (docs/design.md). A wave that moves more than ``max_bins_per_sample`` bins
between samples cannot be resolved by the Fourier method (its high-k modes fold over
the temporal Nyquist frequency) and is flagged ``aliased`` with no speed; the paper's
criterion for a kinetic wave's speed is eq. ``eq:kvel``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from granwaves.analysis.spectral import fourier_block_speed, fourier_detect, open_detect
from granwaves.analysis.wave_methods import MethodInput, per_run_methods
from granwaves.analysis.wavecore import (
    Candidate,
    NotEnoughData,
    Wave,
    WaveOptions,
    density_fluctuations,
    fan_bands,
    fan_filter,
    merge_blocks,
    pattern_tau,
)
from granwaves.analysis.xcorr import (
    xcorr_block_speed,
    xcorr_detect,
)
from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.stats import BLOCK_TAUS, MIN_BLOCKS, block_bounds, block_error, short_record_note


@dataclass
class WaveResult:
    """Waves found by the per-run methods (:mod:`.wave_methods`), paired, the dominant
    first; ``measured``: each method's own waves."""

    waves: list[dict]
    status: str  # "ok", "no significant wave", "aliased"
    notes: list[str] = field(default_factory=list)
    weak: list[dict] = field(default_factory=list)  # candidates seen weakly by one method
    dt: float = math.nan
    dy: float = math.nan
    n_samples: int = 0
    detrend: str = ""
    tau: float = math.nan  # samples: lifetime of the pattern (blocks >= 2 tau)
    measured: dict[str, list[Wave]] = field(default_factory=dict)

    @property
    def xcorr(self) -> list[Wave]:
        return self.measured.get("xcorr", [])

    @property
    def fourier(self) -> list[Wave]:
        return self.measured.get("fourier", [])

    def dominant(self) -> dict | None:
        return self.waves[0] if self.waves else None

    def as_dict(self) -> dict:
        dom = self.dominant()
        out = {
            "speed": None if dom is None else dom["speed"],
            "stderr": None if dom is None else dom["stderr"],
            "method": None if dom is None else dom["method"],
            "direction": None if dom is None else dom["direction"],
            "status": self.status,
            "aliased": any(w["aliased"] for w in self.waves),
            "agree": None if dom is None else dom["agree"],
            "n_waves": len(self.waves),
            "waves": self.waves,
            "notes": self.notes,
            "weak_candidates": self.weak,
            "sampling": {
                "dt": self.dt,
                "bin_height": self.dy,
                "n_samples": self.n_samples,
                "detrend": self.detrend,
                "max_resolvable_speed": self.dy / self.dt,
                "pattern_tau_samples": self.tau,
                "pattern_tau_s": self.tau * self.dt,
            },
        }
        return out


def _block_estimates(
    method: str,
    cand: Candidate,
    others: list[float],
    blocks: list[np.ndarray],
    dt: float,
    dy: float,
    periodic: bool,
    base_window: float,
    opts: WaveOptions,
) -> list[float]:
    """The wave's speed in each block (NaN where not found); ``others``: other waves."""
    window = min([base_window] + [0.5 * abs(cand.speed - c) for c in others])
    if method == "fourier":
        return [
            fourier_block_speed(b, dt, dy, periodic, cand.speed, window, opts, tuple(others))
            for b in blocks
        ]
    if others:
        # several waves at once: isolate this one (fan filter) before measuring its ridge
        lo, hi, taper = fan_bands([cand.speed] + others)[0]
        full = fan_filter(np.concatenate(blocks), dt, dy, lo, hi, taper)
        blocks = np.split(full, np.cumsum([len(b) for b in blocks])[:-1])
    return [xcorr_block_speed(b, dt, dy, periodic, cand.speed, window, opts) for b in blocks]


def _measure(
    method: str,
    cands: list[Candidate],
    blocks: list[np.ndarray],
    dt: float,
    dy: float,
    periodic: bool,
    base_window: list[float],
    opts: WaveOptions,
    tau: float = 0.5,
) -> list[Wave]:
    """Block statistics for each candidate; keeps those found in enough blocks.

    First each candidate is measured alone; the survivors (and the dominant) are then
    measured again knowing each other (search windows, fan filter, unresolved modes).
    """

    def support(est: list[float]) -> float:
        return sum(np.isfinite(e) for e in est) / max(1, len(blocks))

    def too_fast(c: Candidate) -> bool:
        return abs(c.speed) * dt / dy > opts.max_bins_per_sample

    first = [
        _block_estimates(method, c, [], blocks, dt, dy, periodic, w, opts)
        for c, w in zip(cands, base_window, strict=True)
    ]
    keep = [
        i
        for i, (c, est) in enumerate(zip(cands, first, strict=True))
        if i == 0 or too_fast(c) or support(est) >= opts.min_support
    ]
    waves = []
    for i in keep:
        cand = cands[i]
        others = [cands[j].speed for j in keep if j != i]
        est = first[i]
        if others:
            est = _block_estimates(
                method, cand, others, blocks, dt, dy, periodic, base_window[i], opts
            )
        good = [e for e in est if np.isfinite(e)]
        bps = abs(cand.speed) * dt / dy
        note = ""
        length = min(len(b) for b in blocks) if blocks else 0
        group = max(1, math.ceil(BLOCK_TAUS * tau / max(length, 1)))
        if len(good) >= 3:
            speed = float(np.mean(good))
            merged = merge_blocks(est, group)
            n_samples = sum(len(b) for b in blocks)
            stderr = block_error(merged) if len(merged) >= MIN_BLOCKS else None
            stderr = math.nan if stderr is None else stderr
            if short_record_note(n_samples, tau):
                stderr = math.nan
                note = short_record_note(n_samples, tau)
            elif not np.isfinite(stderr):
                note = f"fewer than {MIN_BLOCKS} blocks of 2 tau ({tau:.3g} samples): no error"
        else:
            speed, stderr = cand.speed, math.nan
            note = f"found in only {len(good)} of {len(blocks)} blocks: no block error"
        aliased = too_fast(cand)
        if aliased:
            note = (
                f"moves {bps:.2f} bins per sample (> {opts.max_bins_per_sample:g}): too fast "
                "for this sampling (aliased); sample more often (smaller run.sample_every)"
            )
        waves.append(
            Wave(
                method=method,
                speed=None if aliased else speed,
                stderr=None if aliased or not np.isfinite(stderr) else stderr,
                full_record_speed=cand.speed,
                strength=cand.strength,
                support=support(est),
                n_blocks=len(good),
                block_speeds=[float(e) for e in est],
                bins_per_sample=bps,
                aliased=aliased,
                note=note,
            )
        )
    return waves


def _pair(measured: dict[str, list[Wave]]) -> list[dict]:
    """Pair the methods' waves by speed (``measured``: in the order of
    :func:`.wave_methods.per_run_methods`, the lead's waves first): each row takes the
    nearest unused wave of each further method, whose unmatched waves are rows of their
    own. ``agree``: every two methods' speeds within 2 combined errors; ``z_difference``:
    the largest of their z."""
    rows: list[dict[str, Wave]] = []
    for name, found in measured.items():
        used: set[int] = set()
        for row in list(rows):
            a = next(iter(row.values()))
            best, best_d = None, math.inf
            for j, b in enumerate(found):
                if j in used:
                    continue
                d = abs(a.full_record_speed - b.full_record_speed)
                tol = max(0.3 * abs(a.full_record_speed), 3.0 * _combined(a, b), 5.0)
                if d <= tol and d < best_d:
                    best, best_d = j, d
            if best is not None:
                used.add(best)
                row[name] = found[best]
        rows += [{name: b} for j, b in enumerate(found) if j not in used]
    out = []
    for row in rows:
        lead = next(iter(row.values()))
        agree, z = None, None
        timed = [w for w in row.values() if w.speed is not None]
        for i, a in enumerate(timed):
            for b in timed[i + 1 :]:
                se = _combined(a, b)
                zab = (a.speed - b.speed) / se if se > 0 else math.inf
                z = zab if z is None or abs(zab) > abs(z) else z
        if z is not None:
            agree = bool(abs(z) <= 2.0)
        out.append(
            {
                "speed": lead.speed,
                "stderr": lead.stderr,
                "method": lead.method,
                "direction": lead.direction,
                "aliased": any(w.aliased for w in row.values()),
                "agree": agree,
                "z_difference": z,
                **{m: (row[m].as_dict() if m in row else None) for m in measured},
            }
        )
    return out


def _combined(a: Wave, b: Wave) -> float:
    se = [w.stderr for w in (a, b) if w.stderr is not None and np.isfinite(w.stderr)]
    return math.sqrt(sum(s * s for s in se)) if se else 0.0


def _fourier_blocks(
    x: np.ndarray, cands: list[Candidate], dt: float, dy: float, opts: WaveOptions
) -> list[np.ndarray]:
    """Blocks for the Fourier method: as for xcorr, but longer (down to 4 blocks) when
    two waves are closer in speed than 6 frequency bins at the lowest wavenumber."""
    nt, nb = x.shape
    n_blocks = opts.n_blocks
    speeds = sorted(c.speed for c in cands)
    if len(speeds) > 1:
        gap = min(b - a for a, b in zip(speeds, speeds[1:], strict=False))
        k1 = 2 * np.pi / (nb * dy)
        needed = 6.0 * 2 * np.pi / (k1 * max(gap, 1e-9) * dt)  # samples per block
        n_blocks = int(np.clip(nt // max(1, int(needed)), 4, opts.n_blocks))
    return [x[a:b] for a, b in block_bounds(nt, opts.min_block, n_blocks)]


def _same_wave(a: Candidate, b: Candidate) -> bool:
    """Two methods' candidates are one wave if their speeds are close."""
    tol = max(0.3 * abs(a.speed), 5.0, 2.0 * np.nanmax([a.width, b.width, 0.0]))
    return abs(a.speed - b.speed) <= tol


def _significant(
    cands: list[Candidate], other: list[Candidate], opts: WaveOptions
) -> tuple[list[Candidate], list[Candidate]]:
    """Split candidates into waves and weak ones: besides the dominant, a wave is
    confirmed by the other method or at least ``single_method_fraction`` as strong."""
    keep, weak = [], []
    for i, c in enumerate(cands):
        confirmed = any(_same_wave(c, o) for o in other)
        strong = c.strength >= opts.single_method_fraction * cands[0].strength
        (keep if i == 0 or confirmed or strong else weak).append(c)
    return keep, weak


#: an open system (hopper, open tube) holds a wave only while it holds this fraction of
#: its largest load
POPULATED_FRACTION = 0.1


def populated_part(fields: Fields) -> tuple[Fields, str]:
    """An open system's record up to the last sample that holds POPULATED_FRACTION of
    its largest load, and a note when it emptied earlier ('' otherwise)."""
    if fields.periodic or fields.nt == 0:
        return fields, ""
    total = fields.count.sum(axis=1)
    full = np.flatnonzero(total >= POPULATED_FRACTION * total.max()) if total.max() > 0 else []
    last = int(full[-1]) + 1 if len(full) else 0
    if last >= fields.nt:
        return fields, ""
    note = (
        f"the open system emptied: only the first {last} of {fields.nt} samples hold "
        f"{POPULATED_FRACTION:.0%} of its largest load; waves are measured on those"
    )
    return fields.select(0, last), note


def minimum_samples(opts: WaveOptions) -> int:
    """Samples needed for a wave speed with a block error: 4 blocks of ``min_block``."""
    return 4 * opts.min_block


def measure_waves(
    fields: Fields, opts: WaveOptions | None = None, fields_tau: float = 0.5
) -> WaveResult:
    """All significant density waves of ``fields`` by both methods, dominant first.

    ``fields_tau``: a further correlation time (samples) the blocks must exceed, e.g.
    the flow velocity's; the pattern's own lifetime (:func:`pattern_tau`) is measured.

    Raises InputError if the record is too short (fewer than 4 blocks of
    ``opts.min_block`` samples) or the bins are unequal.
    """
    opts = opts or WaveOptions()
    fields, emptied = populated_part(fields)
    if emptied and fields.nt < minimum_samples(opts):
        result = WaveResult([], "no significant wave", dt=fields.dt, dy=fields.dy)
        result.notes.append(emptied)
        return result
    if fields.nt < minimum_samples(opts):
        raise NotEnoughData(
            f"{fields.source}: not enough data for a wave speed: {fields.nt} samples, "
            f"need at least {minimum_samples(opts)} (4 blocks of {opts.min_block})"
        )
    if not fields.uniform_bins:
        raise InputError(f"{fields.source}: the wave analysis needs equal bin heights ('edges')")
    if fields.nb < 4:
        raise NotEnoughData(f"{fields.source}: not enough bins for a wave speed ({fields.nb} < 4)")
    x, detrend = density_fluctuations(fields)
    dt, dy, periodic = fields.dt, fields.dy, fields.periodic
    result = WaveResult([], "ok", dt=dt, dy=dy, n_samples=fields.nt, detrend=detrend)
    if emptied:
        result.notes.append(emptied)
    if not np.any(x.std(axis=0) > 0):
        result.status = "no significant wave"
        result.notes.append("the density does not fluctuate")
        return result
    bounds = block_bounds(fields.nt, opts.min_block, opts.n_blocks)
    blocks = [x[a:b] for a, b in bounds]
    t_block = bounds[0][1] - bounds[0][0]
    lag_b = min(opts.max_lag, t_block // 2)

    xc, cmap, _ = xcorr_detect(x, dt, dy, periodic, opts)
    fc = fourier_detect(x, dt, dy, True, opts)[0] if periodic else open_detect(x, dt, dy, opts)
    xc, weak_x = _significant(xc, fc, opts)
    fc, weak_f = _significant(fc, xc, opts)
    result.weak = [
        {"method": m, "speed": c.speed, "strength": c.strength}
        for m, cands in (("xcorr", weak_x), ("fourier", weak_f))
        for c in cands
    ]
    # block search windows: a few peak widths at the block's own resolution
    base_x = [
        max(4.0 * c.width * opts.max_lag / lag_b if np.isfinite(c.width) else 0.0, 0.0) for c in xc
    ]
    base_x = [max(b, 4.0 * dy / (lag_b * dt)) for b in base_x]
    base_f = [math.inf for _ in fc]  # fourier_block_speed limits itself to +-3 bins
    tau = max(pattern_tau(x), fields_tau)
    result.tau = tau
    fblocks = _fourier_blocks(x, fc, dt, dy, opts)
    built_in = {
        "xcorr": lambda: _measure("xcorr", xc, blocks, dt, dy, periodic, base_x, opts, tau),
        "fourier": lambda: _measure("fourier", fc, fblocks, dt, dy, periodic, base_f, opts, tau),
    }
    given = MethodInput(fields, x, dt, dy, periodic, blocks, tau, opts)
    for m in per_run_methods():
        result.measured[m.name] = built_in[m.name]() if m.measure is None else m.measure(given)
    if short_record_note(fields.nt, tau):
        result.notes.append(short_record_note(fields.nt, tau))
    result.waves = _pair(result.measured)
    if not result.waves:
        result.status = "no significant wave"
        result.notes.append("no correlation ridge or spectral peak above the noise")
    elif result.waves[0]["aliased"]:
        result.status = "aliased"
        result.notes.append("the dominant wave is too fast for the sampling: no speed reported")
    for w in result.waves:
        if w["agree"] is False:
            each = [(m, w[m]) for m in result.measured if w[m] and w[m]["speed"] is not None]
            result.notes.append(
                f"methods disagree on the {w['direction']} wave: "
                + ", ".join(
                    f"{m} {d['speed']:.4g} +- {d['stderr'] or math.nan:.2g}" for m, d in each
                )
                + " cm/s"
            )
    return result
