"""Rows of the report's wave tables: one row per physical wave (issue 23).

Each row is a :class:`~granwaves.analysis.physical_waves.PhysicalWave`: its speed (the
tracking speed where dense or dilute regions were tracked, the paper's method; else
the Fourier phase speed), each method beside it, the share of the density's fluctuation
variance in the direction it was tracked in (:mod:`granwaves.analysis.components`), the
Fourier branches it merges, the seeds that show it, the verdict of its tracked fronts
against the equilibrium J(n), and, where the paper gives one, the comparison with the
paper's number.
"""

from __future__ import annotations

import math

from granwaves.analysis.wave_methods import methods
from granwaves.report.common import agree, pm


def shown_waves(analysis, patterns: bool = False) -> list:
    """Waves (or, with ``patterns``, the spectral patterns without tracks) found in at
    least half of the point's valid runs (at least one run) with evidence of their own:
    tracks, or an omega(k) line of two or more modes."""
    need = max(1, math.ceil(0.5 * len(analysis.valid_runs)))
    pool = analysis.spectral_patterns if patterns else analysis.waves
    return [w for w in pool if w.n_runs >= need and w.evidence != "one spectral peak"]


def _method(w, name: str) -> str:
    m = w.methods.get(name)
    return pm(m.mean, m.err) if m is not None else "—"


def wave_row(w, paper: tuple[float, float | None] | None = None) -> dict:
    """The table row of one physical wave (columns: module docstring)."""
    row = {
        "wave": w.direction,
        "speed": pm(w.speed.mean, w.speed.err),
        **{m.label: _method(w, m.name) for m in methods()},
        "branches merged": ", ".join(f"{c:+.1f}" for c in w.merged_branches) or "—",
        "seeds": f"{w.n_runs}/{w.n_runs_total}",
        "evidence": w.evidence,
        "power share": f"{w.power_share:.2f}" if w.power_share is not None else "—",
        "methods": "agree" if not w.disagreements else "DISAGREE: " + "; ".join(w.disagreements),
        "J(n) chord": "—",
        "verdict": w.verdict,
    }
    if w.front and w.front.get("chord") and w.front["chord"][0] is not None:
        c, e = w.front["chord"]
        if c == c:
            row["J(n) chord"] = pm(c, e) + f" ({w.front['equilibrium']})"
    if paper is not None:
        ok, z = agree(w.speed.mean, w.speed.err, *paper)
        row["paper"] = pm(*paper)
        row["z vs paper"] = round(z, 1) if math.isfinite(z) else "n/a"
    return row


def wave_text(w) -> str:
    # every wave is tracked (physical_waves.split_tracked); patterns are listed apart
    return (
        f"{w.direction} {pm(w.speed.mean, w.speed.err)} cm/s (tracked, {w.n_runs}/"
        f"{w.n_runs_total} seeds, {w.verdict})"
    )


def wave_sentence(label: str, waves: list, flow: tuple[float | None, float | None]) -> str:
    """One sentence: what the waves of one point are and whether they are kinetic."""
    if not waves:
        return f"{label}: no wave in at least half of the seeds."
    parts = []
    for w in waves:
        v, ve = flow
        near_flow = (
            v is not None
            and ve is not None
            and abs(w.speed.mean - v) < 2 * math.hypot(w.speed.err or 0.0, ve)
        )
        extra = " moving with the mean flow" if near_flow else ""
        speed = pm(w.speed.mean, w.speed.err)
        parts.append(f"{w.direction} {speed} cm/s, tracked regions{extra}, {w.verdict}")
    kinetic = [w for w in waves if w.verdict == "kinetic"]
    tail = (
        "kinetic against the equilibrium J(n)"
        if kinetic
        else "none is kinetic against the equilibrium J(n)"
    )
    return f"{label}: {len(waves)} wave(s) — " + "; ".join(parts) + f"; {tail}."
