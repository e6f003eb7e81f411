"""Targets files: measured observables, each at its scenario point, with value and error.

A targets file is TOML with one ``[[target]]`` table per measurement::

    [[target]]
    name = "vdense_N150"                 # unique; a column of calibration.csv
    observable = "wave_speed"            # see OBSERVABLES
    direction = "down"                   # wave_speed / growth_rate: the branch
    value = -41.0
    error = 2.0                          # 1 sigma, > 0, required
    point = { "particles.count" = 150 }  # scenario keys the runs must have
    source = "Table table:vdense"        # free text

``point`` keys are dotted scenario keys; a run belongs to the target when its resolved
scenario has every one of those values. Every problem raises
:class:`~granwaves.errors.InputError` naming the file, the target and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from granwaves import scenario
from granwaves.errors import InputError

#: observable -> what it measures (evaluated by granwaves.calibrate.observables)
OBSERVABLES: dict[str, str] = {
    "wave_speed": "speed (cm/s) of the wave branch in `direction`, mean over the runs",
    "mean_vy": "mean flow velocity (cm/s, count-weighted, transient skipped), mean over runs",
    "regime_fraction": "fraction of the runs in `regime` (static / accelerating / steady)",
    "growth_rate": "density-contrast growth rate (1/s) of a branch (or of the dominant wave)",
}
DIRECTIONS = ("up", "down")
#: accepted regime names -> the prefix of granwaves.analysis.regimes' labels
REGIMES = {"static": "static", "accelerating": "accelerating", "steady": "steady"}
#: branch choice when a direction holds several branches
BRANCH_RULES = ("most_runs", "nearest")
#: chi2 given to a target whose observable the runs do not show (no branch, no run):
#: a measurement the paper has and we cannot reproduce counts as a 5-sigma miss
MISSING_CHI2 = 25.0

TARGET_KEYS = {
    "name",
    "observable",
    "value",
    "error",
    "point",
    "direction",
    "regime",
    "verdict",
    "branch",
    "missing_chi2",
    "source",
    "note",
}


@dataclass(frozen=True)
class Target:
    name: str
    observable: str
    value: float
    error: float
    point: dict[str, Any]
    direction: str | None = None
    regime: str | None = None
    verdict: str | None = None
    branch: str = "most_runs"
    missing_chi2: float = MISSING_CHI2
    source: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def matches(self, spec: dict) -> bool:
        """True when the resolved scenario ``spec`` has every value of ``point``."""
        for dotted, want in self.point.items():
            have = scenario.value(spec, dotted)
            if isinstance(want, float) or isinstance(have, float):
                if not math.isclose(float(have), float(want), rel_tol=1e-9, abs_tol=1e-12):
                    return False
            elif have != want:
                return False
        return True


def _number(raw: dict, key: str, where: str) -> float:
    if key not in raw:
        raise InputError(f"{where}: {key!r} is missing (every target needs a value and an error)")
    v = raw[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(f"{where}: {key!r} must be a finite number, got {v!r}")
    return float(v)


def _point(raw: Any, where: str) -> dict[str, Any]:
    if not isinstance(raw, dict) or not raw:
        raise InputError(f"{where}: 'point' must be a non-empty table of scenario keys")
    flat: dict[str, Any] = {}

    def walk(table: dict, prefix: str) -> None:
        for k, v in table.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}{k}.")
            else:
                flat[f"{prefix}{k}"] = v

    walk(raw, "")
    for dotted, value in flat.items():
        section, _, name = dotted.partition(".")
        if section not in scenario.DEFAULTS or name not in scenario.DEFAULTS[section]:
            raise InputError(f"{where}: point key {dotted!r} is not a scenario key (section.key)")
        default = scenario.DEFAULTS[section][name]
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            flat[dotted] = float(value)
        elif type(flat[dotted]) is not type(default):
            raise InputError(
                f"{where}: point key {dotted!r} must be {type(default).__name__}, got {value!r}"
            )
    return flat


def parse_target(raw: Any, where: str) -> Target:
    """One ``[[target]]`` table -> :class:`Target`; InputError naming what is wrong."""
    if not isinstance(raw, dict):
        raise InputError(f"{where}: a target must be a table")
    unknown = set(raw) - TARGET_KEYS
    if unknown:
        raise InputError(
            f"{where}: unknown target keys {', '.join(sorted(unknown))}; "
            f"known: {', '.join(sorted(TARGET_KEYS))}"
        )
    name = raw.get("name")
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"{where}: 'name' must be a non-empty string")
    where = f"{where} ({name})"
    obs = raw.get("observable")
    if obs not in OBSERVABLES:
        raise InputError(
            f"{where}: unknown observable {obs!r}; known: {', '.join(sorted(OBSERVABLES))}"
        )
    value = _number(raw, "value", where)
    error = _number(raw, "error", where)
    if error <= 0:
        raise InputError(f"{where}: 'error' must be positive, got {error}")
    direction = raw.get("direction")
    if obs == "wave_speed" and direction is None:
        direction = "up" if value >= 0 else "down"
    if direction is not None and direction not in DIRECTIONS:
        raise InputError(f"{where}: 'direction' must be 'up' or 'down', got {direction!r}")
    regime = raw.get("regime")
    if obs == "regime_fraction":
        if regime not in REGIMES:
            raise InputError(
                f"{where}: 'regime' must be one of {', '.join(REGIMES)}, got {regime!r}"
            )
        if not 0.0 <= value <= 1.0:
            raise InputError(f"{where}: a regime fraction must be in [0, 1], got {value}")
    elif regime is not None:
        raise InputError(f"{where}: 'regime' belongs to observable 'regime_fraction' only")
    branch = raw.get("branch", "most_runs")
    if branch not in BRANCH_RULES:
        raise InputError(f"{where}: 'branch' must be one of {', '.join(BRANCH_RULES)}")
    missing = raw.get("missing_chi2", MISSING_CHI2)
    if isinstance(missing, bool) or not isinstance(missing, (int, float)) or missing < 0:
        raise InputError(f"{where}: 'missing_chi2' must be a number >= 0, got {missing!r}")
    verdict = raw.get("verdict")
    if verdict is not None and not isinstance(verdict, str):
        raise InputError(f"{where}: 'verdict' must be a string")
    return Target(
        name=name.strip(),
        observable=obs,
        value=value,
        error=error,
        point=_point(raw.get("point"), where),
        direction=direction,
        regime=regime,
        verdict=verdict,
        branch=branch,
        missing_chi2=float(missing),
        source=str(raw.get("source", "")),
        extra={"note": raw["note"]} if "note" in raw else {},
    )


def load_targets(path: str | Path) -> list[Target]:
    """Read and check a targets file (``[[target]]`` tables, unique names)."""
    path = Path(path)
    raw = scenario.read_toml(path)
    unknown = set(raw) - {"target"}
    if unknown:
        raise InputError(f"{path}: unknown top-level keys {', '.join(sorted(unknown))}")
    tables = raw.get("target")
    if not isinstance(tables, list) or not tables:
        raise InputError(f"{path}: no targets (write one [[target]] table per measurement)")
    targets = [parse_target(t, f"{path} target #{i + 1}") for i, t in enumerate(tables)]
    seen: set[str] = set()
    for t in targets:
        if t.name in seen:
            raise InputError(f"{path}: target name {t.name!r} is used twice")
        seen.add(t.name)
    return targets
