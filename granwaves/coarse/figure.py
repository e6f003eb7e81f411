"""``fields_cg.png``: space-time pictures of the coarse-grained density, velocity and
pressure (time running up, the axial coordinate across), like the paper's Fig.
``fig:mdtube`` but from the kernel fields (matplotlib, Agg)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from granwaves.rundir import CG_PICTURE_FILE, atomic_write_bytes

if TYPE_CHECKING:
    import xarray as xr

#: the picture beside fields.nc
CG_PICTURE = CG_PICTURE_FILE
#: (field, colour map, title) of each panel
PANELS = (
    ("number_density", "Greys", "n (1/cm$^2$)"),
    ("velocity_y", "RdBu_r", "$V_y$ (cm/s)"),
    ("pressure", "viridis", "P (dyn/cm)"),
)


def cg_figure(ds: xr.Dataset, path: str | Path, title: str = "") -> Path:
    """Draw the three space-time panels of ``ds`` (a :func:`fields_dataset`) to ``path``."""
    # lazy: matplotlib +83 ms at import (bench_imports.py)
    import matplotlib

    matplotlib.use("Agg")
    # lazy: matplotlib.pyplot +374 ms at import (bench_imports.py)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(11, 5.2), sharey=True, constrained_layout=True)
    t, y = ds["time"].values, ds["y"].values
    for ax, (name, cmap, label) in zip(axes, PANELS, strict=True):
        z = ds[name].values
        kinetic_only = name == "pressure" and not int(ds.attrs.get("cg_contact_stress", 0))
        if kinetic_only:  # no pair virial in the dump: the kinetic pressure alone
            z = 0.5 * (ds["kinetic_stress_xx"].values + ds["kinetic_stress_yy"].values)
        finite = z[np.isfinite(z)]
        lo, hi = np.percentile(finite, [1, 99]) if finite.size else (0.0, 1.0)
        if name == "velocity_y":
            hi = float(np.percentile(np.abs(finite), 98)) if finite.size else 1.0
            lo = -hi
        mesh = ax.pcolormesh(y, t, z, cmap=cmap, vmin=lo, vmax=hi, shading="nearest")
        fig.colorbar(mesh, ax=ax, label=label, orientation="horizontal", pad=0.02)
        ax.set_xlabel("y (cm)")
        if kinetic_only:
            ax.set_title("kinetic part only: no pair virial in the dump", fontsize=9)
    axes[0].set_ylabel("t (s)")
    kernel = f"{ds.attrs.get('cg_kernel', '')} w = {ds.attrs.get('cg_width_cm', 0):.3g} cm"
    fig.suptitle(f"{title}  coarse-grained fields ({kernel})".strip())
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return atomic_write_bytes(Path(path), buf.getvalue())
