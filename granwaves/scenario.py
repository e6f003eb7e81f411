"""Scenario files: the TOML schema of docs/design.md, defaults, ``--set`` overrides, validation.

A scenario is a nested dict ``{section: {key: value}}`` in cgs units whose defaults
are the paper's vertical tube (section "Waves without static friction": N = 225,
W = 1, L = 15, radii Gaussian 0.1 +- 0.02, kn = 1e6, kt = 1e4, gamma_n = gamma_t =
500, wall kn = 5e6, dt = 5e-5, g = 981). Everything that is wrong with a spec
raises :class:`~granwaves.errors.InputError` naming the dotted key.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import numbers
import sys
import tomllib
from pathlib import Path
from typing import Any

from granwaves.errors import InputError
from granwaves.gas.checks import check_gas
from granwaves.limits import check_spec_bounds
from granwaves.material_law import check_material
from granwaves.model import ScenarioModel
from granwaves.model.schema import CHOICES, DEFAULTS, radius_bounds
from granwaves.normal_law import DEFAULT_NORMAL
from granwaves.timestep import check_timestep, derived_timestep

#: The densest area fraction each start can reach: relaxing the ``spaced`` start is a
#: random packing of polydisperse discs, which jams at random close packing (about
#: 0.84 in 2-d; measured here: 0.81 packs in the paper's tube, 0.83 does not); a
#: ``lattice`` start is a square lattice of spacing 2 radius_mean, pi/4 (+ the radius
#: variance) of the area. Above the bound the packing is refused at once.
MAX_AREA_FRACTION = {"spaced": 0.84, "lattice": math.pi / 4.0, "settled": 0.84}


def default_spec() -> dict[str, dict[str, Any]]:
    """A fresh copy of the default scenario (the paper's tube)."""
    return copy.deepcopy(DEFAULTS)


def _type_name(value: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}[type(value)]


def _coerce(key: str, value: Any, default: Any) -> Any:
    """Check ``value`` against the type of ``default``; ints are accepted for floats."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise InputError(f"{key} must be true or false, got {value!r}")
        return value
    if isinstance(default, int):
        if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np_bool())):
            return int(value)  # numpy's integers too (np.int64 step counts)
        if isinstance(value, numbers.Real) and not isinstance(value, bool):
            if math.isfinite(value) and float(value).is_integer():
                return int(value)
        raise InputError(f"{key} must be an integer, got {value!r}")
    if isinstance(default, float):
        if isinstance(value, (bool, np_bool())) or not isinstance(value, numbers.Real):
            raise InputError(f"{key} must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise InputError(f"{key} must be finite, got {value!r}")
        return value
    if not isinstance(value, str):
        raise InputError(f"{key} must be {_type_name(default)}, got {value!r}")
    return value


def np_bool() -> type:
    """numpy's bool type when numpy is loaded (a ``np.True_`` is no integer), else bool."""

    numpy = sys.modules.get("numpy")
    return numpy.bool_ if numpy is not None else bool


def merge(spec: dict[str, dict[str, Any]], overrides: dict[str, Any], source: str) -> None:
    """Apply ``{section: {key: value}}`` onto ``spec`` in place, checking names and types."""
    for section, table in overrides.items():
        if section not in DEFAULTS:
            raise InputError(
                f"unknown section [{section}] in {source}; known sections: {', '.join(DEFAULTS)}"
            )
        if not isinstance(table, dict):
            raise InputError(f"[{section}] in {source} must be a table")
        for key, value in table.items():
            dotted = f"{section}.{key}"
            if key not in DEFAULTS[section]:
                raise InputError(
                    f"unknown key {dotted} in {source}; "
                    f"known keys of [{section}]: {', '.join(DEFAULTS[section])}"
                )
            spec[section][key] = _coerce(dotted, value, DEFAULTS[section][key])


def value(spec: dict[str, dict[str, Any]], dotted: str) -> Any:
    """The value of ``section.key`` in a resolved spec (the one dotted-key reader)."""
    section, name = dotted.split(".", 1)
    return spec[section][name]


def parse_set(assignment: str) -> tuple[str, Any]:
    """Parse one ``--set section.key=value``; the value is read as TOML, else as a string."""
    if "=" not in assignment:
        raise InputError(f"--set {assignment!r}: expected KEY=VALUE, e.g. particles.count=337")
    key, raw = (s.strip() for s in assignment.split("=", 1))
    if key.count(".") != 1:
        raise InputError(f"--set {assignment!r}: KEY must be section.key, e.g. run.steps")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def apply_sets(spec: dict[str, dict[str, Any]], assignments: list[str]) -> None:
    """Apply ``--set`` assignments onto ``spec`` in place."""
    for assignment in assignments:
        key, value = parse_set(assignment)
        section, name = key.split(".")
        merge(spec, {section: {name: value}}, f"--set {key}")


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing or malformed file is an InputError naming it."""
    path = Path(path)
    if path.exists() and not path.is_dir() and not path.is_file():  # a FIFO would hang
        raise InputError(f"scenario file {path} is not a regular file (a FIFO or a device)")
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except UnicodeDecodeError as exc:  # random bytes, UTF-16: TOML is UTF-8
        raise InputError(
            f"{path} is not UTF-8 text (TOML must be): {exc.reason} at byte {exc.start}"
        ) from None
    except FileNotFoundError:
        raise InputError(f"scenario file {path} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"scenario file {path} is a directory") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path} is not valid TOML: {exc}") from None
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None


def load(path: str | Path | None, sets: list[str] | None = None) -> dict[str, dict[str, Any]]:
    """Resolve a scenario: defaults, then the file (if any), then ``--set`` overrides.

    A relative ``particles.init_file`` is taken relative to the scenario file and
    stored as an absolute path, so the resolved spec is usable from anywhere.
    The result is validated (:func:`validate`).
    """
    spec = default_spec()
    if path is not None:
        merge(spec, read_toml(path), str(path))
        init_file = spec["particles"]["init_file"]
        if init_file and not Path(init_file).is_absolute():
            spec["particles"]["init_file"] = str((Path(path).parent / init_file).resolve())
    apply_sets(spec, sets or [])
    finalize(spec)
    return spec


def finalize(spec: dict[str, dict[str, Any]]) -> None:
    """Resolve ``run.dt_from_contact`` (in place), then :func:`validate`."""
    check_choices(spec)  # the model's classes follow geometry.kind and the like
    derived = derived_timestep(ScenarioModel.from_spec(spec))
    if derived is not None:
        spec["run"].update(derived)
    validate(spec)


def _positive(spec: dict, dotted: str, allow_zero: bool = False) -> None:
    section, key = dotted.split(".")
    value = spec[section][key]
    if value < 0 or (value == 0 and not allow_zero):
        word = "must not be negative" if allow_zero else "must be positive"
        raise InputError(f"{dotted} {word}, got {value}")


def check_choices(spec: dict[str, dict[str, Any]]) -> None:
    """The keys that take one of a few names (:data:`CHOICES`), before a model is built."""
    for dotted, choices in CHOICES.items():
        section, key = dotted.split(".")
        if spec[section][key] not in choices:
            raise InputError(
                f"{dotted} must be one of {', '.join(map(repr, choices))}, "
                f"got {spec[section][key]!r}"
            )


def validate(spec: dict[str, dict[str, Any]]) -> None:
    """Check values and their consistency; raise InputError naming the key."""
    check_choices(spec)
    g, p, run = spec["geometry"], spec["particles"], spec["run"]
    for dotted in (
        "geometry.length",
        "geometry.width",
        "particles.radius_mean",
        "particles.density",
        "run.dt",
        "run.bin_height",
    ):
        _positive(spec, dotted)
    for dotted in ("particles.radius_sd", "particles.init_velocity_sd", "run.gravity", "run.steps"):
        _positive(spec, dotted, allow_zero=True)  # gravity 0: a granular gas (no filter)
    if p["init"] != "file":
        _positive(spec, "particles.count")
    for side in ("contact", "wall"):
        _positive(spec, f"{side}.kn")
        for key in ("kt", "gamma_n", "gamma_t", "mu"):
            _positive(spec, f"{side}.{key}", allow_zero=True)
        if spec[side]["gamma_n"] == 0 and spec[side]["gamma_t"] > 0:
            raise InputError(
                f"{side}.gamma_t > 0 needs {side}.gamma_n > 0: LAMMPS scales the tangential "
                f"damping by the normal one (x_gammat = gamma_t / gamma_n)"
            )
    model = ScenarioModel.from_spec(spec)
    check_spec_bounds(model)
    k = run["radius_classes"]
    if k < 0:
        raise InputError(f"run.radius_classes must be 0 (one mean mapping) or more, got {k}")
    if p["init"] != "file" and k > p["count"]:
        raise InputError(
            f"run.radius_classes={k} is more than the particles.count={p['count']} discs; "
            "use at most one class per disc"
        )
    if run["steps_per_contact"] <= 0:
        raise InputError(f"run.steps_per_contact must be positive, got {run['steps_per_contact']}")
    if run["sample_every"] < 1:
        raise InputError(f"run.sample_every must be at least 1, got {run['sample_every']}")
    k = run["overlap_every"]
    if k < 0 or (k > 0 and run["sample_every"] % k):
        raise InputError(
            f"run.overlap_every must be 0 (once per sample) or a divisor of "
            f"run.sample_every={run['sample_every']}, got {k}"
        )
    k = run["checkpoint_every"]
    if k < 0 or (k > 0 and k % run["sample_every"]):
        raise InputError(
            f"run.checkpoint_every must be 0 (no checkpoints) or a multiple of "
            f"run.sample_every={run['sample_every']}, got {k}"
        )
    if run["bin_height"] > g["length"]:
        raise InputError(
            f"run.bin_height={run['bin_height']} is larger than geometry.length={g['length']}"
        )
    _, r_max = radius_bounds(p["radius_mean"], p["radius_sd"])
    type(model.geometry).check_section(g, 2 * r_max)  # the shape's own rules
    if model.geometry.dimension == 3:
        check_three_d(spec)
    check_area_fraction(model)
    if p["init"] == "file":
        if not p["init_file"]:
            raise InputError('particles.init_file must be set when particles.init = "file"')
        init_file = Path(p["init_file"])
        if init_file.is_dir():
            raise InputError(f"particles.init_file {init_file} is a directory, not a CSV file")
        if init_file.exists() and not init_file.is_file():
            raise InputError(f"particles.init_file {init_file} is not a regular file")
        if not init_file.is_file():
            raise InputError(f"particles.init_file {init_file} does not exist")
    check_material(model)
    check_timestep(model)
    check_gas(model)


def check_three_d(spec: dict[str, dict[str, Any]]) -> None:
    """What a 3-d geometry (``geometry.dimension = 3``) needs: spheres' masses, and none
    of the features built for discs only."""
    if spec["particles"]["mass"] != "sphere":
        raise InputError(
            'geometry.dimension = 3 needs particles.mass = "sphere" (m = 4/3 rho pi r^3, rho '
            f"a volume density), got particles.mass = {spec['particles']['mass']!r}"
        )
    if spec["run"]["radius_classes"] >= 1:
        raise InputError(
            "run.radius_classes >= 1 is not available with geometry.dimension = 3 (the "
            "classes' wall k_N are mapped at flat walls); use run.radius_classes = 0"
        )
    if spec["run"]["overlap_record"] == "exact":
        raise InputError(
            'run.overlap_record = "exact" is not available with geometry.dimension = 3 (its '
            "wall distances are the 2-d walls'); use \"bound\", the deck's 3-d record"
        )


def area_fraction(model: ScenarioModel) -> float:
    """Expected area fraction of ``particles.count`` discs, pi N <r^2> / area."""
    g, p = model.geometry, model.particles
    return g.expected_fraction(p.count, p.radius_mean, p.radius_sd)


def check_area_fraction(model: ScenarioModel) -> None:
    """Refuse more discs than the chosen start can pack (:data:`MAX_AREA_FRACTION`)."""
    p = model.particles
    bound = MAX_AREA_FRACTION.get(p.init)
    if bound is None:
        return  # init = "file": the file's own packing is checked when read
    if p.init == "lattice":  # one site per (2 radius_mean)^2, discs of area pi <r^2>
        bound *= 1.0 + (p.radius_sd / p.radius_mean) ** 2
    phi = area_fraction(model)
    if phi > bound:
        most = int(p.count * bound / phi)
        how = (
            f"a 'lattice' start has about {most} sites (spacing 2 radius_mean)"
            if p.init == "lattice"
            else f"a 'spaced' start packs at most {bound:.3g} (random close packing)"
        )
        raise InputError(
            f"particles.count={p.count} discs do not fit: they would cover {phi:.3g} of "
            f"the geometry's area, and {how}; use particles.count <= {most} or a larger geometry"
        )


def to_toml(spec: dict[str, dict[str, Any]]) -> str:
    """The resolved scenario as TOML text (sections in docs/design.md order)."""
    # lazy: tomli_w +0.6 ms at import (bench_imports.py)
    import tomli_w

    ordered = {s: {k: spec[s][k] for k in DEFAULTS[s]} for s in DEFAULTS}
    return "# granwaves scenario, fully resolved (defaults and --set applied)\n" + tomli_w.dumps(
        ordered
    )


#: keys added after runs were made: at their default they are left out of the hash, so
#: every run id of before stays (issue 21's contact.tangential and wall.tangential)
HASH_NEUTRAL_DEFAULTS = {
    ("contact", "tangential"): "lammps",
    ("wall", "tangential"): "lammps",
    ("contact", "normal"): DEFAULT_NORMAL,  # issue 22
    ("run", "overlap_every"): 0,
    ("run", "overlap_record"): "bound",  # issue 21: the exact LAMMPS record
    ("run", "dump_stress"): False,  # issue 26: the pair virial in the dump
    ("run", "checkpoint_every"): 0,  # issue 25 item 9: checkpoints, off
    ("contact", "model"): "paper",  # issue 25: the material law
    **{("material", k): v for k, v in DEFAULTS["material"].items()},
    ("geometry", "dimension"): 2,  # issue 25: 3-d pipes and cones
    **{("gas", k): v for k, v in DEFAULTS["gas"].items()},  # issue 27: the gas, off
}


def spec_hash(spec: dict[str, dict[str, Any]]) -> str:
    """SHA-256 of the canonical JSON of the resolved scenario (stable run ids)."""
    spec = {
        s: {k: v for k, v in keys.items() if HASH_NEUTRAL_DEFAULTS.get((s, k), object()) != v}
        if isinstance(keys, dict)
        else keys
        for s, keys in spec.items()
    }
    # [material] and [gas] at their defaults: sections added after runs were made
    spec = {s: keys for s, keys in spec.items() if keys != {}}
    canonical = json.dumps(spec, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()


def add_set_option(parser, note: str = "(repeatable)") -> None:
    """The ``--set KEY=VALUE`` option of every command that takes a scenario (declared
    here once; :func:`apply_sets` applies the values)."""
    parser.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"override a scenario key, e.g. --set particles.count=337 {note}",
    )
