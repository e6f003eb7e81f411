"""The space-time diagrams of Fig. ``fig:mdtube`` on matplotlib axes (notebooks, the API).

:mod:`granwaves.plot` writes the run directory's ``density.png`` / ``velocity.png``
without matplotlib (cheap after every run); these draw the same images on an axes
you give, with the same bounds (:func:`granwaves.plot.density_bounds`) and the same
v - v_cm (:func:`granwaves.plot.relative_velocity`). Empty bins (NaN) are drawn in
:data:`granwaves.plot.MISSING_RGB`, as in the PNGs: grey would read as v = v_cm.
"""

from __future__ import annotations

import numpy as np

from granwaves.fields import Fields
from granwaves.plot import (
    DEFAULT_V_LIMIT,
    MISSING_RGB,
    density_bounds,
    density_unit,
    relative_velocity,
)


def draw_density(ax, fields: Fields, d_lower: float | None = None, d_upper: float | None = None):
    """The density diagram n_i = count / area on ``ax``, white at d_lower, black at d_upper."""
    auto_lo, auto_hi = density_bounds(fields)
    d_lower = auto_lo if d_lower is None else d_lower
    d_upper = auto_hi if d_upper is None else d_upper
    _spacetime(ax, fields.density, fields, "gray_r", d_lower, d_upper, density_unit(fields))
    ax.set_title("density")


def draw_velocity(ax, fields: Fields, v_limit: float = DEFAULT_V_LIMIT):
    """The v - v_cm diagram on ``ax``, white at +v_limit, black at -v_limit."""
    _spacetime(ax, relative_velocity(fields), fields, "gray", -v_limit, v_limit, "v - v_cm (cm/s)")
    ax.set_title("velocity")


def new_axes(ax=None):
    """``ax``, or the axes of a new figure (4 x 6 inches)."""
    if ax is not None:
        return ax
    # lazy: matplotlib.pyplot +372 ms at import (bench_imports.py)
    import matplotlib.pyplot as plt  # only when a figure is drawn: pyplot takes 0.4 s

    return plt.figure(figsize=(4.0, 6.0)).add_subplot()


def missing_colour() -> tuple[float, float, float]:
    """:data:`granwaves.plot.MISSING_RGB` as matplotlib's 0..1 RGB."""
    return tuple(c / 255 for c in MISSING_RGB)


def _spacetime(ax, image, fields: Fields, cmap, vmin: float, vmax: float, label: str):
    # lazy: matplotlib +97 ms at import (bench_imports.py)
    import matplotlib

    cm = matplotlib.colormaps[cmap].with_extremes(bad=missing_colour())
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
