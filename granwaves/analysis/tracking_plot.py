"""``tracks.png``: the tracked dense regions drawn over the space-time density picture.

Time runs to the right and height up, as in the paper's Fig. ``fig:mdtube`` (dark =
dense); each long track (:mod:`.tracking`) is a line coloured by its speed population,
broken where it crosses the periodic seam; the Otsu threshold and the event counts
(births, deaths, splits, merges) are in the title. A periodic run adds a panel for each
direction's component (:mod:`.components`), tracked on its own: the speeds its waves
report.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granwaves.analysis.fieldsio import Fields
from granwaves.analysis.tracking import Tracking, populations


def plot_tracks(
    fields: Fields,
    tracking: Tracking,
    path: str | Path,
    title: str = "",
    window: float = 2.0,
    components: dict[str, tuple[Fields, Tracking]] | None = None,
) -> Path:
    """Draw the first ``window`` seconds of the record with its tracks to ``path``; with
    ``components`` ({direction: (component fields, its tracking)}, :mod:`.components`)
    one panel more per direction, each with its own tracks."""
    # lazy: granwaves.analysis.figures +20 ms at import (bench_imports.py)
    from granwaves.analysis.figures import _pyplot, _save

    plt = _pyplot()
    nt = min(fields.nt, max(2, int(round(window / fields.dt))))
    t0 = float(fields.time[0])
    panels = [("density", fields, tracking)] + [
        (f"{d}-going component", f, tr) for d, (f, tr) in (components or {}).items()
    ]
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 3.6 * len(panels)), squeeze=False)
    for ax, (name, f, tr) in zip(axes[:, 0], panels, strict=True):
        head = (title + ": " if title else "") + (name + ", " if len(panels) > 1 else "")
        _panel(plt, ax, f, tr, nt, head)
    axes[-1, 0].set_xlabel(f"t - {t0:.2f} s")
    fig.tight_layout()
    return _save(fig, Path(path))


def _panel(plt, ax, fields: Fields, tracking: Tracking, nt: int, head: str) -> None:
    """One space-time picture with its long tracks, coloured by speed population."""
    ax.imshow(
        fields.density[:nt].T,
        origin="lower",
        aspect="auto",
        cmap="Greys",
        extent=(0.0, nt * fields.dt, float(fields.edges[0]), float(fields.edges[-1])),
    )
    member = {}
    pops = populations(tracking)
    for i, p in enumerate(pops):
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
        for i, p in enumerate(pops)
    ]
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.8)
    ev = tracking.events
    ax.set_title(
        head
        + f"threshold n = {tracking.threshold:.1f} (Otsu), {len(tracking.long_tracks())} tracks; "
        f"{ev['births']} births, {ev['deaths']} deaths, {ev['splits']} splits, "
        f"{ev['merges']} merges",
        fontsize=8,
    )
    ax.set_ylabel("y (cm)")
    ax.set_xlim(0.0, nt * fields.dt)
    ax.set_ylim(float(fields.edges[0]), float(fields.edges[-1]))
