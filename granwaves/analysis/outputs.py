"""The files of an analysis: ``analysis.json``, ``flux_density.csv``, ``branches.csv``/``.md``,
``wave_speeds.csv``/``.md`` and the figures (``granwaves analyze -o OUT``, ``Analysis.write``)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

from granwaves.analysis import tables
from granwaves.analysis.figures import plot_flux_density, plot_waves
from granwaves.analysis.tracking_plot import plot_tracks
from granwaves.rundir import atomic_write_json, atomic_write_text

if TYPE_CHECKING:
    from granwaves.analysis.result import Analysis


def write_outputs(analysis: Analysis, out: Path, figures: bool = True) -> dict:
    """Write analysis.json, flux_density.csv, branches.csv/.md, wave_speeds.csv/.md (and
    figures) to ``out``; return the JSON written as analysis.json."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    drawn: list[str] = []
    t0 = time.perf_counter()
    if figures:
        p = plot_flux_density(analysis, out / "flux_density.png")
        drawn += [str(p)] if p else []
        for r in analysis.runs:
            name = "waves.png" if len(analysis.runs) == 1 else f"waves_{r.label}.png"
            p = plot_waves(r, out / name)
            drawn += [str(p)] if p else []
        drawn += _draw_tracks(analysis, out)
    for r in analysis.runs:  # the run's own space-time diagrams (granwaves.plot), when present
        own = (Path(r.path) / "density.png", Path(r.path) / "velocity.png")
        drawn += [str(p) for p in own if p.exists()]
    analysis.timing["figures_s"] = time.perf_counter() - t0
    analysis.figures = drawn
    options_id = (analysis.provenance.get("analysis_options") or {}).get("id")
    rows = [{**r, "analysis_options": options_id} for r in tables.run_rows(analysis)]
    branch_rows = [{**r, "analysis_options": options_id} for r in tables.branch_rows(analysis)]
    made_by = f"\n\nAnalysis options: `{options_id}` (analysis.json, `analysis_options`).\n"
    files = {
        "flux_density.csv": tables.flux_csv(analysis.flux_density.pooled, options_id),
        "branches.csv": tables.to_csv(branch_rows),
        "branches.md": tables.branch_markdown(analysis).rstrip("\n") + made_by,
        "wave_speeds.csv": tables.to_csv(rows),
        "wave_speeds.md": tables.run_markdown(rows).rstrip("\n") + made_by,
    }
    for name, text in files.items():
        atomic_write_text(out / name, text)
    analysis.outputs = [str(out / f) for f in ("analysis.json", *files)]
    data = analysis.to_json()
    atomic_write_json(out / "analysis.json", data)  # last: its presence means done
    return data


def _draw_tracks(analysis: Analysis, out: Path) -> list[str]:
    """``tracks.png`` (``tracks_<run>.png``): each run's tracks over its density picture."""
    drawn = []
    for r in analysis.runs:
        if r.tracking is None:
            continue
        name = "tracks.png" if len(analysis.runs) == 1 else f"tracks_{r.label}.png"
        drawn.append(str(plot_tracks(r.fields, r.tracking, out / name, title=r.label)))
    return drawn
