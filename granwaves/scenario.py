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
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from granwaves.errors import InputError
from granwaves.geometry import MASS_CONVENTIONS
from granwaves.timestep import (  # noqa: F401  (the scenario's checks, re-exported)
    DT_FRACTION_OF_CONTACT,
    check_timestep,
    contact_times,
    impact_speed,
    mean_particle_mass,
    resolve_timestep,
)

#: contact.tangential / wall.tangential: LAMMPS's truncated linear_history spring, or the
#: paper's total-shear-displacement law (eq. eq:fshear; the numpy engine only)
TANGENTIAL_LAWS = ("lammps", "paper")


@dataclass(frozen=True)
class Key:
    """One scenario key: its default (which fixes its type), unit, allowed values, meaning."""

    default: Any
    unit: str  # "" for pure numbers, counts, switches and names
    meaning: str
    choices: tuple[str, ...] = ()


#: section -> key -> :class:`Key`: the one table the scenario reference is generated from.
SCHEMA: dict[str, dict[str, Key]] = {
    "geometry": {
        "kind": Key(
            "tube",
            "",
            "tube: a vertical channel of constant width; hopper: two walls opening "
            "upward at geometry.half_angle_deg",
            ("tube", "hopper"),
        ),
        "length": Key(15.0, "cm", "height L of the domain (paper: L = 15)"),
        "width": Key(1.0, "cm", "tube width W, or the hopper's bottom opening W0 (paper: 1)"),
        "half_angle_deg": Key(
            0.0, "deg", "hopper wall angle theta from the vertical; must be 0 for a tube"
        ),
        "boundary": Key(
            "periodic",
            "",
            "periodic: what leaves the bottom re-enters at the top (the paper); open: a disc "
            "whose centre passes y = 0 is parked above the domain and logged in outflow.dat",
            ("periodic", "open"),
        ),
    },
    "particles": {
        "count": Key(225, "", "number of discs N (with init = file: the file decides)"),
        "radius_mean": Key(0.1, "cm", "mean of the Gaussian disc radii"),
        "radius_sd": Key(
            0.02,
            "cm",
            "standard deviation of the radii; truncated to [max(mean - 3 sd, "
            "0.2 mean), mean + 3 sd]",
        ),
        "density": Key(
            1.0, "g/cm^2 or g/cm^3", "density rho: areal (mass = disc) or volume (mass = sphere)"
        ),
        "mass": Key(
            "disc",
            "",
            "disc: m = rho pi r^2 (the default); sphere: m = 4/3 rho pi r^3 (the paper "
            "does not say which; the contact time and run.dt_from_contact follow it)",
            MASS_CONVENTIONS,
        ),
        "init": Key(
            "spaced",
            "",
            "start: spaced (disc i at y = (i + 1/2) L / N), lattice (spacing = mean "
            "diameter, relaxed overlap-free), file (particles.init_file) or settled "
            "(poured onto a temporary floor and settled with the run's own contact law "
            "and friction, the floor removed at t = 0: granwaves.settle)",
            ("spaced", "lattice", "file", "settled"),
        ),
        "init_file": Key(
            "", "", "CSV with columns x,y,vx,vy,radius (relative to the scenario file)"
        ),
        "init_velocity_sd": Key(
            10.0,
            "cm/s",
            "standard deviation of the Gaussian initial velocity components "
            "(no net drift; the paper gives none)",
        ),
        "seed": Key(1, "", "random seed of the radii, positions and velocities"),
    },
    "contact": {
        "kn": Key(1.0e6, "dyn/cm^1.5", "Hertz stiffness k_n between discs (eq. eq:fnormal)"),
        "kt": Key(1.0e4, "dyn/cm", "tangential spring k_s (eq. eq:fshear; only with mu > 0)"),
        "gamma_n": Key(500.0, "1/s", "normal damping gamma_n: force -gamma_n m_e v_n"),
        "gamma_t": Key(500.0, "1/s", "tangential damping gamma_s: force -gamma_s m_e v_s"),
        "mu": Key(0.0, "", "Coulomb friction coefficient between discs"),
        "tangential": Key(
            "lammps",
            "",
            "tangential law with mu > 0 (eq. eq:fshear): lammps (linear_history: the spring "
            "truncated at the Coulomb limit, damping inside the cap) or paper (the total "
            "shear displacement ds, force -gamma_s m_e v_s - sign(ds) min(k_s |ds|, mu "
            "|F_n|), the spring never truncated; numpy engine only)",
            TANGENTIAL_LAWS,
        ),
    },
    "wall": {
        "kn": Key(5.0e6, "dyn/cm^1.5", "Hertz stiffness k_n of a disc against a wall"),
        "kt": Key(1.0e4, "dyn/cm", "tangential spring against a wall (only with mu > 0)"),
        "gamma_n": Key(500.0, "1/s", "normal damping against a wall"),
        "gamma_t": Key(500.0, "1/s", "tangential damping against a wall"),
        "mu": Key(0.0, "", "Coulomb friction coefficient mu_wp between disc and wall"),
        "tangential": Key(
            "lammps", "", "tangential law against a wall (as contact.tangential)", TANGENTIAL_LAWS
        ),
    },
    "run": {
        "gravity": Key(981.0, "cm/s^2", "gravitational acceleration g, along -y"),
        "dt": Key(5.0e-5, "s", "time step; refused above a tenth of the Hertz contact time"),
        "steps": Key(100000, "", "number of time steps"),
        "sample_every": Key(100, "steps", "interval between samples of the bins and the dump"),
        "overlap_every": Key(
            0,
            "steps",
            "steps between evaluations of the LAMMPS overlap record (granwaves.overlaps): "
            "0 = once per sample (1.06x the loop time, within the noise; peaks between are not "
            "guaranteed), 1 = every step (catches every peak; 2.2-2.4x the loop time), or a "
            "divisor of run.sample_every; the numpy engine records exactly every step",
        ),
        "bin_height": Key(
            1.0, "cm", "height of the bins of the fields (adjusted so bins tile [0, L))"
        ),
        "dump": Key(True, "", "write dump.lammpstrj (positions, velocities, wall forces)"),
        "rotation": Key(False, "", "integrate disc rotation (fix nve/sphere); off: fix nve"),
        "integrator": Key(
            "verlet",
            "",
            "verlet: velocity Verlet (fix nve); gear5: the paper's fifth-order Gear "
            "predictor-corrector, numpy engine only",
            ("verlet", "gear5"),
        ),
        "dt_from_contact": Key(
            False, "", "derive dt from the damped Hertz contact time (run.steps_per_contact)"
        ),
        "steps_per_contact": Key(
            11.86, "", "time steps per contact time when run.dt_from_contact is true"
        ),
        # 0: one k_N at the mean radius (force exact for mean-sized contacts only);
        # K >= 1: K radius classes as atom types, per-pair k_N (the paper's kn delta^1.5
        # to a known tolerance, see granwaves.contact.radius_classes)
        "radius_classes": Key(
            0,
            "",
            "0: one Hertz k_N at the mean radius; K >= 1: K radius classes with per-pair "
            "k_N (the paper's law to a known tolerance)",
        ),
    },
}

#: section -> key -> default. A key's type is its default's type (floats also accept ints).
DEFAULTS: dict[str, dict[str, Any]] = {
    section: {name: key.default for name, key in table.items()} for section, table in SCHEMA.items()
}

#: dotted key -> allowed values, for the keys that take one of a few names.
CHOICES: dict[str, tuple[str, ...]] = {
    f"{section}.{name}": key.choices
    for section, table in SCHEMA.items()
    for name, key in table.items()
    if key.choices
}

#: The densest area fraction each start can reach: relaxing the ``spaced`` start is a
#: random packing of polydisperse discs, which jams at random close packing (about
#: 0.84 in 2-d; measured here: 0.81 packs in the paper's tube, 0.83 does not); a
#: ``lattice`` start is a square lattice of spacing 2 radius_mean, pi/4 (+ the radius
#: variance) of the area. Above the bound the packing is refused at once.
MAX_AREA_FRACTION = {"spaced": 0.84, "lattice": math.pi / 4.0, "settled": 0.84}

#: Radii are Gaussian, redrawn until inside [max(mean - 3 sd, 0.2 mean), mean + 3 sd].
RADIUS_TRUNCATION_SD = 3.0
RADIUS_FLOOR_FRACTION = 0.2


def radius_bounds(mean: float, sd: float) -> tuple[float, float]:
    """The truncation interval of the Gaussian radius distribution."""
    lo = max(mean - RADIUS_TRUNCATION_SD * sd, RADIUS_FLOOR_FRACTION * mean)
    return lo, mean + RADIUS_TRUNCATION_SD * sd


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
    import sys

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
    resolve_timestep(spec)
    validate(spec)


def _positive(spec: dict, dotted: str, allow_zero: bool = False) -> None:
    section, key = dotted.split(".")
    value = spec[section][key]
    if value < 0 or (value == 0 and not allow_zero):
        word = "must not be negative" if allow_zero else "must be positive"
        raise InputError(f"{dotted} {word}, got {value}")


def validate(spec: dict[str, dict[str, Any]]) -> None:
    """Check values and their consistency; raise InputError naming the key."""
    for dotted, choices in CHOICES.items():
        section, key = dotted.split(".")
        if spec[section][key] not in choices:
            raise InputError(
                f"{dotted} must be one of {', '.join(map(repr, choices))}, "
                f"got {spec[section][key]!r}"
            )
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
    check_bounds(spec)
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
    if run["bin_height"] > g["length"]:
        raise InputError(
            f"run.bin_height={run['bin_height']} is larger than geometry.length={g['length']}"
        )
    theta = g["half_angle_deg"]
    if g["kind"] == "tube" and theta != 0:
        raise InputError('geometry.half_angle_deg must be 0 for a tube; use kind = "hopper"')
    if g["kind"] == "hopper" and not 0 <= theta < 90:
        raise InputError(f"geometry.half_angle_deg must be in [0, 90), got {theta}")
    _, r_max = radius_bounds(p["radius_mean"], p["radius_sd"])
    if g["width"] <= 2 * r_max:
        what = "width" if g["kind"] == "tube" else "bottom opening"
        raise InputError(
            f"geometry.width={g['width']} ({what}) is not wider than the largest particle "
            f"(diameter {2 * r_max:.4g} = 2 (radius_mean + 3 radius_sd))"
        )
    check_area_fraction(spec)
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
    check_timestep(spec)


def check_bounds(spec: dict[str, dict[str, Any]]) -> None:
    """Ranges that the engines impose (:mod:`granwaves.limits`), naming the key."""
    from granwaves.limits import check_spec_bounds

    check_spec_bounds(spec)


def area_fraction(spec: dict[str, dict[str, Any]]) -> float:
    """Expected area fraction of ``particles.count`` discs, pi N <r^2> / area."""
    g, p = spec["geometry"], spec["particles"]
    tan = math.tan(math.radians(g["half_angle_deg"]))
    area = g["width"] * g["length"] + tan * g["length"] ** 2  # a trapezoid for hoppers
    mean_sq = p["radius_mean"] ** 2 + p["radius_sd"] ** 2
    return p["count"] * math.pi * mean_sq / area


def check_area_fraction(spec: dict[str, dict[str, Any]]) -> None:
    """Refuse more discs than the chosen start can pack (:data:`MAX_AREA_FRACTION`)."""
    p = spec["particles"]
    bound = MAX_AREA_FRACTION.get(p["init"])
    if bound is None:
        return  # init = "file": the file's own packing is checked when read
    if p["init"] == "lattice":  # one site per (2 radius_mean)^2, discs of area pi <r^2>
        bound *= 1.0 + (p["radius_sd"] / p["radius_mean"]) ** 2
    phi = area_fraction(spec)
    if phi > bound:
        most = int(p["count"] * bound / phi)
        how = (
            f"a 'lattice' start has about {most} sites (spacing 2 radius_mean)"
            if p["init"] == "lattice"
            else f"a 'spaced' start packs at most {bound:.3g} (random close packing)"
        )
        raise InputError(
            f"particles.count={p['count']} discs do not fit: they would cover {phi:.3g} of "
            f"the geometry's area, and {how}; use particles.count <= {most} or a larger geometry"
        )


def to_toml(spec: dict[str, dict[str, Any]]) -> str:
    """The resolved scenario as TOML text (sections in docs/design.md order)."""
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
    ("run", "overlap_every"): 0,
}


def spec_hash(spec: dict[str, dict[str, Any]]) -> str:
    """SHA-256 of the canonical JSON of the resolved scenario (stable run ids)."""
    spec = {
        s: {k: v for k, v in keys.items() if HASH_NEUTRAL_DEFAULTS.get((s, k), object()) != v}
        if isinstance(keys, dict)
        else keys
        for s, keys in spec.items()
    }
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
