"""Method 3, ``tracking``: dense regions followed through the space-time density picture.

This is how the paper measured its wave speeds: "the slopes of high density regions"
in the space-time diagram (Fig. ``fig:mdtube``, Table ``table:vdense``). Steps, shaped
like an MDAnalysis ``AnalysisBase`` (prepare / per sample / conclude):

1. **Threshold** (prepare). The density is smoothed over ``smooth_samples`` samples
   (0.025 s; counting noise of one sample, ~sqrt(count), is as large as the contrast of
   a weak cluster; a wave at the paper's fastest 113 cm/s crosses 2.8 bins meanwhile)
   and split by Otsu's threshold of the run's own smoothed-density histogram
   (``skimage.filters.threshold_otsu``): the value that best separates the histogram
   into two classes (minimum within-class variance): for a clustered flow the gap
   between its dilute and dense states, whatever its mean density; a homogeneous run's
   split falls in the noise and gives short, faint tracks (small weights, below).
2. **Regions** (per sample). Runs of consecutive dense bins in a sample
   (``scipy.ndimage.label`` with a 1-D structure, all samples in one call); in a
   periodic run a region touching both ends is one region across the seam. Of the
   two phases the one covering less of the space-time picture is tracked: the
   clusters of a dilute flow, the holes (dilute regions) of a dense one, where the
   dense phase percolates; a region wider than ``max_fraction`` of the tube has no
   meaningful centroid and is left out. A hopper's regions are those of the
   fluctuations about each bin's time mean (its dense bottom is not a wave).
3. **Links** (per sample pair). A region at sample t+1 overlapping a region at t
   (within ``reach`` bins, periodic) is linked to it. One-to-one links continue a
   track; a region with several successors *splits* (its track dies, each successor
   starts a track of its own), several predecessors *merge*; a region without a
   predecessor is a *birth*, without a successor a *death*. trackpy's linkers pair
   point features one to one, so they cannot represent the splits and merges the
   paper describes; overlap of labelled regions can.
4. **Tracks** (conclude). The region's centroid (circular mean of the smoothed
   excess above the threshold, so the seam is no special case) unwrapped along the
   track and fitted by y(t) = y0 + c t: the speed c with its least-squares error,
   inflated for the lag-1 autocorrelation r of the residuals by sqrt((1 + r)/(1 - r));
   lifetime; density contrast (n_in - n_out)/<n> with n_out the density 1-2 bins
   outside each edge; growth rate of the peak excess over <n> (log-linear fit); the
   densities just below/above the region (for the kinetic test, :mod:`.equilibrium`).

Per run the tracks of at least ``min_samples`` samples form a speed distribution
weighted by lifetime x contrast; its populations (modes of the weighted kernel density)
are the run's tracked waves (:func:`populations`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from granwaves.analysis.fieldsio import Fields


@dataclass(frozen=True)
class TrackingOptions:
    smooth_samples: int = 5  # running mean in time before thresholding
    gap: int = 2  # samples: breaks and specks this short are noise (:func:`clean_mask`)
    reach: int = 1  # bins: a region linked to one that overlaps it within this reach
    min_samples: int = 20  # shortest track that enters the speed distribution
    bandwidth: float = 8.0  # cm/s: smallest kernel width of the speed distribution
    min_population: float = 0.1  # weight fraction a population needs to count
    max_fraction: float = 0.7  # a region wider than this fraction of the bins has no
    # meaningful centroid: it is left out (the track breaks there)
    # which regions: "minority" (the phase, dense or dilute, that covers less of the
    # space-time picture: clusters of a dilute flow, holes of a dense one; the other is
    # the background), "dense", "dilute" or "both"
    phase: str = "minority"


@dataclass
class Track:
    """One dense (or dilute) region followed from sample to sample."""

    kind: str  # "dense" or "dilute"
    start: int  # first sample index
    samples: int
    speed: float  # cm/s, lab frame, positive upward
    speed_err: float
    lifetime: float  # s
    contrast: float  # mean (n_in - n_out) / <n>; dilute: (n_out - n_in) / <n>
    n_in: float  # mean density inside the region
    n_peak: float  # mean peak (smoothed) density of the region
    n_below: float  # mean density 1-2 bins below the region
    n_above: float  # mean density 1-2 bins above it
    growth_rate: float  # 1/s, of the peak excess over <n>
    growth_rate_err: float
    born: str  # "start" (first sample), "birth", "split", "merge"
    ended: str  # "end" (last sample), "death", "split", "merge"
    path: np.ndarray = field(repr=False)  # (samples, 3): t (s), unwrapped y (cm), excess
    # (the region's peak smoothed density above <n>; below it for a dilute region)

    @property
    def weight(self) -> float:
        return self.lifetime * max(self.contrast, 0.0) if math.isfinite(self.speed) else 0.0

    @property
    def n_ahead(self) -> float:
        return self.n_above if self.speed > 0 else self.n_below

    @property
    def n_behind(self) -> float:
        return self.n_below if self.speed > 0 else self.n_above

    def to_json(self) -> dict:
        d = asdict(self)
        d.pop("path")
        return d


@dataclass
class Tracking:
    """All tracks of a run and the events that start and end them."""

    threshold: float
    mean_density: float
    tracks: list[Track]
    events: dict[str, int]  # births, deaths, splits, merges
    n_regions: int
    dt: float
    length: float
    periodic: bool
    options: TrackingOptions

    def long_tracks(self) -> list[Track]:
        return [t for t in self.tracks if t.samples >= self.options.min_samples]

    def to_json(self, max_tracks: int = 50) -> dict:
        long = sorted(self.long_tracks(), key=lambda t: -t.weight)
        return {
            "threshold": self.threshold,
            "threshold_rule": "Otsu split of the run's smoothed density histogram",
            "mean_density": self.mean_density,
            "n_regions": self.n_regions,
            "n_tracks": len(self.tracks),
            "n_long_tracks": len(long),
            "events": dict(self.events),
            "populations": [p.to_json() for p in populations(self)],
            "tracks": [t.to_json() for t in long[:max_tracks]],
        }


@dataclass
class Population:
    """A mode of the weighted track-speed distribution: one tracked wave of a run."""

    speed: float
    speed_err: float
    weight_fraction: float
    n_tracks: int
    tracks: list[Track] = field(repr=False)

    @property
    def direction(self) -> str:
        return "up" if self.speed > 0 else "down"

    def to_json(self) -> dict:
        return {
            "direction": self.direction,
            "speed": self.speed,
            "speed_err": self.speed_err,
            "weight_fraction": self.weight_fraction,
            "n_tracks": self.n_tracks,
        }


def otsu_threshold(values: np.ndarray) -> float:
    """Otsu's split of the values (skimage), or NaN (nothing to split: no regions) if
    they do not vary beyond round-off, as a static column's up- or down-going component
    (:mod:`.components`) does not."""
    from skimage.filters import threshold_otsu  # lazy: +1.9 ms at import (bench_imports.py)

    v = values[np.isfinite(values)]
    if v.size == 0 or np.ptp(v) <= 1e-9 * max(float(np.abs(v).max()), 1e-300):
        return math.nan
    return float(threshold_otsu(v, nbins=256))


def label_regions(mask: np.ndarray, periodic: bool) -> tuple[np.ndarray, int]:
    """Label the runs of True in each row (sample); one label across a periodic seam."""
    from scipy.ndimage import label  # lazy: scipy.ndimage +202 ms at import (bench_imports.py)

    lab, n = label(mask, structure=np.array([[0, 0, 0], [1, 1, 1], [0, 0, 0]]))
    if periodic and n and mask.shape[1] > 1:
        seam = mask[:, 0] & mask[:, -1]
        if np.any(seam):
            remap = np.arange(n + 1)
            remap[lab[seam, -1]] = lab[seam, 0]
            lab = remap[lab]
            used = np.unique(lab[lab > 0])
            dense = np.zeros(n + 1, dtype=lab.dtype)
            dense[used] = np.arange(1, used.size + 1)
            lab, n = dense[lab], int(used.size)
    return lab, int(n)


def clean_mask(mask: np.ndarray, opts: TrackingOptions, periodic: bool) -> np.ndarray:
    """Counting noise at the threshold makes a region's edge flicker: a dense region
    would break for one sample (a false split and merge) and specks of noise would be
    born and die. A closing over one bin in space fills a one-bin hole; a closing then
    an opening in time (``gap`` samples) mends the breaks and removes the specks
    (``scipy.ndimage`` binary morphology)."""
    from scipy.ndimage import binary_closing, binary_opening  # lazy: +202 ms (bench_imports.py)

    if opts.gap < 1:
        return mask
    g = opts.gap
    wrap = "wrap" if periodic else "edge"
    m = np.pad(np.pad(mask, ((g, g), (0, 0)), mode="edge"), ((0, 0), (1, 1)), mode=wrap)
    m = binary_closing(m, np.ones((1, 3), dtype=bool))  # a one-bin hole in a region
    s = np.ones((2 * g + 1, 1), dtype=bool)
    m = binary_opening(binary_closing(m, s), s)
    return m[g:-g, 1:-1]


def link_pairs(lab: np.ndarray, reach: int, periodic: bool) -> np.ndarray:
    """(predecessor, successor) label pairs of overlapping regions in consecutive samples."""
    a = lab[:-1]
    pairs = []
    for s in range(-reach, reach + 1):
        if periodic:
            b = np.roll(lab[1:], s, axis=1)
        else:
            b = np.zeros_like(lab[1:])
            if s >= 0:
                b[:, s:] = lab[1:, : lab.shape[1] - s]
            else:
                b[:, :s] = lab[1:, -s:]
        ok = (a > 0) & (b > 0)
        pairs.append(np.stack([a[ok], b[ok]], axis=1))
    p = np.concatenate(pairs).astype(np.int64)
    base = int(lab.max()) + 1
    code = np.unique(p[:, 0] * base + p[:, 1])
    return np.stack([code // base, code % base], axis=1)


def _region_props(fields: Fields, values: np.ndarray, smooth: np.ndarray, lab: np.ndarray,
                  n: int, thr: float) -> dict[str, np.ndarray]:  # fmt: skip
    """Per region: sample, size, centroid (cm), mean and peak value, values below/above."""
    flat, idx = lab.ravel(), np.arange(1, n + 1)
    size = np.bincount(flat, minlength=n + 1).astype(float)
    row = np.zeros(n + 1, dtype=int)
    row[flat] = np.broadcast_to(np.arange(lab.shape[0])[:, None], lab.shape).ravel()
    n_in = np.bincount(flat, values.ravel(), minlength=n + 1) / np.maximum(size, 1)
    peak = np.full(n + 1, -np.inf)
    np.maximum.at(peak, flat, smooth.ravel())
    w = np.clip(smooth - thr, 1e-12, None).ravel()
    theta = 2 * np.pi * np.broadcast_to(fields.centers[None, :], lab.shape).ravel() / fields.length
    sx = np.bincount(flat, w * np.cos(theta), minlength=n + 1)
    sy = np.bincount(flat, w * np.sin(theta), minlength=n + 1)
    centroid = np.mod(np.arctan2(sy, sx), 2 * np.pi) * fields.length / (2 * np.pi)
    mask = lab > 0
    nb = lab.shape[1]
    sides = {}
    for side in (-1, 1):
        total, count = np.zeros(n + 1), np.zeros(n + 1)
        nxt = np.roll(mask, -side, axis=1)
        if not fields.periodic:
            nxt[:, nb - 1 if side > 0 else 0] = True  # no outside beyond an open end
        t_e, y_e = np.nonzero(mask & ~nxt)  # the region's last bin on this side
        lbl = lab[t_e, y_e]
        for dist in (1, 2):
            yy = y_e + side * dist
            yy = np.mod(yy, nb) if fields.periodic else yy
            ok = (yy >= 0) & (yy < nb)
            ok[ok] &= ~mask[t_e[ok], yy[ok]]
            np.add.at(total, lbl[ok], values[t_e[ok], yy[ok]])
            np.add.at(count, lbl[ok], 1.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            sides[side] = (total / count)[idx]
    return {
        "row": row[idx],
        "size": size[idx],
        "centroid": centroid[idx],
        "n_in": n_in[idx],
        "peak": peak[idx],
        "below": sides[-1],
        "above": sides[1],
    }


def line_fit(
    t: np.ndarray, y: np.ndarray, floor_var: float = 0.0
) -> tuple[float, float, np.ndarray]:
    """Slope of y(t) by least squares, its error inflated for lag-1 correlated residuals
    (sqrt((1 + r)/(1 - r)), r clipped to [0, 0.95]), and the residuals. ``floor_var``:
    the smallest residual variance (a centroid resting on one bin still has the bin's
    quantisation error dy^2 / 12)."""
    tc = t - t.mean()
    sxx = float((tc * tc).sum())
    slope = float((tc * (y - y.mean())).sum() / sxx)
    res = y - y.mean() - slope * tc
    var = max(float((res * res).sum()) / max(t.size - 2, 1), floor_var)
    err = math.sqrt(var / sxx)
    if t.size > 4 and np.any(res != 0):
        r1 = float((res[1:] * res[:-1]).sum() / (res * res).sum())
        r1 = min(max(r1, 0.0), 0.95)
        err *= math.sqrt((1 + r1) / (1 - r1))
    return slope, err, res


def _nanmean(x: np.ndarray, default: float) -> float:
    ok = np.isfinite(x)
    return float(x[ok].mean()) if np.any(ok) else default


def _fit_track(chain: list[int], props: dict, fields: Fields, nbar: float) -> dict:
    """Speed, growth and densities of one chain of linked regions (mirrored values)."""
    rows = props["row"][chain]
    t = rows * fields.dt
    y = np.unwrap(props["centroid"][chain], period=fields.length)
    q = fields.dy**2 / 12.0
    speed, err = line_fit(t, y, q)[:2] if len(chain) >= 3 else (math.nan, math.nan)
    excess = np.clip(props["peak"][chain] - nbar, 1e-3 * nbar, None)
    g, ge = line_fit(t, np.log(excess))[:2] if len(chain) >= 5 else (math.nan, math.nan)
    below, above = props["below"][chain], props["above"][chain]
    outside = np.where(np.isfinite(below), below, above)
    outside = np.where(np.isfinite(above) & np.isfinite(below), 0.5 * (below + above), outside)
    outside = np.where(np.isfinite(outside), outside, nbar)
    return {
        "t": t,
        "y": y,
        "excess": excess,
        "speed": speed,
        "err": err,
        "g": g,
        "ge": ge,
        "contrast": float(np.mean(props["n_in"][chain] - outside) / nbar),
        "n_in": float(np.mean(props["n_in"][chain])),
        "peak": float(np.mean(props["peak"][chain])),
        "below": _nanmean(below, nbar),
        "above": _nanmean(above, nbar),
    }


def _track_kind(
    fields: Fields, values: np.ndarray, smooth: np.ndarray, thr: float, nbar: float,
    kind: str, opts: TrackingOptions,
) -> tuple[list[Track], dict[str, int], int]:  # fmt: skip
    """Tracks of the regions where ``smooth > thr`` (dense; dilute: mirrored values)."""
    lab, n = label_regions(clean_mask(smooth > thr, opts, fields.periodic), fields.periodic)
    events = {"births": 0, "deaths": 0, "splits": 0, "merges": 0}
    if n == 0:
        return [], events, 0
    size = np.bincount(lab.ravel(), minlength=n + 1)
    if np.any(size[1:] > opts.max_fraction * fields.nb):  # a background, not a region
        keep = size <= opts.max_fraction * fields.nb
        keep[0] = False
        lab, n = label_regions(keep[lab], fields.periodic)
        if n == 0:
            return [], events, 0
    props = _region_props(fields, values, smooth, lab, n, thr)
    pairs = link_pairs(lab, opts.reach, fields.periodic) - 1  # 0-based region indices
    n_succ = np.bincount(pairs[:, 0], minlength=n)
    n_pred = np.bincount(pairs[:, 1], minlength=n)
    succ_of = np.full(n, -1)
    pred_of = np.full(n, -1)
    one = n_succ[pairs[:, 0]] == 1
    succ_of[pairs[one, 0]] = pairs[one, 1]
    pred_of[pairs[:, 1]] = pairs[:, 0]
    last = fields.nt - 1
    row = props["row"]
    events = {
        "births": int(np.sum((n_pred == 0) & (row > 0))),
        "deaths": int(np.sum((n_succ == 0) & (row < last))),
        "splits": int(np.sum(n_succ >= 2)),
        "merges": int(np.sum(n_pred >= 2)),
    }
    starts = ~((n_pred == 1) & (n_succ[np.maximum(pred_of, 0)] == 1))
    mirror = kind == "dilute"
    tracks = []
    for r in np.nonzero(starts)[0][np.argsort(row[starts], kind="stable")]:
        chain = [int(r)]
        while n_succ[chain[-1]] == 1 and n_pred[succ_of[chain[-1]]] == 1:
            chain.append(int(succ_of[chain[-1]]))
        first, end = chain[0], chain[-1]
        born = (
            "start" if row[first] == 0
            else "merge" if n_pred[first] >= 2
            else "split" if n_pred[first] == 1
            else "birth"
        )  # fmt: skip
        ended = (
            "end" if row[end] == last
            else "split" if n_succ[end] >= 2
            else "merge" if n_succ[end] == 1
            else "death"
        )  # fmt: skip
        f = _fit_track(chain, props, fields, nbar)

        def back(v: float) -> float:  # mirrored value -> density
            return 2 * nbar - v if mirror else v

        tracks.append(
            Track(
                kind=kind,
                start=int(row[first]),
                samples=len(chain),
                speed=f["speed"],
                speed_err=f["err"],
                lifetime=len(chain) * fields.dt,
                contrast=f["contrast"],
                n_in=back(f["n_in"]),
                n_peak=back(f["peak"]),
                n_below=back(f["below"]),
                n_above=back(f["above"]),
                growth_rate=f["g"],
                growth_rate_err=f["ge"],
                born=born,
                ended=ended,
                path=np.stack([f["t"], f["y"], f["excess"]], axis=1),
            )
        )
    return tracks, events, n


def _phases(dense: np.ndarray, phase: str) -> tuple[str, ...]:
    if phase == "both":
        return ("dense", "dilute")
    if phase == "minority":
        return ("dense",) if dense.mean() <= 0.5 else ("dilute",)
    return (phase,)


def track_regions(fields: Fields, opts: TrackingOptions | None = None) -> Tracking:
    """Detect, link and fit the dense and dilute regions of ``fields`` (module docstring)."""
    from scipy.ndimage import uniform_filter1d  # lazy: +202 ms at import (bench_imports.py)

    opts = opts or TrackingOptions()
    raw = fields.density
    if not fields.translation_invariant:
        # a hopper (or an open tube) has a mean density profile: a dense bottom is not a
        # wave; follow the fluctuations about each bin's time mean
        raw = raw - raw.mean(axis=0, keepdims=True) + fields.mean_density()
    smooth = (
        uniform_filter1d(raw, size=opts.smooth_samples, axis=0, mode="nearest")
        if opts.smooth_samples > 1
        else raw
    )
    nbar = fields.mean_density()
    thr = otsu_threshold(smooth.ravel())
    tracks: list[Track] = []
    events = {"births": 0, "deaths": 0, "splits": 0, "merges": 0}
    n_regions = 0
    if math.isfinite(thr) and fields.nt >= 2:
        for kind in _phases(smooth > thr, opts.phase):
            if kind == "dense":
                got = _track_kind(fields, raw, smooth, thr, nbar, kind, opts)
            else:
                got = _track_kind(
                    fields, 2 * nbar - raw, 2 * nbar - smooth, 2 * nbar - thr, nbar, kind, opts
                )
            tracks += got[0]
            events = {k: events[k] + got[1][k] for k in events}
            n_regions += got[2]
    return Tracking(
        thr, nbar, tracks, events, n_regions, fields.dt, fields.length, fields.periodic, opts
    )


def populations(tracking: Tracking) -> list[Population]:
    """Modes of the weighted track-speed distribution, heaviest first.

    A Gaussian kernel density of the long tracks' speeds (weights lifetime x contrast,
    width the larger of ``bandwidth`` and the weighted median track error) is split at
    its minima; each part with at least ``min_population`` of the weight is a
    population. Its speed is the weighted mean, its error the weighted scatter of its
    tracks over sqrt(effective number of tracks), or the single track's own error.
    """
    long = [t for t in tracking.long_tracks() if math.isfinite(t.speed) and t.weight > 0]
    if not long:
        return []
    c = np.array([t.speed for t in long])
    e = np.array([t.speed_err for t in long])
    w = np.array([t.weight for t in long])
    order = np.argsort(e)
    med_err = float(e[order][np.searchsorted(np.cumsum(w[order]), 0.5 * w.sum())])
    h = max(tracking.options.bandwidth, 2.0 * med_err)
    grid = np.linspace(c.min() - 3 * h, c.max() + 3 * h, 512)
    kde = (w[None, :] * np.exp(-0.5 * ((grid[:, None] - c[None, :]) / h) ** 2)).sum(axis=1)
    interior = np.nonzero((kde[1:-1] < kde[:-2]) & (kde[1:-1] <= kde[2:]))[0] + 1
    cuts = grid[interior]
    part = np.searchsorted(cuts, c)
    out = []
    for p in np.unique(part):
        sel = part == p
        wp = w[sel]
        if wp.sum() < tracking.options.min_population * w.sum():
            continue
        mean = float((wp * c[sel]).sum() / wp.sum())
        if sel.sum() >= 2:
            n_eff = wp.sum() ** 2 / (wp * wp).sum()
            var = float((wp * (c[sel] - mean) ** 2).sum() / wp.sum())
            err = math.sqrt(var / max(n_eff - 1.0, 1.0))
            err = max(err, float(np.sqrt((wp * wp * e[sel] ** 2).sum()) / wp.sum()))
        else:
            err = float(e[sel][0])
        members = [t for t, s in zip(long, sel, strict=True) if s]
        out.append(Population(mean, err, float(wp.sum() / w.sum()), int(sel.sum()), members))
    out.sort(key=lambda p: -p.weight_fraction)
    return out
