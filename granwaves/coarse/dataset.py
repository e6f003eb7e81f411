"""The binned and the coarse-grained fields as one xarray Dataset, and ``fields.nc``.

Dimensions ``time`` (s) x ``y`` (cm, the CG grid) for the coarse-grained fields
(:data:`granwaves.coarse.frame.CG_FIELDS`) and ``time`` x ``y_bin`` (the bin centres)
for the binned fields of ``fields.npz`` (``count``, ``vy``, ``number_density``,
``wall_fy``, ``mass``; docs/design.md). When the bins were sampled at other times than
the dump's frames, the binned fields keep their own ``time_bin``. Every variable has
``units`` and ``long_name`` attributes; the Dataset's attributes name the kernel, its
width and the grid. Written as netCDF-4 through h5netcdf (``fields.nc``, atomically).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from granwaves.coarse.frame import CG_FIELDS
from granwaves.rundir import CG_FIELDS_FILE

if TYPE_CHECKING:
    import xarray as xr

    from granwaves.coarse.dump import CGFields
    from granwaves.fields import Fields

#: the file beside fields.npz
NETCDF_FILE = CG_FIELDS_FILE
#: binned field -> (units, description)
BINNED_FIELDS: dict[str, tuple[str, str]] = {
    "count": ("1", "discs per bin"),
    "vy": ("cm/s", "mean vertical velocity per bin (NaN where empty)"),
    "number_density": ("1/cm^2", "count / bin area (the paper's n)"),
    "wall_fy": ("dyn", "summed y wall force on the bin's discs"),
    "mass": ("g", "summed mass of the bin's discs"),
}


def fields_dataset(binned: Fields | None = None, cg: CGFields | None = None) -> xr.Dataset:
    """One Dataset of the binned fields and/or the coarse-grained fields."""
    # lazy: xarray +332 ms at import (bench_imports.py)
    import xarray as xr

    ds = xr.Dataset()
    if cg is not None:
        # one constructor call: assigning 22 variables one by one aligns them 22 times
        ds = xr.Dataset(
            {
                "width": ("y", cg.width, {"units": "cm", "long_name": "cross-section width W(y)"}),
                **{
                    name: (("time", "y"), cg.values[name], {"units": units, "long_name": text})
                    for name, (units, text) in CG_FIELDS.items()
                },
            },
            coords={
                "time": ("time", cg.time, {"units": "s", "long_name": "time"}),
                "y": ("y", cg.y, {"units": "cm", "long_name": "axial position (flow axis, up)"}),
                "step": ("time", cg.step, {"units": "1", "long_name": "time step"}),
            },
        )
        ds.attrs.update(
            cg_kernel=cg.kernel.name,
            cg_width_cm=cg.kernel.width,
            cg_cutoff_cm=cg.kernel.cutoff,
            cg_spacing_cm=cg.grid.spacing,
            cg_periodic=int(cg.grid.periodic),
            cg_contact_stress=int(cg.has_contact_stress),
            cg_source=cg.source,
            cg_reference="Weinhart et al., Granular Matter 14, 289 (2012); 1-D, cross-section",
        )
    if binned is not None:
        ds = _with_binned(ds, binned, cg)
    ds.attrs["conventions"] = "granwaves issue 26: stresses positive in compression, 2-d"
    return ds


def _with_binned(ds: xr.Dataset, f: Fields, cg: CGFields | None) -> xr.Dataset:
    same_time = cg is not None and cg.time.shape == f.time.shape and np.allclose(cg.time, f.time)
    tdim = "time" if same_time or cg is None else "time_bin"
    if tdim not in ds.coords:
        ds = ds.assign_coords({tdim: (tdim, f.time, {"units": "s", "long_name": "bin time"})})
    ds = ds.assign_coords(
        y_bin=("y_bin", f.centers, {"units": "cm", "long_name": "bin centre"}),
        y_bin_edge=("y_bin_edge", f.edges, {"units": "cm", "long_name": "bin edge"}),
    )
    values = {"count": f.count, "vy": f.vy, "number_density": f.density}
    if f.wall_fy is not None:
        values["wall_fy"] = f.wall_fy
    if f.mass is not None:
        values["mass"] = f.mass
    binned = {"bin_area": ("y_bin", f.area, {"units": "cm^2", "long_name": "bin area"})}
    for name, value in values.items():
        units, text = BINNED_FIELDS[name]
        binned[f"bin_{name}"] = ((tdim, "y_bin"), value, {"units": units, "long_name": text})
    ds = ds.assign(binned)  # one update (one alignment) for all of them
    ds.attrs.update(bin_periodic=int(f.periodic), bin_length_cm=float(f.length))
    if f.gravity is not None:
        ds.attrs["gravity_cm_s2"] = float(f.gravity)
    return ds


def write_netcdf(ds: xr.Dataset, path: str | Path) -> Path:
    """``ds`` as netCDF-4 (h5netcdf, lossless zlib level 4: 30 % smaller, +20 % write
    time) at ``path``, written to a temporary file first."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    encoding = {name: {"zlib": True, "complevel": 4} for name in ds.data_vars}
    try:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
