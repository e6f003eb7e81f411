"""``granwaves.analyze``: the analysis of one or several runs of a point.

The result is the analysis' own typed :class:`granwaves.analysis.result.Analysis`
(re-exported as ``granwaves.Analysis``): ``branches`` (wave branches followed across
the runs: direction, speed, between-run ``speed_err``, ``n_runs``, verdict; a branch
reads like a dict too, ``b["speed"]``), ``flux_density`` (per-run curves, the pooled
one where they agree: Fig. ``fig:fdtube``, whose slope dj/dn is the kinetic speed of
eq. ``eq:kvel``), ``verdict``, ``to_json()``, ``write(dir)`` and plots on given axes.
This module only checks the options and the runs given.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from granwaves.analysis.character import CharacterOptions
from granwaves.analysis.flux import FluxOptions
from granwaves.analysis.options import AnalysisOptions
from granwaves.analysis.pipeline import analyze_point
from granwaves.analysis.wavecore import WaveOptions
from granwaves.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from granwaves.analysis.result import Analysis

#: option -> (default, check, what it must be); the names are those of ``granwaves analyze``
OPTIONS: dict[str, tuple[Any, Any, str]] = {
    "r": (1.0, lambda v: v > 0, "positive (inf keeps every bin)"),
    "force_window": (None, lambda v: v is None or (int(v) == v and v >= 1), "None or >= 1"),
    "skip": (0.1, lambda v: 0 <= v < 1, "in [0, 1)"),
    "blocks": (8, lambda v: int(v) == v and v >= 4, "an integer >= 4"),
    "bootstrap": (400, lambda v: int(v) == v and v >= 20, "an integer >= 20"),
    "degree": (None, lambda v: v is None or (int(v) == v and 1 <= v <= 6), "None or 1 ... 6"),
    "max_bins_per_sample": (1.0, lambda v: v > 0, "positive"),
}


def analysis_options(**options: Any):
    """:class:`~granwaves.analysis.options.AnalysisOptions` from the keyword options
    (``r``, ``force_window``, ``skip``, ``blocks``, ``bootstrap``, ``degree``,
    ``max_bins_per_sample``: the ``granwaves analyze`` flags); InputError names a bad one."""

    unknown = set(options) - set(OPTIONS)
    if unknown:
        raise InputError(
            f"unknown analysis option {', '.join(sorted(unknown))}; known: {', '.join(OPTIONS)}"
        )
    o = {k: options.get(k, default) for k, (default, _, _) in OPTIONS.items()}
    for key, (_, check, must) in OPTIONS.items():
        value = o[key]
        ok = value is None or (isinstance(value, (int, float)) and not isinstance(value, bool))
        try:
            ok = ok and bool(check(value))
        except (TypeError, ValueError, OverflowError):
            ok = False
        if not ok:
            raise InputError(f"analysis option {key} must be {must}, got {value!r}")
    return AnalysisOptions(
        skip=float(o["skip"]),
        waves=WaveOptions(n_blocks=int(o["blocks"]), max_bins_per_sample=o["max_bins_per_sample"]),
        flux=FluxOptions(
            r=float(o["r"]),
            n_boot=int(o["bootstrap"]),
            degree=None if o["degree"] is None else int(o["degree"]),
            force_window=None if o["force_window"] is None else int(o["force_window"]),
        ),
        character=CharacterOptions(n_blocks=int(o["blocks"])),
    )


def _run_dirs(run_or_runs: Any) -> list[Path]:
    """The run directories given: a :class:`~granwaves.api.Run` is a path-like run
    directory (``os.fspath(run)``), like a ``str`` or ``Path``."""
    items = run_or_runs
    if isinstance(run_or_runs, (str, os.PathLike)) or not isinstance(items, Sequence):
        items = [run_or_runs]
    dirs = []
    for item in items:
        if isinstance(item, (str, os.PathLike)):
            dirs.append(Path(item))
        else:
            raise InputError(f"analyze needs a granwaves.Run or a run directory, got {item!r}")
    if not dirs:
        raise InputError("analyze needs at least one run")
    return dirs


def analyze(run_or_runs: Any, *, accept_modified: bool = False, **options: Any) -> Analysis:
    """Wave branches, flux-density curves and verdicts of a run, or of several runs of
    one point (seeds, replicas: the branches are followed across them and their errors
    are the scatter between runs), as :class:`granwaves.analysis.result.Analysis`.

    ``run_or_runs``: a :class:`~granwaves.api.Run`, a run directory, or a list of them
    (failed runs count as invalid). ``options``: see :func:`analysis_options`. Writes
    nothing (see :meth:`~granwaves.analysis.result.Analysis.write`). ``granwaves analyze``
    is this call followed by ``write``.

    A run listed twice, linked or copied counts once (``analysis.notices`` says so);
    files that differ from the hashes their manifest recorded are refused (InputError
    naming each) unless ``accept_modified``, and the result then records it.
    """

    opts = analysis_options(**options)
    return analyze_point(_run_dirs(run_or_runs), opts, accept_modified)
