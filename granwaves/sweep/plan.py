"""Sweep files (docs/design.md, "Sweep file"): ``base``, ``[set]``, ``[grid]``, plus
``[[points]]`` (explicit points) and ``replicas`` (seeds) — resolved into a plan.

A plan is a list of :class:`Point`: a stable ``run_id`` (a readable slug of the
swept values and the first 10 hex digits of the resolved scenario's hash), the
swept values under their dotted names, and the fully resolved scenario. All of
it is checked before anything runs.
"""

from __future__ import annotations

import itertools
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from granwaves import scenario
from granwaves.errors import InputError
from granwaves.model import ScenarioModel
from granwaves.rundir import atomic_write_json

TOP_KEYS = {"base", "set", "grid", "points", "replicas"}
PLAN_FILE = "sweep_plan.json"


@dataclass(frozen=True)
class Point:
    run_id: str
    values: dict[str, Any]
    spec: dict

    def as_dict(self) -> dict:
        return {"run_id": self.run_id, "values": self.values, "spec": self.spec}

    @property
    def scenario(self) -> ScenarioModel:
        """The typed model of the point's resolved spec."""
        return ScenarioModel.from_spec(self.spec)


def _flatten(table: dict, where: str, prefix: str = "") -> dict[str, Any]:
    """``{"run": {"steps": 1}}`` and ``{"run.steps": 1}`` both give ``{"run.steps": 1}``."""
    flat: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, where, dotted + "."))
        else:
            flat[dotted] = value
    for dotted in flat:
        section, _, name = dotted.partition(".")
        if section not in scenario.DEFAULTS or name not in scenario.DEFAULTS[section]:
            raise InputError(f"{where}: {dotted!r} is not a scenario key (section.key)")
    return flat


def _overrides(values: dict[str, Any]) -> dict[str, dict[str, Any]]:
    nested: dict[str, dict[str, Any]] = {}
    for dotted, value in values.items():
        section, name = dotted.split(".", 1)
        nested.setdefault(section, {})[name] = value
    return nested


def _slug(values: dict[str, Any]) -> str:
    """``count225_seed1``; a name that two sections share keeps its section
    (``contact_gamma_n500.0_wall_gamma_n500.0``)."""
    names = [dotted.split(".", 1)[1] for dotted in values]
    parts = []
    for (dotted, value), name in zip(values.items(), names, strict=True):
        label = dotted.replace(".", "_") if names.count(name) > 1 else name
        parts.append(f"{label}{value}")
    slug = re.sub(r"[^A-Za-z0-9.+-]+", "_", "_".join(parts)).strip("_")
    return slug[:80]


def load_plan(path: str | Path, sets: list[str] | None = None) -> list[Point]:
    """Read and resolve a sweep file; every problem is an InputError naming it.

    ``sets`` (``sweep --set KEY=VALUE``) apply to every point after ``[set]``; a key
    that the sweep varies is refused.
    """
    path = Path(path)
    raw = scenario.read_toml(path)
    unknown = set(raw) - TOP_KEYS
    if unknown:
        raise InputError(
            f"{path}: unknown sweep keys {', '.join(sorted(unknown))}; "
            f"known: {', '.join(sorted(TOP_KEYS))}"
        )
    base_spec = scenario.default_spec()
    if "base" in raw:
        base = (path.parent / str(raw["base"])).resolve()
        if not base.is_file():
            raise InputError(f"{path}: base scenario {raw['base']!r} ({base}) does not exist")
        base_spec = scenario.load(base)
    fixed = _flatten(raw.get("set", {}), f"{path} [set]")
    grid = _flatten(raw.get("grid", {}), f"{path} [grid]")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise InputError(f"{path} [grid]: {key!r} must be a non-empty list of values")
    both = [k for k in grid if k in fixed]
    if both:  # the grid would win silently
        raise InputError(
            f"{path}: {', '.join(repr(k) for k in both)} is in both [set] and [grid]; "
            "keep it in one of them"
        )
    points_raw = raw.get("points", [])
    if not isinstance(points_raw, list):
        raise InputError(f"{path}: points must be an array of tables ([[points]])")
    explicit = [_flatten(p, f"{path} [[points]] #{i + 1}") for i, p in enumerate(points_raw)]
    replicas = raw.get("replicas", 1)
    if isinstance(replicas, bool) or not isinstance(replicas, int) or replicas < 1:
        raise InputError(f"{path}: replicas must be a positive integer, got {replicas!r}")
    for assignment in sets or []:
        key, _ = scenario.parse_set(assignment)
        seeded = key == "particles.seed" and replicas > 1  # replicas vary the seed
        if key in grid or seeded or any(key in e for e in explicit):
            raise InputError(f"--set {key}: {path} varies that key; it cannot be set for all")
    combos: list[dict[str, Any]] = []
    if grid:
        keys = list(grid)
        combos += [dict(zip(keys, vals, strict=True)) for vals in itertools.product(*grid.values())]
    combos += explicit
    if not combos:
        raise InputError(f"{path}: the sweep has no points (empty [grid] and no [[points]])")
    points: list[Point] = []
    seen: set[str] = set()
    for combo in combos:
        for r in range(replicas):
            values = dict(combo)
            if replicas > 1:
                seed = combo.get(
                    "particles.seed",
                    fixed.get("particles.seed", scenario.value(base_spec, "particles.seed")),
                )
                values["particles.seed"] = seed + r
            spec = json.loads(json.dumps(base_spec))
            where = f"{path} point {_slug(values) or 'base'}"
            scenario.merge(spec, _overrides(fixed), f"{path} [set]")
            scenario.apply_sets(spec, sets or [])
            scenario.merge(spec, _overrides(values), where)
            try:
                scenario.finalize(spec)
            except InputError as exc:
                raise InputError(f"{where}: {exc}") from None
            run_id = point_id(values, spec)
            if run_id in seen:
                continue
            seen.add(run_id)
            points.append(Point(run_id, values, spec))
    return points


def point_id(values: dict[str, Any], spec: dict) -> str:
    """``<slug of the swept values>-<10 hex digits of the resolved scenario's hash>``."""
    digest = scenario.spec_hash(spec)[:10]
    return f"{_slug(values)}-{digest}" if values else digest


def swept_keys(points: list[Point]) -> list[str]:
    """Dotted keys that some point sets, in first-seen order."""
    keys: list[str] = []
    for p in points:
        keys += [k for k in p.values if k not in keys]
    return keys


def write_plan(directory: Path, points: list[Point], source: str) -> Path:
    """``DIR/sweep_plan.json``: what a SLURM task or ``--collect`` needs to know."""
    return atomic_write_json(
        directory / PLAN_FILE,
        {"source": source, "keys": swept_keys(points), "points": [p.as_dict() for p in points]},
    )


def read_plan(directory: Path) -> tuple[list[str], list[Point]]:
    path = Path(directory) / PLAN_FILE
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path} does not exist: not a sweep directory") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path} is not valid JSON: {exc}") from None
    points = [Point(p["run_id"], p["values"], p["spec"]) for p in data["points"]]
    return data["keys"], points
