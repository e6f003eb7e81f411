"""Kernel coarse-graining of a run's dump along the flow axis (issue 26, items 1-2).

:func:`coarse_grain_run` turns ``dump.lammpstrj`` into continuum fields (density,
momentum, kinetic and contact stress, granular temperature, wall stresses;
:mod:`granwaves.coarse.frame`) on an axial grid and returns them with the binned
fields as one xarray Dataset (:mod:`granwaves.coarse.dataset`), optionally written
as ``fields.nc`` with the picture ``fields_cg.png``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from granwaves.coarse.dump import CGOptions, coarse_grain_dump
from granwaves.errors import InputError
from granwaves.model import ScenarioModel
from granwaves.rundir import DUMP_FILE

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["CGOptions", "coarse_grain_run"]


def coarse_grain_run(
    directory, options: CGOptions | None = None, write: bool = False, figure: bool = False
) -> xr.Dataset:
    """The run's binned and coarse-grained fields as a Dataset (``write``: also
    ``fields.nc`` in the run directory; ``figure``: also ``fields_cg.png``)."""
    # lazy: granwaves.analysis.fieldsio +8.1 ms, granwaves.coarse.dataset +1.3 ms,
    #   granwaves.coarse.figure +1.1 ms at import (bench_imports.py)
    from granwaves.analysis.fieldsio import Run
    from granwaves.coarse.dataset import NETCDF_FILE, fields_dataset, write_netcdf
    from granwaves.coarse.figure import CG_PICTURE, cg_figure

    run = directory if isinstance(directory, Run) else Run(directory)
    path = Path(run.path)
    if run.spec is None:
        raise InputError(f"{path}: no spec.toml, so no geometry to coarse-grain on")
    if not (path / DUMP_FILE).is_file():
        raise InputError(f"{path}: no {DUMP_FILE} to coarse-grain (run.dump = false?)")
    scenario = ScenarioModel.from_spec(run.spec)
    cg = coarse_grain_dump(path / DUMP_FILE, scenario, options)
    ds = fields_dataset(run.fields, cg)
    if write:
        write_netcdf(ds, path / NETCDF_FILE)
    if figure:
        cg_figure(ds, path / CG_PICTURE, path.name)
    return ds
