"""Space-time diagrams like the paper's Fig. ``fig:mdtube``.

One horizontal line of boxes per sample, time running down, the leftmost box the
bottom bin. Density: white at ``d_l`` to black at ``d_u`` (paper: 0 and 30 for tubes; hoppers
get percentile bounds, as the paper chose its hopper grey scales for contrast).
Velocity: the bin's mean vertical velocity minus the centre-of-mass velocity,
white at ``+v_l`` to black at ``-v_l`` (paper: v_l = 60 cm/s).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granwaves.fields import Fields
from granwaves.rundir import FIELDS_FILE

DEFAULT_D_LOWER = 0.0
DEFAULT_D_UPPER = 30.0
DEFAULT_V_LIMIT = 60.0


def relative_velocity(fields: Fields) -> np.ndarray:
    """v_i - v_cm per sample (NaN in empty bins); v_cm weights bins by their counts."""
    total = fields.count.sum(axis=1)
    vsum = np.nansum(np.where(fields.count > 0, fields.vy, 0.0) * fields.count, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        v_cm = np.where(total > 0, vsum / total, np.nan)
    return fields.vy - v_cm[:, None]


def _spacetime(ax, image, fields: Fields, cmap, vmin: float, vmax: float, label: str):
    import matplotlib

    cm = matplotlib.colormaps[cmap].copy()
    cm.set_bad("0.5")
    t0, t1 = float(fields.time[0]), float(fields.time[-1])
    im = ax.imshow(
        np.ma.masked_invalid(image),
        cmap=cm,
        vmin=vmin,
        vmax=vmax,
        aspect="auto",
        interpolation="nearest",
        extent=(fields.edges[0], fields.edges[-1], t1, t0),
    )
    ax.set_xlabel("height y (cm): bottom bin on the left")
    ax.set_ylabel("time (s)")
    ax.figure.colorbar(im, ax=ax, label=label, shrink=0.8)


def density_bounds(fields: Fields) -> tuple[float, float]:
    """The grey-scale bounds (d_l, d_u) when none are given.

    Tubes: the paper's 0 and 30 (Fig. ``fig:mdtube``). Hoppers, whose bins differ in
    area and start near the full lattice: as the paper does there ("grayscales chosen
    to show clear contrast ... by controlling d_l and d_u"), the 2nd and 98th
    percentiles of the density, occupied bins only.
    """
    if np.allclose(fields.area, fields.area[0]):
        return DEFAULT_D_LOWER, DEFAULT_D_UPPER
    n = fields.density[fields.count > 0]
    if n.size == 0:
        return DEFAULT_D_LOWER, DEFAULT_D_UPPER
    lo, hi = np.percentile(n, [2.0, 98.0])
    return float(lo), float(max(hi, lo + 1e-9))


def plot_density(
    fields: Fields, path: str | Path, d_lower: float | None = None, d_upper: float | None = None
):
    """``density.png``: n_i = count / bin area, white at d_lower, black at d_upper
    (defaults: :func:`density_bounds`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.0, 6.0), dpi=120)
    draw_density(ax, fields, d_lower, d_upper)
    fig.tight_layout()
    _save(fig, path)


def draw_density(ax, fields: Fields, d_lower: float | None = None, d_upper: float | None = None):
    """The density diagram on the matplotlib axes ``ax`` (bounds: :func:`density_bounds`)."""
    auto_lo, auto_hi = density_bounds(fields)
    d_lower = auto_lo if d_lower is None else d_lower
    d_upper = auto_hi if d_upper is None else d_upper
    _spacetime(ax, fields.density, fields, "gray_r", d_lower, d_upper, "particles per unit area")
    ax.set_title("density")


def plot_velocity(fields: Fields, path: str | Path, v_limit=DEFAULT_V_LIMIT):
    """``velocity.png``: v_i - v_cm, white at +v_limit, black at -v_limit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.0, 6.0), dpi=120)
    draw_velocity(ax, fields, v_limit)
    fig.tight_layout()
    _save(fig, path)


def draw_velocity(ax, fields: Fields, v_limit: float = DEFAULT_V_LIMIT):
    """The v - v_cm diagram on the matplotlib axes ``ax``, white at +v_limit."""
    _spacetime(ax, relative_velocity(fields), fields, "gray", -v_limit, v_limit, "v - v_cm (cm/s)")
    ax.set_title("velocity")


def _save(fig, path: str | Path) -> None:
    import io

    import matplotlib.pyplot as plt

    from granwaves.rundir import atomic_write_bytes

    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def plot_run(directory: str | Path, **bounds) -> list[Path]:
    """Draw ``density.png`` and ``velocity.png`` of a run directory; return their paths."""
    directory = Path(directory)
    fields = Fields.load(directory / FIELDS_FILE)
    d_kw = {k: bounds[k] for k in ("d_lower", "d_upper") if bounds.get(k) is not None}
    v_kw = {k: bounds[k] for k in ("v_limit",) if bounds.get(k) is not None}
    plot_density(fields, directory / "density.png", **d_kw)
    plot_velocity(fields, directory / "velocity.png", **v_kw)
    return [directory / "density.png", directory / "velocity.png"]
