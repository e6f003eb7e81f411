"""Is the measured closure a local law? (issue 26, item 4; part of the study
:mod:`granwaves.report.closures`).

The paper's theory takes the friction and the pressure as functions of the local state,
f(rho, V) and sigma(rho, V) (eq. ``eq:reforce``: Bagnold's f_xy(p) v^2). If they are,
two points of the same tube at other mean densities N / L give the same cell means on
their shared (rho, V) cells. The test: per shared cell z = (a - b) / sqrt(ea^2 + eb^2),
errors between replicates (the 8 time blocks of each of two seeds: 16 replicates per
side), summarised as chi^2/dof; its control is the same comparison within one point
(seeds 1, 2 against 3, 5), which must give chi^2/dof ~ 1 if the errors are right. Two
points follow one law when their chi^2/dof is below twice the larger of their controls.
"""

from __future__ import annotations

from granwaves.coarse.closures import compare_cells, measure_closures
from granwaves.report.common import Section

FIELDS = {"f": "wall friction f", "sigma": "axial stress sigma"}
#: one law when chi^2/dof < this times the larger control
CONTROL_FACTOR = 2.0


def _closures(blocks_per_run):
    return measure_closures([b for run in blocks_per_run for b in run], "time blocks")


def _value(g, label: str):
    sc = g.scenario
    return sc.particles.count if label == "N" else sc.contact.gamma_n


def locality_section(made, label: str, command: str) -> Section | None:
    """The locality test over the points of ``made`` (None with < 2 points of 4 seeds)."""
    usable = [(g, v["blocks"]) for g, _, v in made if len(v["blocks"]) >= 4]
    if len(usable) < 2:
        return None
    halves = {_value(g, label): (_closures(b[:2]), _closures(b[2:4])) for g, b in usable}
    control = {
        (k, name): compare_cells(a, b, name) for k, (a, b) in halves.items() for name in FIELDS
    }
    rows, local = [], []
    keys = list(halves)
    for name, what in FIELDS.items():
        for k in keys:
            c = control[(k, name)]
            rows.append({"field": what, "points": f"{label} = {k}: seeds 1,2 vs 3,5 (control)",
                         "cells": c.n_cells, "chi2/dof": round(c.chi2_dof, 2),
                         "|z| < 2": f"{c.fraction_within_2sigma:.0%}", "one law": "—"})  # fmt: skip
        for a, b in zip(keys[:-1], keys[1:], strict=True):
            c = compare_cells(halves[a][0], halves[b][0], name)
            limit = CONTROL_FACTOR * max(control[(a, name)].chi2_dof, control[(b, name)].chi2_dof)
            same = c.chi2_dof < limit
            local.append(same)
            rows.append({"field": what, "points": f"{label} = {a} vs {b} (seeds 1,2 each)",
                         "cells": c.n_cells, "chi2/dof": round(c.chi2_dof, 2),
                         "|z| < 2": f"{c.fraction_within_2sigma:.0%}",
                         "one law": "yes" if same else f"no (limit {limit:.2f})"})  # fmt: skip
    n_local = sum(local)
    return Section(
        f"closures_locality_{'tube' if label == 'N' else 'dtube'}",
        f"Are the measured closures local laws f(rho, V), sigma(rho, V)? ({label})",
        "the friction and the pressure are functions of the local packing fraction and "
        "velocity (eq:reforce, Bagnold's law eq:bagnold)",
        f"{n_local} of {len(local)} neighbouring pairs of points follow one law on their "
        "shared (rho, V) cells (friction and stress); within a point the seeds agree "
        "(controls in the table)",
        "agrees" if n_local == len(local) else "differs",
        "chi^2/dof of the shared cells against twice the larger control (the same "
        "comparison between the seeds of one point); errors: 8 time blocks per seed",
        [],
        command,
        rows,
    )
