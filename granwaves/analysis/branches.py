"""Wave branches across runs: the same wave followed through seeds and replicas.

Which wave dominates a run can flip between seeds (two waves of nearly equal strength),
so a point's table must follow each wave, not each run's strongest. The waves of all
valid runs of a point are grouped by speed (single linkage, :func:`group_waves`):

1. sort the waves by speed; two neighbours belong to one branch when they differ by
   less than ``max(LINK_SPEED, LINK_FRACTION * max(|c1|, |c2|), 3 * sqrt(e1^2 + e2^2))``
   (e the within-run errors), the tolerance by which one method's wave is recognised in
   the other's (:mod:`.waves`);
2. a run contributes at most one wave to a branch: where a group holds several waves of
   one run, it keeps that run's strongest, and the run's other waves are grouped again
   among themselves (they are other branches);
3. the branch's direction is the sign of its mean speed ("up" > 0, lab frame); waves of
   opposite signs are never linked, so every member of an "up" branch moves up.

Each branch reports the mean speed over the runs that show it with the standard error
*between* runs, the within-run errors, chi2/dof of the runs about their mean, the runs'
tangent, chord and centre-of-mass comparisons averaged over those runs (differences
per run, so correlated seed-to-seed shifts cancel), the mean growth rate, and the verdict
of :mod:`.kinetic` on those between-run figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from granwaves.analysis import direction_of
from granwaves.analysis.kinetic import Comparison, judge
from granwaves.stats import RunMean, mean_over_runs

#: waves closer than this (cm/s) are one branch ...
LINK_SPEED = 5.0
#: ... or closer than this fraction of the larger speed
LINK_FRACTION = 0.25


def _linked(a, b) -> bool:
    if (a.speed > 0) != (b.speed > 0):  # one branch, one direction ("up" iff speed > 0)
        return False
    ea = a.speed_err if a.speed_err is not None else 0.0
    eb = b.speed_err if b.speed_err is not None else 0.0
    tol = max(LINK_SPEED, LINK_FRACTION * max(abs(a.speed), abs(b.speed)), 3 * math.hypot(ea, eb))
    return abs(a.speed - b.speed) <= tol


def _split_repeats(members: list) -> list[list]:
    """A group holding several waves of one run keeps that run's strongest; the others
    are grouped again among themselves (they are other branches of that run)."""
    runs = [m[0] for m in members]
    if len(set(runs)) == len(runs):
        return [members]
    keep: dict = {}
    rest = []
    for m in sorted(members, key=lambda m: -m[1].strength):
        if m[0] in keep:
            rest.append(m)
        else:
            keep[m[0]] = m
    return [sorted(keep.values(), key=lambda m: m[1].speed)] + group_waves(rest)


def group_waves(entries: list[tuple[int, object]]) -> list[list[tuple[int, object]]]:
    """Group (run index, wave) pairs into branches (module docstring); each wave needs
    ``.speed``, ``.speed_err`` and ``.strength``."""
    entries = sorted(
        [e for e in entries if e[1].speed is not None and math.isfinite(e[1].speed)],
        key=lambda e: e[1].speed,
    )
    groups: list[list] = []
    for e in entries:
        if groups and _linked(groups[-1][-1][1], e[1]):
            groups[-1].append(e)
        else:
            groups.append([e])
    out = []
    for g in groups:
        out += _split_repeats(g)
    return out


def _diff_mean(members, attr: str) -> Comparison:
    """Mean over the branch's runs of speed - reference, with the between-run error."""
    comps = [getattr(t, attr) for _, t in members]
    diffs = mean_over_runs([c.difference for c in comps], [c.difference_err for c in comps])
    refs = mean_over_runs([c.reference for c in comps], [c.reference_err for c in comps])
    return Comparison(refs.mean, refs.err, diffs.mean, diffs.err)


@dataclass
class Branch:
    """One wave followed through the runs of a point."""

    direction: str  # "up" or "down"
    speed: RunMean  # speed.err: between runs (the run's own error if one run)
    runs: list[str]
    n_runs_total: int
    strength: float  # mean relative strength in the runs that show it
    weak_only: bool  # found only as a weak (single-method, sub-threshold) candidate
    vs_flow: Comparison
    vs_tangent: Comparison
    vs_chord: Comparison
    growth: RunMean
    correlation: RunMean  # supporting evidence (slow where dense)
    verdict: str
    reasons: list[str] = field(default_factory=list)
    run_verdicts: list[str] = field(default_factory=list)

    @property
    def n_runs(self) -> int:
        return len(self.runs)

    def __getitem__(self, key: str):
        """``b["speed"]``: a branch also reads as its JSON object (notebooks, the API)."""
        return self.to_json()[key]

    def to_json(self) -> dict:
        return {
            "direction": self.direction,
            "speed": self.speed.mean,
            "speed_err": self.speed.err,
            "speed_err_is_between_runs": self.speed.between_runs,
            "n_runs": self.n_runs,
            "n_runs_total": self.n_runs_total,
            "runs": self.runs,
            "run_speeds": list(self.speed.values),
            "within_run_errs": list(self.speed.within_errs),
            "chi2_dof": self.speed.chi2_dof,
            "strength": self.strength,
            "weak_only": self.weak_only,
            "verdict": self.verdict,
            "reasons": self.reasons,
            "run_verdicts": self.run_verdicts,
            "mean_flow": self.vs_flow.to_json(),
            "tangent": self.vs_tangent.to_json(),
            "chord": self.vs_chord.to_json(),
            "growth_rate": self.growth.mean,
            "growth_rate_err": self.growth.err,
            "correlation": self.correlation.mean,
            "correlation_err": self.correlation.err,
        }


def build_branches(runs: list, record_s: float) -> list[Branch]:
    """Branches of the valid runs' waves (``runs``: RunAnalysis), most runs first."""
    entries = [(i, t) for i, r in enumerate(runs) if r.valid for t in r.tests]
    out = []
    for members in group_waves(entries):
        tests = [t for _, t in members]
        speed = mean_over_runs([t.speed for t in tests], [t.speed_err for t in tests])
        growth = mean_over_runs([t.growth_rate for t in tests], [t.growth_rate_err for t in tests])
        corr = mean_over_runs([t.correlation for t in tests], [t.correlation_err for t in tests])
        vs_flow = _diff_mean(members, "vs_flow")
        vs_tangent = _diff_mean(members, "vs_tangent")
        vs_chord = _diff_mean(members, "vs_chord")
        verdict, reasons = judge(vs_flow, vs_tangent, vs_chord, growth.mean, growth.err, record_s)
        out.append(
            Branch(
                direction=direction_of(speed.mean or 0.0),
                speed=speed,
                runs=[runs[i].label for i, _ in members],
                n_runs_total=sum(1 for r in runs if r.valid),
                strength=float(sum(t.strength for t in tests) / len(tests)),
                weak_only=all(t.weak for t in tests),
                vs_flow=vs_flow,
                vs_tangent=vs_tangent,
                vs_chord=vs_chord,
                growth=growth,
                correlation=corr,
                verdict=verdict,
                reasons=reasons,
                run_verdicts=[t.verdict for t in tests],
            )
        )
    out.sort(key=lambda b: (-b.n_runs, b.weak_only, -b.strength))
    return out
