"""``granwaves.analyze``: the analysis of one or several runs as an :class:`Analysis`.

A thin adapter over :func:`granwaves.analysis.report.analyze_runs` (the ``analysis.json``
dict): everything that reads that dict is in this module, so pointing the API at
another analysis result changes only :class:`Analysis`'s properties.

* ``branches``: the density waves (direction, speed, speed_err, n_runs). Runs that
  share one scenario up to ``particles.seed`` are replicas: a branch is the mean of
  their dominant speeds in that direction and its error the standard error of the
  scatter between seeds; a branch seen in one run keeps that run's block error.
* ``flux_density``: the pooled flux-density curve (Fig. ``fig:fdtube``), whose slope
  dj/dn is the kinetic wave speed of eq. ``eq:kvel``.
* ``verdict``: kinetic or dynamic, as the paper tells them apart.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from granwaves.errors import InputError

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
    """:class:`~granwaves.analysis.report.AnalysisOptions` from the keyword options
    (``r``, ``force_window``, ``skip``, ``blocks``, ``bootstrap``, ``degree``,
    ``max_bins_per_sample``: the ``granwaves analyze`` flags); InputError names a bad one."""
    from granwaves.analysis.character import CharacterOptions
    from granwaves.analysis.flux import FluxOptions
    from granwaves.analysis.report import AnalysisOptions
    from granwaves.analysis.waves import WaveOptions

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
    from granwaves.api import Run

    items = run_or_runs
    if isinstance(run_or_runs, (Run, str, os.PathLike)) or not isinstance(items, Sequence):
        items = [run_or_runs]
    dirs = []
    for item in items:
        if isinstance(item, Run):
            dirs.append(item.path)
        elif isinstance(item, (str, os.PathLike)):
            dirs.append(Path(item))
        else:
            raise InputError(f"analyze needs a granwaves.Run or a run directory, got {item!r}")
    if not dirs:
        raise InputError("analyze needs at least one run")
    return dirs


def analyze(run_or_runs: Any, **options: Any) -> Analysis:
    """Wave speeds, flux-density curve and verdict of a run (or several, pooled).

    ``run_or_runs``: a :class:`~granwaves.api.Run`, a run directory, or a list of
    them; several runs pool the flux-density curve as the paper pools N = 150 ... 337.
    ``options``: see :func:`analysis_options`. Writes nothing (see :meth:`Analysis.write`).
    """
    from granwaves.analysis.fieldsio import load_run
    from granwaves.analysis.report import analyze_runs

    opts = analysis_options(**options)
    runs = [load_run(d) for d in _run_dirs(run_or_runs)]
    return Analysis(analyze_runs(runs, opts), runs)


def _replica_key(spec: dict | None, label: str) -> str:
    """Runs with equal scenarios up to the seed are replicas of one experiment."""
    if spec is None:
        return label
    spec = {s: dict(t) for s, t in spec.items()}
    spec.get("particles", {}).pop("seed", None)
    return json.dumps(spec, sort_keys=True, default=str)


class Analysis:
    """The analysis of one or several runs (``analysis.json`` as an object)."""

    def __init__(self, result: dict[str, Any], runs: list) -> None:
        self._result = result
        self._runs = runs

    @property
    def runs(self) -> list[dict[str, Any]]:
        """Per-run results (waves, character, flux slope at the run's mean density, ...)."""
        from granwaves.analysis.report import strip_private

        return strip_private(self._result["runs"])

    @property
    def branches(self) -> list[dict[str, Any]]:
        """The waves: ``direction``, ``speed``, ``speed_err`` (cm/s), ``n_runs``, ``runs``,
        ``verdict`` (kinetic / dynamic / ..., None if the replicas differ).

        One per group of replicas and direction (a run's strongest wave in that
        direction); the dominant wave first. A wave that moves
        more than one bin per sample is listed with ``speed`` None (aliased).
        """
        groups: dict[tuple[str, str], list[tuple[str, dict]]] = {}
        for run, info in zip(self._runs, self._result["runs"], strict=True):
            seen: set[str] = set()
            for wave in (info.get("waves") or {}).get("waves") or []:
                if wave["direction"] in seen:
                    continue  # the strongest wave per direction and run
                seen.add(wave["direction"])
                key = (_replica_key(run.spec, info["label"]), wave["direction"])
                verdict = next(
                    (c["verdict"] for c in info.get("character") or [] if c["direction"] == key[1]),
                    None,
                )
                groups.setdefault(key, []).append((info["label"], {**wave, "verdict": verdict}))
        return [_branch(direction, members) for (_, direction), members in groups.items()]

    @property
    def flux_density(self):
        """The pooled flux-density curve (``n``, ``j``, ``err``, ``fit``, ``slope_at(n)``),
        or None when no bin passed the steady-state filter."""
        return self._result.get("_curve")

    @property
    def verdicts(self) -> dict[str, str | None]:
        """Run label -> "kinetic", "dynamic", ... or None (no wave)."""
        return {r["label"]: r.get("verdict") for r in self._result["runs"]}

    @property
    def verdict(self) -> str | None:
        """The runs' common verdict; None if they differ or found no wave."""
        found = set(self.verdicts.values())
        return found.pop() if len(found) == 1 else None

    def to_dict(self) -> dict[str, Any]:
        """``analysis.json`` as a plain dict (NaN as None)."""
        from granwaves.analysis.report import strip_private
        from granwaves.rundir import _jsonable

        return _jsonable(strip_private({**self._result, "branches": self.branches}))

    def to_json(self) -> str:
        """``analysis.json`` as JSON text."""
        return json.dumps(self.to_dict())

    def write(self, directory: str | os.PathLike, figures: bool = True) -> dict[str, Any]:
        """Write analysis.json, flux_density.csv, wave_speeds.csv/.md and the figures
        into ``directory`` (as ``granwaves analyze -o``); return what analysis.json holds."""
        from granwaves.analysis.report import write_outputs

        return write_outputs(self._result, self._runs, Path(directory), figures=figures)

    def plot_flux_density(self, ax=None):
        """Fig. ``fig:fdtube`` on ``ax``: j per density with errors, the fit and its band."""
        from granwaves.api import _axes

        ax = _axes(ax)
        curve = self.flux_density
        if curve is None or curve.n.size == 0:
            raise InputError("no flux-density curve: no bin passed the steady-state filter")
        ax.errorbar(curve.n, curve.j, yerr=curve.err, fmt="o", ms=3, color="k", capsize=2)
        if curve.fit is not None:
            import numpy as np

            grid = np.linspace(curve.n.min(), curve.n.max(), 200)
            lo, hi = curve.band(grid)
            ax.plot(grid, curve.fit.value(grid), "C3", label=f"fit (degree {curve.fit.degree})")
            ax.fill_between(grid, lo, hi, color="C3", alpha=0.25, lw=0)
            ax.legend(fontsize=8)
        ax.set_xlabel("density n (count / bin area)")
        ax.set_ylabel("flux j = n v (up > 0)")
        ax.set_title("flux-density curve")
        return ax

    def plot_waves(self, ax=None, run: int = 0):
        """Space-time correlation of run ``run``'s density with each wave's ridge."""
        import numpy as np

        from granwaves.analysis.waves import correlation_map, density_fluctuations
        from granwaves.api import _axes

        infos = self._result["runs"]
        if isinstance(run, bool) or not isinstance(run, int) or not -len(infos) <= run < len(infos):
            raise InputError(f"run must be an index in [0, {len(infos)}), got {run!r}")
        info = infos[run]
        res, fields = info.get("_wave_result"), info["_fields"]
        if res is None:
            raise InputError(f"{info['label']}: {info.get('wave_status')}")
        ax = _axes(ax)
        x, _ = density_fluctuations(fields)
        max_lag = int(min(128, fields.nt // 2))
        cmap = correlation_map(x, fields.periodic, max_lag, 4)
        lag_t = np.arange(max_lag + 1) * fields.dt
        shifts = cmap.shifts * fields.dy
        ax.pcolormesh(shifts, lag_t, cmap.rho, cmap="RdBu_r", vmin=-1, vmax=1, shading="auto")
        for i, w in enumerate(res.waves):
            c = w["speed"]
            if c is None:
                c = (w["xcorr"] or w["fourier"])["full_record_speed"]
            s = c * lag_t
            if fields.periodic:
                s = np.mod(s, fields.length)
                s = np.where(np.abs(np.diff(s, prepend=s[0])) > 0.5 * fields.length, np.nan, s)
            ax.plot(s, lag_t, "k--" if i == 0 else "k:", lw=1.2, label=f"{c:.3g} cm/s")
        ax.set_xlim(shifts.min(), shifts.max())
        ax.set_xlabel("shift s (cm)")
        ax.set_ylabel("lag (s)")
        ax.set_title("space-time correlation of the density")
        if res.waves:
            ax.legend(fontsize=8, loc="upper right")
        return ax

    def __repr__(self) -> str:
        speeds = ", ".join(
            f"{b['direction']} {b['speed']:+.3g}" if b["speed"] is not None else b["direction"]
            for b in self.branches
        )
        return f"Analysis({len(self._runs)} run(s), verdict={self.verdict!r}, branches=[{speeds}])"


def _branch(direction: str, members: list[tuple[str, dict]]) -> dict[str, Any]:
    """One branch from the same-direction waves of replica runs (label, wave dict)."""
    speeds = [w["speed"] for _, w in members if w["speed"] is not None]
    labels = [label for label, _ in members]
    n_runs = len(speeds) or len(members)  # the runs whose speeds make the branch
    out: dict[str, Any] = {"direction": direction, "n_runs": n_runs, "runs": labels}
    if len(speeds) >= 2:
        mean = sum(speeds) / len(speeds)
        var = sum((s - mean) ** 2 for s in speeds) / (len(speeds) - 1)
        out.update(speed=mean, speed_err=math.sqrt(var / len(speeds)), error="between runs")
    elif len(speeds) == 1:
        wave = next(w for _, w in members if w["speed"] is not None)
        out.update(speed=speeds[0], speed_err=wave["stderr"], error="time blocks")
    else:
        out.update(speed=None, speed_err=None, error="aliased")
    verdicts = {w["verdict"] for _, w in members}
    out["verdict"] = verdicts.pop() if len(verdicts) == 1 else None  # replicas that agree
    if len(members) == 1:
        out.update(method=members[0][1]["method"], methods_agree=members[0][1]["agree"])
    return out
