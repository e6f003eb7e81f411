"""Calibration: sweeps -> runs -> observables per parameter point -> chi2 table.

The parameters to infer are the keys the sweeps vary, minus ``particles.seed`` and
minus every key a target's ``point`` names (those say *where* a measurement was
made, e.g. ``particles.count``); or the keys given with ``--parameter``. Every sweep
must vary every parameter. A *parameter point* is one combination of the
parameters' values; at each, a target is evaluated on the runs (seeds) of its
scenario point. Running reuses :mod:`granwaves.sweep` (plans, run directories,
locks, resume, the local pool and SLURM arrays): each sweep file runs into
``DIR/sweeps/<name>/`` exactly as ``granwaves sweep`` would.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from granwaves import scenario
from granwaves.calibrate.targets import Target
from granwaves.errors import InputError
from granwaves.sweep.plan import Point, load_plan, point_id, swept_keys

SEED_KEY = "particles.seed"
#: --quick: runs shortened by this factor (durations and sample counts), <= 3 values
#: per parameter (first, middle, last), one seed per point
QUICK_STEPS_DIVISOR = 10
QUICK_MIN_SAMPLES = 100
QUICK_MAX_VALUES = 3


@dataclass
class Sweep:
    path: Path
    name: str
    directory: Path
    points: list[Point]
    keys: list[str]


def lookup(spec: dict, dotted: str) -> Any:
    return scenario.value(spec, dotted)


def _freeze(v: Any) -> Any:
    return round(v, 12) if isinstance(v, float) else v


def load_sweeps(paths: list[str | Path], out: Path) -> list[Sweep]:
    """Read every sweep file (InputError naming a bad one); names must be unique."""
    sweeps: list[Sweep] = []
    names: set[str] = set()
    for raw in paths:
        path = Path(raw)
        points = load_plan(path)
        name = path.stem
        if name in names:
            raise InputError(f"{path}: two sweep files are called {name!r}; rename one")
        names.add(name)
        sweeps.append(Sweep(path, name, out / "sweeps" / name, points, swept_keys(points)))
    return sweeps


def infer_parameters(
    sweeps: list[Sweep], targets: list[Target], declared: list[str] | None
) -> list[str]:
    """The calibrated keys; every sweep must vary each (else InputError naming both)."""
    where_keys = {k for t in targets for k in t.point}
    if declared:
        params = list(dict.fromkeys(declared))
        for k in params:
            section, _, name = k.partition(".")
            if section not in scenario.DEFAULTS or name not in scenario.DEFAULTS[section]:
                raise InputError(f"--parameter {k!r} is not a scenario key (section.key)")
    else:
        params = []
        for s in sweeps:
            params += [k for k in s.keys if k != SEED_KEY and k not in where_keys | set(params)]
        if not params:
            raise InputError(
                "the sweeps vary no parameter besides particles.seed and the targets' "
                "point keys: nothing to calibrate"
            )
    for s in sweeps:
        for k in params:
            if k not in s.keys:
                raise InputError(f"{s.path}: the sweep does not sweep the parameter {k!r}")
    return params


def quick_points(points: list[Point], params: list[str]) -> list[Point]:
    """``--quick``: one seed per point, <= 3 values per parameter, runs 1/10 as long."""
    keep_values: dict[str, set] = {}
    for k in params:
        vals = sorted({_freeze(lookup(p.spec, k)) for p in points})
        if len(vals) > QUICK_MAX_VALUES:
            vals = [vals[0], vals[len(vals) // 2], vals[-1]]
        keep_values[k] = set(vals)
    first_seed: dict[tuple, int] = {}
    for p in points:
        key = tuple(sorted((k, _freeze(v)) for k, v in p.values.items() if k != SEED_KEY))
        seed = lookup(p.spec, SEED_KEY)
        first_seed[key] = min(seed, first_seed.get(key, seed))
    out = []
    for p in points:
        if any(_freeze(lookup(p.spec, k)) not in keep_values[k] for k in params):
            continue
        key = tuple(sorted((k, _freeze(v)) for k, v in p.values.items() if k != SEED_KEY))
        if lookup(p.spec, SEED_KEY) != first_seed[key]:
            continue
        run = p.scenario.run
        every = run.sample_every
        steps = max(run.steps // QUICK_STEPS_DIVISOR, QUICK_MIN_SAMPLES * every)
        spec = json.loads(json.dumps(p.spec))
        shorter = {"steps": min(run.steps, (steps // every) * every)}
        scenario.merge(spec, {"run": shorter}, "--quick")
        out.append(replace(p, spec=spec, run_id=point_id(p.values, spec)))
    return out


def parameter_point(spec: dict, params: list[str]) -> tuple:
    return tuple(_freeze(lookup(spec, k)) for k in params)


def match_targets(
    targets: list[Target], sweeps: list[Sweep], params: list[str], skip_missing: bool
) -> tuple[dict[str, dict[tuple, list[Path]]], list[str]]:
    """target -> parameter point -> its run directories; and the skipped targets.

    A target no run of any sweep matches is an InputError (or skipped with
    ``skip_missing``); a target whose runs at one parameter point belong to more than
    one scenario point is ambiguous (InputError naming the keys that differ).
    """
    found: dict[str, dict[tuple, list[Path]]] = {}
    skipped: list[str] = []
    for t in targets:
        groups: dict[tuple, dict[tuple, list[Path]]] = {}
        for s in sweeps:
            for p in s.points:
                if not t.matches(p.spec):
                    continue
                where = tuple(
                    sorted(
                        (k, _freeze(v))
                        for k, v in p.values.items()
                        if k != SEED_KEY and k not in params
                    )
                )
                pp = parameter_point(p.spec, params)
                groups.setdefault(pp, {}).setdefault((s.name,) + where, []).append(
                    s.directory / "runs" / p.run_id
                )
        if not groups:
            if skip_missing:
                skipped.append(t.name)
                continue
            point = ", ".join(f"{k} = {v!r}" for k, v in t.point.items())
            raise InputError(f"target {t.name!r}: its point ({point}) is in none of the sweeps")
        per_param: dict[tuple, list[Path]] = {}
        for pp, scen in groups.items():
            if len(scen) > 1:
                a, b = list(scen)[:2]
                diff = sorted(set(a[1:]) ^ set(b[1:]))
                keys = sorted({k for k, _ in diff}) or ["the sweep file"]
                raise InputError(
                    f"target {t.name!r} matches several scenario points ({a[0]} and {b[0]}); "
                    f"add {', '.join(keys)} to its point"
                )
            per_param[pp] = next(iter(scen.values()))
        found[t.name] = per_param
    return found, skipped


def parameter_points(sweeps: list[Sweep], params: list[str]) -> list[tuple]:
    """Every parameter point of the sweeps, sorted."""
    pts = {parameter_point(p.spec, params) for s in sweeps for p in s.points}
    return sorted(pts, key=lambda t: tuple((str(type(v)), v) for v in t))


def run_sweeps(
    sweeps: list[Sweep], jobs: int, engine: str, executor: str, sbatch_args: list[str]
) -> None:
    """Run (or resume) every sweep as ``granwaves sweep`` does (granwaves.sweep.batch);
    on SLURM every job array is submitted first, then all are waited for."""
    # lazy: granwaves.sweep.batch +199 ms, granwaves.sweep.table +13 ms at import (bench_imports.py)
    from granwaves.sweep.batch import run_points
    from granwaves.sweep.table import write_results

    submitted: list[str] = []
    for s in sweeps:
        run_points(
            s.points,
            s.directory,
            str(s.path),
            jobs=jobs,
            executor=executor,
            engine=engine,
            wait=False,
            sbatch_args=sbatch_args,
            on_submit=submitted.append,
        )
    if submitted:
        # lazy: granwaves.sweep +17 ms at import (bench_imports.py)
        from granwaves.sweep import slurm

        for job in submitted:
            slurm.wait(job)
        for s in sweeps:
            write_results(s.directory, s.keys, s.points)
