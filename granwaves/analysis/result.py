"""The typed result of an analysis: runs, wave branches, flux-density curves, regimes.

:class:`Analysis` is what :func:`granwaves.analysis.pipeline.analyze_runs` returns and
what ``analysis.json`` is written from (:meth:`Analysis.to_json`, the only place its
keys are spelled). Live objects (fields, curves, wave results) are plain attributes
used by the figures and tables; ``to_json`` writes only numbers and text.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from granwaves.analysis import tables
from granwaves.analysis.branches import Branch
from granwaves.analysis.figures import plot_flux_density, plot_waves
from granwaves.analysis.flux import FluxDensityCurve
from granwaves.analysis.kinetic import Comparison, compare
from granwaves.analysis.tracking_plot import plot_tracks
from granwaves.analysis.validity import Validity
from granwaves.analysis.wave_methods import method_columns
from granwaves.analysis.waves import WaveResult
from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.rundir import atomic_write_json, atomic_write_text, jsonable
from granwaves.stats import BlockEstimate, RunMean

#: format version of analysis.json
SCHEMA = 2
PAPER = 'J. Lee, "Density waves in the flows of granular media"'


@dataclass
class WaveTest:
    """One wave of one run, with the kinetic / dynamic / advected test of :mod:`.kinetic`."""

    direction: str
    speed: float
    speed_err: float | None
    method: str
    strength: float
    weak: bool  # a weak single-method candidate (no block error)
    # column method (.wave_methods) -> its (speed, error) of this wave: "fourier", ...
    method_speeds: dict[str, tuple[float | None, float | None]]
    methods_agree: bool | None
    vs_flow: Comparison
    vs_tangent: Comparison
    vs_chord: Comparison
    dilute_density: float | None
    dense_density: float | None
    growth_rate: float | None
    growth_rate_err: float | None
    correlation: float | None  # supporting evidence
    correlation_err: float | None
    verdict: str
    reasons: list[str] = field(default_factory=list)
    character: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict:
        return {
            "direction": self.direction,
            "speed": self.speed,
            "speed_err": self.speed_err,
            "method": self.method,
            "strength": self.strength,
            "weak": self.weak,
            **method_columns(self.method_speeds),
            "methods_agree": self.methods_agree,
            "mean_flow": self.vs_flow.to_json(),
            "tangent": self.vs_tangent.to_json(),
            "chord": self.vs_chord.to_json(),
            "dilute_density": self.dilute_density,
            "dense_density": self.dense_density,
            "growth_rate": self.growth_rate,
            "growth_rate_err": self.growth_rate_err,
            "correlation": self.correlation,
            "correlation_err": self.correlation_err,
            "verdict": self.verdict,
            "reasons": self.reasons,
            "character": self.character,
        }


@dataclass
class RunAnalysis:
    """One run (after the transient): validity, regime, mean flow, waves and their tests."""

    label: str
    path: str
    fields_origin: str
    engine: str | None
    N: float
    skip: float
    fields: Fields
    validity: Validity
    mean_flow: BlockEstimate  # centre-of-mass velocity (cm/s)
    tau_density: float | None  # samples: lifetime of the density pattern
    regime: dict[str, Any]
    stagnant_zones: dict[str, Any] | None
    density_contrast: float
    wave_status: str  # "ok", "no significant wave", "aliased" or NOT_ENOUGH_DATA
    wave_status_reason: str  # the status with its detail (no file name)
    waves: WaveResult | None
    tests: list[WaveTest]
    curve: FluxDensityCurve | None  # the run's own flux-density curve
    flux_slope: float | None = None
    flux_slope_err: float | None = None
    flux_slope_pooled: float | None = None
    flux_slope_pooled_err: float | None = None
    slopes_by_degree: dict[int, list[float]] = field(default_factory=dict)
    tracking: Any = None  # analysis.tracking.Tracking: dense/dilute regions followed
    dispersion: list = field(default_factory=list)  # physical_waves.Pattern: omega(k) lines
    # analysis.components.Component per direction (periodic runs): the tracking the
    # physical waves take their speeds from
    components: dict = field(default_factory=dict)

    @property
    def valid(self) -> bool:
        return self.validity.valid

    @property
    def mean_density(self) -> float:
        return self.fields.mean_density()

    @property
    def record_s(self) -> float:
        return self.fields.nt * self.fields.dt

    @property
    def dominant(self) -> WaveTest | None:
        strong = [t for t in self.tests if not t.weak]
        return strong[0] if strong else None

    def speed_vs_slope(self) -> Comparison:
        d = self.dominant
        return compare(
            d.speed if d else None, d.speed_err if d else None, self.flux_slope, self.flux_slope_err
        )

    def to_json(self) -> dict:
        d = self.dominant
        vs = self.speed_vs_slope()
        out = {
            "run": self.path,
            "label": self.label,
            "fields_origin": self.fields_origin,
            "engine": self.engine,
            "N": self.N,
            "skip_fraction": self.skip,
            "n_samples": self.fields.nt,
            "record_s": self.record_s,
            "mean_density": self.mean_density,
            "mean_vy": self.mean_flow.mean,
            "mean_vy_err": self.mean_flow.err,
            "mean_flow": self.mean_flow.to_json(),
            "tau_density_samples": self.tau_density,
            "steady_state_filter_data": self.fields.has_forces,
            **self.validity.to_json(),
            "regime": self.regime,
            "stagnant_zones": self.stagnant_zones,
            "density_contrast": self.density_contrast,
            "wave_status": self.wave_status,
            "wave_status_reason": self.wave_status_reason,
            "wave_speed": d.speed if d else None,
            "wave_speed_err": d.speed_err if d else None,
            "wave_method": d.method if d else None,
            "wave_direction": d.direction if d else None,
            "methods_agree": d.methods_agree if d else None,
            "verdict": d.verdict if d else None,
            "correlation": d.correlation if d else None,
            "correlation_err": d.correlation_err if d else None,
            "contrast_growth_rate": d.growth_rate if d else None,
            "contrast_growth_rate_err": d.growth_rate_err if d else None,
            "flux_slope": self.flux_slope,
            "flux_slope_err": self.flux_slope_err,
            "flux_slope_by_degree": self.slopes_by_degree,
            "speed_vs_slope": {**vs.to_json(), "combined_err": vs.difference_err},
            "wave_tests": [t.to_json() for t in self.tests],
            "waves": self.waves.as_dict() if self.waves is not None else None,
            "tracking": self.tracking.to_json() if self.tracking is not None else None,
            "dispersion": [p.to_json() for p in self.dispersion],
            "component_tracking": {
                d: {"power_share": c.power_share, **c.tracking.to_json(max_tracks=10)}
                for d, c in self.components.items()
            },
        }
        if self.flux_slope_pooled is not None:
            out["flux_slope_pooled"] = self.flux_slope_pooled
            out["flux_slope_pooled_err"] = self.flux_slope_pooled_err
        return out


def _curve_json(curve: FluxDensityCurve | None, opts) -> dict[str, Any]:
    if curve is None:
        return {"status": "not enough data"}
    fit = curve.fit
    return {
        "status": "ok" if fit is not None else "no fit",
        "r": opts.r,
        "filter_applied": curve.filter_applied,
        "kept_fraction": curve.kept_fraction,
        "block_length_samples": curve.block_length,
        "n_bootstrap": opts.n_boot,
        "groups": int(curve.n.size),
        "fit": None
        if fit is None
        else {
            "kind": "weighted polynomial",
            "degree": fit.degree,
            "chosen_by": "fixed" if opts.degree else "AICc",
            "centre": fit.centre,
            "coefficients": fit.coef.tolist(),
            "chi2_dof": fit.chi2_dof,
            "error_scale": fit.scale,
        },
    }


@dataclass
class FluxDensity:
    """The pooled flux-density curve, each run's own, and whether they are one curve."""

    pooled: FluxDensityCurve | None
    own: list[FluxDensityCurve | None]
    labels: list[str]
    options: Any  # FluxOptions
    notes: list[str] = field(default_factory=list)
    pooling: dict[str, Any] | None = None  # chi2 of the runs against the pooled curve
    r_sensitivity: list[dict] = field(default_factory=list)
    force_window_samples: list[int] = field(default_factory=list)

    @property
    def one_curve(self) -> bool | None:
        """True when the runs' curves agree with the pooled one (chi2/dof < CONSISTENT)."""
        if self.pooling is None or self.pooling.get("chi2_dof") is None:
            return None
        return bool(self.pooling["chi2_dof"] < CONSISTENT_CHI2_DOF)

    def to_json(self) -> dict:
        out = _curve_json(self.pooled, self.options)
        out["notes"] = self.notes + (self.pooled.notes if self.pooled is not None else [])
        out["per_run"] = [
            {"label": label, **_curve_json(c, self.options)}
            for label, c in zip(self.labels, self.own, strict=True)
        ]
        out["r_sensitivity"] = self.r_sensitivity
        out["force_window_samples"] = self.force_window_samples
        if self.pooling is not None:
            out["pooling"] = self.pooling
            out["one_curve"] = self.one_curve
        return out


#: the runs share one j(n) when chi2/dof of their groups against the pooled curve is below
#: this (3: the 99.9 % point of chi2/dof for ~20 groups is about 2.4)
CONSISTENT_CHI2_DOF = 3.0


@dataclass
class Analysis:
    """Everything measured on the runs of one point (or several pooled points)."""

    runs: list[RunAnalysis]
    branches: list[Branch]
    flux_density: FluxDensity
    mean_flow: RunMean  # centre-of-mass velocity over the valid runs, between-run error
    regime_fractions: dict[str, float]
    timing: dict[str, float] = field(default_factory=dict)
    figures: list[str] = field(default_factory=list)
    outputs: list[str] = field(default_factory=list)
    #: options, run identity and file integrity behind the numbers (issue 24)
    provenance: dict[str, Any] = field(default_factory=dict)
    notices: list[str] = field(default_factory=list)
    waves: list = field(default_factory=list)  # physical_waves.PhysicalWave: one per wave
    # physical_waves.PhysicalWave: omega(k) patterns without tracked regions (not waves)
    spectral_patterns: list = field(default_factory=list)
    equilibrium: Any = None  # equilibrium.Equilibrium: the J(n) the fronts are tested on

    @property
    def valid_runs(self) -> list[RunAnalysis]:
        return [r for r in self.runs if r.valid]

    @property
    def n_invalid(self) -> int:
        return len(self.runs) - len(self.valid_runs)

    @property
    def leading_branch(self) -> Branch | None:
        """The branch found in most runs (ties: the stronger), not a weak one."""
        strong = [b for b in self.branches if not b.weak_only]
        return strong[0] if strong else None

    @property
    def verdict(self) -> str | None:
        """The leading branch's verdict (kinetic / dynamic / advected / undetermined)."""
        b = self.leading_branch
        return b.verdict if b is not None else None

    def branch(self, direction: str, verdict: str | None = None) -> Branch | None:
        """The leading branch moving ``direction`` (and with ``verdict``, if given)."""
        for b in self.branches:
            if b.direction == direction and not b.weak_only and verdict in (None, b.verdict):
                return b
        return None

    def growth_rates(self) -> RunMean:
        """The leading branch's contrast growth rate over its runs (1/s)."""
        b = self.leading_branch
        return b.growth if b is not None else RunMean(None, None, 0, (), (), None, False)

    def plot_flux_density(self, ax=None):
        """Per-run flux-density curves with bands and the pooled fit (matplotlib axes)."""
        return plot_flux_density(self, ax=ax)

    def plot_waves(self, ax=None, run: int = 0):
        """Space-time correlation of one run's density with its waves' ridges."""
        if isinstance(run, bool) or not isinstance(run, int) or not 0 <= run < len(self.runs):
            raise InputError(f"run must be an index in [0, {len(self.runs)}), got {run!r}")
        return plot_waves(self.runs[run], ax=ax)

    def write(self, out, figures: bool = True) -> dict:
        """Write ``analysis.json``, the tables (and figures) to folder ``out``, as
        ``granwaves analyze -o OUT`` does; return the JSON written."""
        return write_outputs(self, Path(out), figures)

    def summary(self) -> dict[str, Any]:
        """Flat scalars of a single-run analysis (the sweep table's columns)."""
        return tables.summary(self)

    def to_json(self) -> dict:
        out: dict[str, Any] = {
            "schema": SCHEMA,
            "paper": PAPER,
            "branches": [b.to_json() for b in self.branches],
            "waves": [w.to_json() for w in self.waves],
            "spectral_patterns": [w.to_json() for w in self.spectral_patterns],
            "equilibrium": self.equilibrium.to_json() if self.equilibrium is not None else None,
            "verdict": self.verdict,
            "mean_flow": self.mean_flow.to_json(),
            "regime_fractions": self.regime_fractions,
            "n_runs": len(self.runs),
            "n_invalid": self.n_invalid,
            "flux_density": self.flux_density.to_json(),
            "runs": [r.to_json() for r in self.runs],
            "timing": self.timing,
            "figures": self.figures,
            "outputs": self.outputs,
            "notices": self.notices,
            **self.provenance,
        }
        if len(self.runs) == 1:
            run = out["runs"][0]
            for key in SINGLE_RUN_KEYS:  # one run: its results at the top level too
                out[key] = run.get(key)
            out["summary"] = {**self.summary(), **_provenance_columns(self.provenance)}
        return jsonable(out)


#: a single run's results repeated at the top level of analysis.json
SINGLE_RUN_KEYS = (
    "wave_speed",
    "wave_speed_err",
    "wave_method",
    "wave_status",
    "wave_status_reason",
    "mean_vy",
    "mean_density",
    "N",
    "valid",
    "invalid_reason",
    "flux_slope",
    "flux_slope_err",
    "speed_vs_slope",
    "correlation",
    "correlation_err",
    "contrast_growth_rate",
    "contrast_growth_rate_err",
)


def _provenance_columns(provenance: dict[str, Any]) -> dict[str, Any]:
    """The sweep table's columns saying how a row was made: the options id, and whether
    files modified after the run were analysed anyway."""
    integrity = list((provenance.get("integrity") or {}).values())
    return {
        "analysis_options": (provenance.get("analysis_options") or {}).get("id"),
        "modified_files_accepted": any(i.get("accepted_modified") for i in integrity),
        "integrity_checked": all(i.get("checked") for i in integrity) if integrity else False,
    }


def finite(v: float | None) -> bool:
    return v is not None and math.isfinite(v)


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
        parts = {d: (c.fields, c.tracking) for d, c in r.components.items()}
        drawn.append(
            str(plot_tracks(r.fields, r.tracking, out / name, title=r.label, components=parts))
        )
    return drawn
