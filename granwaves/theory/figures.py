"""Pictures of the theory: omega(k) (eq. ``eq:wk``, eq. ``eq:omega``) and Fig. ``fig:dvsk``.

Matplotlib is imported inside the functions with the Agg backend, so importing
this module is cheap and needs no display.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granwaves.theory.dispersion import BRANCHES


def _pyplot():
    # lazy: matplotlib +134 ms at import (bench_imports.py)
    import matplotlib

    matplotlib.use("Agg")
    # lazy: matplotlib.pyplot +495 ms at import (bench_imports.py)
    import matplotlib.pyplot as plt

    return plt


def plot_dispersion(
    k: np.ndarray,
    omega: np.ndarray,
    path: str | Path,
    title: str,
    names: tuple[str, str] = BRANCHES,
) -> Path:
    """Phase speed Re omega / k and growth rate Im omega of both branches against k."""
    plt = _pyplot()
    fig, (ax_c, ax_g) = plt.subplots(2, 1, sharex=True, figsize=(6.0, 5.5))
    for j, (name, style) in enumerate(zip(names, ("-", "--"), strict=True)):
        ax_c.plot(k, omega[:, j].real / k, style, label=f"{name} branch")
        ax_g.plot(k, omega[:, j].imag, style, label=f"{name} branch")
    ax_g.axhline(0.0, color="0.6", lw=0.8)
    ax_c.set_ylabel(r"phase speed Re $\omega$ / k")
    ax_g.set_ylabel(r"growth rate Im $\omega$")
    ax_g.set_xlabel("k")
    ax_c.legend(frameon=False)
    ax_c.set_title(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_space_time(
    x: np.ndarray, t: np.ndarray, rho: np.ndarray, path: str | Path, title: str
) -> Path:
    """Space-time picture like Fig. ``fig:dvsk``: x across, time running down, grey = rho.

    Darker is denser; the grey scale spans the 1st-99th percentile of rho - 1.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 6.0))
    lo, hi = np.percentile(rho, [1.0, 99.0])
    if hi <= lo:
        lo, hi = lo - 1e-12, hi + 1e-12
    dx = x[1] - x[0]
    ax.imshow(
        rho,
        cmap="gray_r",
        vmin=lo,
        vmax=hi,
        aspect="auto",
        origin="upper",
        extent=(x[0], x[-1] + dx, t[-1], t[0]),
        interpolation="nearest",
    )
    ax.set_xlabel("x")
    ax.set_ylabel("t (down)")
    ax.set_title(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
