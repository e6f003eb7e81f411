"""``tracks.png``: the tracked dense regions drawn over the space-time density picture.

Time runs to the right and height up, as in the paper's Fig. ``fig:mdtube`` (dark =
dense); each long track (:mod:`.tracking`) is a line coloured by its speed population,
broken where it crosses the periodic seam; the Otsu threshold and the event counts
(births, deaths, splits, merges) are in the title.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granwaves.analysis.fieldsio import Fields
from granwaves.analysis.tracking import Tracking, populations


def plot_tracks(
    fields: Fields, tracking: Tracking, path: str | Path, title: str = "", window: float = 2.0
) -> Path:
    """Draw the first ``window`` seconds of the record with its tracks to ``path``."""
    from granwaves.analysis.figures import _pyplot, _save

    plt = _pyplot()
    nt = min(fields.nt, max(2, int(round(window / fields.dt))))
    t0 = float(fields.time[0])
    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.imshow(
        fields.density[:nt].T,
        origin="lower",
        aspect="auto",
        cmap="Greys",
        extent=(0.0, nt * fields.dt, float(fields.edges[0]), float(fields.edges[-1])),
    )
    member = {}
    for i, p in enumerate(populations(tracking)):
        for t in p.tracks:
            member[id(t)] = (i, p)
    for t in tracking.long_tracks():
        tt, yy = t.path[:, 0], t.path[:, 1]
        keep = tt < nt * fields.dt
        if not np.any(keep):
            continue
        tt, yy = tt[keep], yy[keep]
        y = np.mod(yy, fields.length) if fields.periodic else yy
        jump = np.nonzero(np.abs(np.diff(y)) > 0.5 * fields.length)[0] + 1
        colour = f"C{member[id(t)][0] % 10}" if id(t) in member else "0.6"
        for seg_t, seg_y in zip(np.split(tt, jump), np.split(y, jump), strict=True):
            ax.plot(seg_t, seg_y, color=colour, lw=1.4)
    handles = [
        plt.Line2D([], [], color=f"C{i % 10}", label=f"{p.speed:+.1f} ± {p.speed_err:.1f} cm/s")
        for i, p in enumerate(populations(tracking))
    ]
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.8)
    ev = tracking.events
    ax.set_title(
        (title + ": " if title else "")
        + f"threshold n = {tracking.threshold:.1f} (Otsu), {len(tracking.long_tracks())} tracks; "
        f"{ev['births']} births, {ev['deaths']} deaths, {ev['splits']} splits, "
        f"{ev['merges']} merges",
        fontsize=8,
    )
    ax.set_xlabel(f"t - {t0:.2f} s")
    ax.set_ylabel("y (cm)")
    ax.set_xlim(0.0, nt * fields.dt)
    ax.set_ylim(float(fields.edges[0]), float(fields.edges[-1]))
    fig.tight_layout()
    return _save(fig, Path(path))
