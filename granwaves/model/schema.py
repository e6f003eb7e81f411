"""The scenario's keys: one table (:data:`SCHEMA`) of every ``[section] key``, its default,
unit, allowed values and meaning (docs/design.md, "The scenario"). The defaults are the
paper's vertical tube; the scenario reference (docs/scenario.md) is generated from here,
and :class:`granwaves.model.ScenarioModel` takes every default from :data:`DEFAULTS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from granwaves.gas.drag import DRAG_LAWS
from granwaves.geometry import GEOMETRIES, MASS_CONVENTIONS
from granwaves.material_law import CONTACT_MODELS
from granwaves.normal_law import DEFAULT_NORMAL, NORMAL_LAWS

#: contact.tangential / wall.tangential: LAMMPS's truncated linear_history spring, or the
#: paper's total-shear-displacement law (eq. eq:fshear; the numpy engine only)
TANGENTIAL_LAWS = ("lammps", "paper")

#: contact.normal: the names of granwaves.normal_law.NORMAL_LAWS (a law added there is a
#: choice here)
NORMAL_LAW_NAMES = tuple(NORMAL_LAWS)


#: Radii are Gaussian, redrawn until inside [max(mean - 3 sd, 0.2 mean), mean + 3 sd].
RADIUS_TRUNCATION_SD = 3.0
RADIUS_FLOOR_FRACTION = 0.2


def radius_bounds(mean: float, sd: float) -> tuple[float, float]:
    """The truncation interval of the Gaussian radius distribution."""
    lo = max(mean - RADIUS_TRUNCATION_SD * sd, RADIUS_FLOOR_FRACTION * mean)
    return lo, mean + RADIUS_TRUNCATION_SD * sd


@dataclass(frozen=True)
class Key:
    """One scenario key: its default (which fixes its type), unit, allowed values, meaning."""

    default: Any
    unit: str  # "" for pure numbers, counts, switches and names
    meaning: str
    choices: tuple = ()  # names, or the numbers of geometry.dimension


#: section -> key -> :class:`Key`: the one table the scenario reference is generated from.
SCHEMA: dict[str, dict[str, Key]] = {
    "geometry": {
        "kind": Key(
            "tube",
            "",
            "tube: a vertical channel of constant width; hopper: two walls opening "
            "upward at geometry.half_angle_deg",
            tuple(GEOMETRIES),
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
        "dimension": Key(
            2,
            "",
            "2: discs in the plane (the paper); 3: spheres (particles.mass = sphere) in a "
            "cylindrical pipe of diameter geometry.width (kind = tube, the axis x = z = "
            "width/2; a 3-d hopper is not built yet); the flow axis is y in both "
            "(docs/design.md, 'Three dimensions'); LAMMPS only",
            (2, 3),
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
            "and friction, the floor removed at t = 0: granwaves.engines.settle)",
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
        "normal": Key(
            DEFAULT_NORMAL,
            "",
            "normal elastic law of every contact, discs and walls (eq. eq:fnormal): hertz "
            "(kn delta^1.5, the paper's; LAMMPS hertz) or linear (a linear spring-dashpot, "
            "kn delta with kn in dyn/cm; LAMMPS hooke; not LIGGGHTS)",
            NORMAL_LAW_NAMES,
        ),
        "model": Key(
            "paper",
            "",
            "the contact law of every contact, discs and walls: paper (eqs. eq:fnormal, "
            "eq:fshear with the keys above; no rotation unless run.rotation) or "
            "hertz_mindlin (Hertz-Mindlin with the [material] constants, LAMMPS "
            "hertz/material + mindlin + coeff_restitution damping [+ rolling sds], "
            "rotation on: granwaves.material_law; the contact.* and wall.* coefficients "
            "are then unused; LAMMPS engine only)",
            CONTACT_MODELS,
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
        "overlap_record": Key(
            "bound",
            "",
            "the LAMMPS engine's overlap record: bound = the deck's upper bound from the "
            "largest contact forces (runs with plain lmp); exact = also the exact largest "
            "pair and wall overlaps every step, through a fix external callback (one rank; "
            "the same trajectory; benchmarks/bench_overlaps.py); the numpy engine is "
            "always exact",
            ("bound", "exact"),
        ),
        "bin_height": Key(
            1.0, "cm", "height of the bins of the fields (adjusted so bins tile [0, L))"
        ),
        "dump": Key(True, "", "write dump.lammpstrj (positions, velocities, wall forces)"),
        "dump_stress": Key(
            False,
            "",
            "also dump each disc's pair virial (compute stress/atom NULL pair, the deck's "
            "c_pair_virial[1], [2], [4]: xx, yy, xy) for the coarse-grained contact stress "
            "(granwaves analyze --cg); adds no neighbour list: the same trajectory",
        ),
        "checkpoint_every": Key(
            0,
            "steps",
            "steps between checkpoints (LAMMPS restart files, the numpy engine's state) "
            "from which granwaves run --resume DIR continues a killed run; 0 = none; a "
            "multiple of run.sample_every (docs/checkpoints.md)",
        ),
        "rotation": Key(
            False,
            "",
            "integrate rotation (fix nve/sphere; 2-d discs: nve/sphere disc); off: fix nve",
        ),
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
    # contact.model = "hertz_mindlin" (granwaves.material_law): SI units, converted to
    # the deck's cgs in one place (HertzMindlin.from_settings); glass beads by default
    "material": {
        "youngs_modulus": Key(
            6.3e10,
            "Pa",
            "Young's modulus E of the grains and walls (soda-lime glass: 63 GPa); LAMMPS "
            "takes E* = E / (2 (1 - nu^2)) for a pair and at a wall",
        ),
        "poisson_ratio": Key(0.23, "", "Poisson ratio nu, in (-1, 0.5) (glass: 0.23)"),
        "restitution": Key(
            0.9,
            "",
            "normal coefficient of restitution e between grains, in (0, 1] (damping "
            "coeff_restitution: exact at every impact speed)",
        ),
        "friction": Key(0.3, "", "sliding (Coulomb) friction coefficient between grains"),
        "rolling_friction": Key(
            0.0,
            "",
            "rolling friction mu_roll between grains (LAMMPS rolling sds; 0 = none): "
            "the torque's cap is R* mu_roll |F_n|",
        ),
        "rolling_stiffness": Key(
            1.0e3, "N/m", "spring k_roll of the rolling sds model (with rolling friction > 0)"
        ),
        "rolling_damping": Key(0.05, "N s/m", "dashpot gamma_roll of the rolling sds model"),
        "wall_restitution": Key(0.9, "", "coefficient of restitution against a wall"),
        "wall_friction": Key(0.3, "", "sliding friction coefficient against a wall"),
        "wall_rolling_friction": Key(0.0, "", "rolling friction mu_roll against a wall (0 = none)"),
    },
}

#: gas.drag: auto (happel for discs, di_felice for spheres) or a law of granwaves.gas.drag
GAS_DRAG_NAMES = ("auto", *DRAG_LAWS)

#: [gas] (issue 27, docs/gas.md): off by default; air at 20 C in cgs units
SCHEMA["gas"] = {
    "enabled": Key(False, "", "couple a 1-D gas along the axis to the grains (docs/gas.md)"),
    "viscosity": Key(1.81e-4, "g/(cm s)", "dynamic viscosity mu of the gas (air at 20 C)"),
    "density": Key(1.20e-3, "g/cm^3", "density rho_g of the gas (air at 20 C, 1 atm)"),
    "model": Key(
        "incompressible",
        "",
        "incompressible: the volume flux (1 - phi) u_g + phi u_p is uniform along the axis",
        ("incompressible",),
    ),
    "drag": Key(
        "auto",
        "",
        "interphase drag law: happel or gebart (discs as parallel cylinders in cross flow), "
        "ergun or di_felice (spheres); auto: happel in 2-d, di_felice in 3-d",
        GAS_DRAG_NAMES,
    ),
    "coupling_interval": Key(
        100,
        "steps",
        "steps between evaluations of the gas; the forces are held and applied every step "
        "(100: 5 ms at dt = 5e-5, far below the drag's relaxation time of 0.2-2 s in air; "
        "benchmarks/bench_gas.py)",
    ),
    "cell_height": Key(0.0, "cm", "height of the gas's cells along the axis; 0: run.bin_height"),
    "bottom": Key(
        "open",
        "",
        "open: the reduced pressure returns to itself (a tube open to one atmosphere at both "
        "ends, or the periodic loop); sealed: the tube drains into a vessel sealed to the gas, "
        "so no net volume crosses a section (q = 0: the gas the grains displace goes up "
        "through them; docs/gas.md)",
        ("open", "sealed"),
    ),
}

#: section -> key -> default. A key's type is its default's type (floats also accept ints).
DEFAULTS: dict[str, dict[str, Any]] = {
    section: {name: key.default for name, key in table.items()} for section, table in SCHEMA.items()
}

#: ``particles.mass`` of a scenario that does not say (the default of functions that work on
#: particles outside a scenario: the reference DEM, validation cases, the Janssen profile)
DEFAULT_MASS: str = DEFAULTS["particles"]["mass"]

#: dotted key -> allowed values, for the keys that take one of a few names.
CHOICES: dict[str, tuple[str, ...]] = {
    f"{section}.{name}": key.choices
    for section, table in SCHEMA.items()
    for name, key in table.items()
    if key.choices
}
