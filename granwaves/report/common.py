"""What every study shares: the context, a section of the report, point analyses.

Studies judge with :mod:`granwaves.stats`: two numbers agree when they differ by less
than two combined standard errors; a contrast grows when its growth rate is three
standard errors above zero. Every measurement comes from the analysis
(:func:`granwaves.analysis.pipeline.analyze_point` on the seeds of one point), never
re-done here.
"""

from __future__ import annotations

import json
import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from granwaves.analysis.figures import _save
from granwaves.analysis.options import AnalysisOptions
from granwaves.analysis.pipeline import analyze_point
from granwaves.analysis.result import Analysis
from granwaves.model import ScenarioModel
from granwaves.rundir import MANIFEST_FILE, read_manifest
from granwaves.stats import AGREE_SIGMA, RunMean, mean_over_runs, z_score
from granwaves.sweep.plan import Point

#: the report's analysis: no r-scan (the fdtube section makes its own)
REPORT_OPTIONS = AnalysisOptions(r_scan=())


@dataclass
class Context:
    out: Path
    jobs: int
    quick: bool

    def figure(self, src: Path, name: str) -> str | None:
        """Copy a figure into OUT/figures and return its path relative to OUT."""
        if not src.exists():
            return None
        dest = self.out / "figures" / name
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(src, dest)
        return str(dest.relative_to(self.out))

    def save_figure(self, fig, name: str) -> str:
        """Save a matplotlib figure as OUT/figures/NAME; its path relative to OUT."""

        dest = self.out / "figures" / name
        dest.parent.mkdir(parents=True, exist_ok=True)
        return str(_save(fig, dest).relative_to(self.out))


@dataclass
class Section:
    key: str
    title: str
    paper: str
    ours: str
    verdict: str  # "agrees", "differs", "answered", "failed"
    why: str
    figures: list[str] = field(default_factory=list)
    command: str = ""
    table: list[dict] = field(default_factory=list)


def pm(value: float | None, err: float | None, digits: int = 1) -> str:
    if value is None or not math.isfinite(value):
        return "n/a"
    if err is None or not math.isfinite(err):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def agree(a: float | None, ea: float | None, b: float, eb: float | None) -> tuple[bool, float]:
    """|a - b| < AGREE_SIGMA sqrt(ea^2 + eb^2); returns (agrees, |z|) (False, nan if
    untestable)."""
    z = z_score(a, ea, b, eb)
    if z is None:
        return False, math.nan
    return abs(z) < AGREE_SIGMA, abs(z)


def mean_of_runs(values: list[tuple[float | None, float | None]]) -> RunMean:
    """Mean over runs with the error between runs (:func:`granwaves.stats.mean_over_runs`)."""
    return mean_over_runs([v for v, _ in values], [e for _, e in values])


def seedless(point: Point) -> str:
    """The point's swept values without the seed: the key of its group of seeds."""
    return json.dumps(
        {k: v for k, v in point.values.items() if k != "particles.seed"}, sort_keys=True
    )


@dataclass
class PointGroup:
    """The seeds of one point of a workflow and their analysis."""

    point: Point  # the lowest seed's point (its spec stands for the group)
    points: list[Point]
    analysis: Analysis
    n_failed: int

    @property
    def spec(self) -> dict:
        return self.point.spec

    @property
    def scenario(self) -> ScenarioModel:
        return self.point.scenario

    def failures(self, wf) -> list[str]:
        out = []
        for p in self.points:
            manifest = read_manifest(wf.run_dir(p)) or {}
            if manifest.get("status") == "failed":
                out.append(str(manifest.get("error") or "failed"))
        return out


def point_groups(wf, opts: AnalysisOptions = REPORT_OPTIONS) -> list[PointGroup]:
    """The workflow's points grouped by everything but the seed, each group analysed."""
    groups: dict[str, list[Point]] = {}
    for p in wf.points:
        groups.setdefault(seedless(p), []).append(p)
    out = []
    for pts in groups.values():
        pts = sorted(pts, key=lambda p: p.scenario.particles.seed)
        dirs = [wf.run_dir(p) for p in pts if (wf.run_dir(p) / MANIFEST_FILE).exists()]
        a = analyze_point(dirs, opts)
        n_failed = len(dirs) - len(a.runs)
        out.append(PointGroup(pts[0], pts, a, n_failed))
    return out


def fraction_text(fractions: dict[str, float], n: int) -> str:
    """``steady 4/6, accelerating 2/6``."""
    return ", ".join(f"{k} {round(v * n)}/{n}" for k, v in sorted(fractions.items()))
