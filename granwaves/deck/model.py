"""The deck model: one typed description of a simulation, built once from the scenario.

:func:`build_model` turns a scenario and its packing into a :class:`DeckModel`: the
box, the discs and their atom types, the contact coefficients *as LAMMPS evaluates
them* (equal-style variables substituted with ``%.15g``), the walls and the lid, the
in-run bins, the dump, the open-bottom parking rule and the run length. Two consumers
read it: :func:`granwaves.deck.render.render` writes it as ``deck.lmp`` +
``particles.data`` (the commented templates of ``lammps_templates/``), and the numpy
engine integrates it. Nothing reads the rendered text back (``granwaves.deck.reader``
is a test oracle: ``parse(render(m))`` equals ``m``). See docs/design.md, "The LAMMPS
mapping".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from granwaves.contact import (
    ContactLaw,
    LammpsContact,
    RadiusClasses,
    class_pair_k_N,
    class_wall_k_N,
    contact_classes_summary,
    map_to_lammps,
    radius_classes,
)
from granwaves.errors import InputError
from granwaves.geometry import Geometry, particle_mass
from granwaves.material_law import HertzMindlin
from granwaves.model import ScenarioModel
from granwaves.rundir import BINS_FILE, DUMP_FILE, OUTFLOW_FILE

if TYPE_CHECKING:  # the deck reads a start's arrays; it needs no packing algorithm
    from granwaves.packing import Packing

#: Performance settings (see benchmarks/bench_deck.py for how they were chosen).
NEIGHBOR_SKIN_RADII = 0.5  # skin = this many mean radii
NEIGHBOR_EVERY = 1  # check every step: flows that accelerate (mu_wp <= 0.6) stay safe
SORT_EVERY = 0  # atom sorting off: at N ~ 1e2-1e4 in 2-d it costs more than it saves
THERMO_EVERY_MAX = 10000

#: Open bottom: parking slots are this many largest diameters apart (they touch nothing).
PARK_PITCH_DIAMETERS = 1.25
#: Open bottom: empty rows of slots between the last parked row and the box top, so
#: nothing parked reaches across the periodic seam to the hopper's bottom.
PARK_TOP_ROWS = 4

#: ``Variable::retrieve`` prints equal-style variables with this format when substituted.
LAMMPS_EQUAL_FORMAT = ".15g"
#: ``Input::substitute`` prints immediate ``$(...)`` variables with this format.
LAMMPS_IMMEDIATE_FORMAT = "%.20g"

#: ``particles.mass`` -> the ``set`` keyword giving LAMMPS the same masses (measured on
#: LAMMPS 22 Jul 2025, tests/test_mass_convention.py): ``density/disc`` sets pi r^2 rho,
#: ``density`` sets 4/3 pi r^3 rho for finite-size spheres, also with ``dimension 2``.
LAMMPS_MASS_KEYWORD = {"disc": "density/disc", "sphere": "density"}

#: the dump's columns (before ``colname``) and their ``format line``
DUMP_FORMAT = "%d %d %.10g %.10g %.1g %.8g %.8g %.1g %.8g %.8g %.8g"


def lammps_equal(value: float) -> float:
    """The double LAMMPS reads back for ``${v}`` of an equal-style variable worth ``value``."""
    return float(format(value, LAMMPS_EQUAL_FORMAT))


def lammps_number(x: float) -> float:
    """A number as the deck writes it (shortest round trip) and LAMMPS reads it back."""
    return float(repr(float(x)))


@dataclass(frozen=True)
class Box:
    """The simulation box of the data file; ``boundary`` as ``dump custom`` prints it."""

    x: tuple[float, float]
    y: tuple[float, float]
    z: tuple[float, float]  # the geometry's z_extent (2-d: a unit slab)
    boundary: str  # the geometry's dump_boundary, e.g. "ff pp pp" (boundary f p p)


@dataclass(frozen=True, eq=False)
class Particles:
    """The discs of ``particles.data`` in id order: positions, velocities, radii, types;
    ``density`` and ``mass_convention`` (``particles.mass``) give their masses."""

    x: np.ndarray
    v: np.ndarray
    radius: np.ndarray
    density: float  # disc: areal, m = density pi r^2; sphere: m = 4/3 density pi r^3
    types: np.ndarray
    ntypes: int
    mass_convention: str  # particles.mass

    @property
    def count(self) -> int:
        return len(self.radius)

    @property
    def mass(self) -> np.ndarray:
        """The masses LAMMPS sets (:data:`LAMMPS_MASS_KEYWORD`), by :func:`particle_mass`."""
        return particle_mass(self.radius, self.density, self.mass_convention)

    @property
    def set_keyword(self) -> str:
        """The deck's ``set group all <keyword> ${density}``."""
        return LAMMPS_MASS_KEYWORD[self.mass_convention]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Particles):
            return NotImplemented
        same = [np.array_equal(a, b) for a, b in zip(self._arrays(), other._arrays(), strict=True)]
        scalars = (self.density, self.ntypes, self.mass_convention)
        return all(same) and scalars == (other.density, other.ntypes, other.mass_convention)

    def _arrays(self) -> tuple[np.ndarray, ...]:
        return (self.x, self.v, self.radius, self.types)


@dataclass(frozen=True)
class Contacts:
    """Contact coefficients as LAMMPS evaluates them.

    ``pair`` / ``wall``: the single mapping at the mean radius (k_N and x_gammat read back
    with %.15g). ``pair_k_N`` (K, K) and ``wall_k_N`` (K,): radius classes, one k_N per type
    pair and per class wall fix; None for ``pair_coeff * *`` (K = 0). ``mapped_pair`` /
    ``mapped_wall`` are the exact mapping (the manifest's ``lammps_coefficients``).
    """

    pair: LammpsContact
    wall: LammpsContact
    mapped_pair: LammpsContact
    mapped_wall: LammpsContact
    pair_k_N: tuple[tuple[float, ...], ...] | None = None
    wall_k_N: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Walls:
    """``xplane lo hi`` (the periodic tube) or the hopper's two half-planes through (0, 0)
    and (width, 0) at ``half_angle`` degrees; ``lid``: the periodic hopper's block-region lid.
    ``fixes``: every wall fix as (id, atom type of its group, None = all discs)."""

    # "xplane" (the periodic tube) | "halfplanes" (bounded, inclined or open) | "cylinder"
    # (the 3-d pipe of diameter ``width``, walls_cylinder.lmp) | "cone" (the 3-d hopper of
    # opening ``width`` and ``half_angle``, walls_cone.lmp)
    style: str
    lo: float = 0.0
    hi: float = 0.0
    width: float = 0.0
    half_angle: float = 0.0
    lid: bool = False
    fixes: tuple[tuple[str, int | None], ...] = (("walls", None),)

    @property
    def force_columns(self) -> tuple[str, str]:
        """The per-atom x, y wall force as the bins and the dump name it."""
        if self.style == "xplane" and self.fixes == (("walls", None),):
            return "f_walls[2]", "f_walls[3]"
        return "v_wall_fx", "v_wall_fy"

    def planes(self) -> list[tuple[tuple[float, float], tuple[float, float], str]]:
        """(point, inward normal, name) of each wall, computed as LAMMPS does."""
        if self.style == "xplane":
            return [((self.lo, 0.0), (1.0, 0.0), "xlo"), ((self.hi, 0.0), (-1.0, 0.0), "xhi")]
        t = self.half_angle * math.pi / 180.0  # cos(v_half_angle*PI/180.0), left to right
        c, s = math.cos(t), math.sin(t)  # printed by $(...) with %.20g: exact
        return [((0.0, 0.0), (c, s), "left"), ((self.width, 0.0), (-c, s), "right")]


@dataclass(frozen=True)
class Bins:
    """``compute chunk/atom bin/1d y ORIGIN DELTA [bound y LO HI] [discard D]`` and ``fix
    ave/chunk ... norm sample ave one``; ``span / nbins`` is the bin height LAMMPS computes
    (``$(ly/v_nbins)`` or ``$(v_length/v_nbins)``)."""

    nbins: int
    span: float
    origin: str  # "lower" or a number
    bound: tuple[float, float] | None
    discard: str  # "mixed" (default), "yes", "no"
    values: tuple[str, ...]
    fix: str = "bins"
    group: str = "all"
    format: str = " %.17g"
    file: str = BINS_FILE

    @property
    def delta(self) -> float:
        """The bin height as LAMMPS substitutes the immediate variable (``%.20g``)."""
        return float(LAMMPS_IMMEDIATE_FORMAT % (self.span / self.nbins))


@dataclass(frozen=True)
class Dump:
    """``dump custom`` every ``every`` steps: columns, header names (colname), format line."""

    every: int
    columns: tuple[str, ...]
    names: tuple[str, ...]
    format: str = DUMP_FORMAT
    file: str = DUMP_FILE
    id: str = "traj"


@dataclass(frozen=True)
class Parking:
    """Open bottom (``fix park all set 1 0 region gone ...``): a disc with y <= 0 or y >=
    y_out is put at rest on slot (x0 + (k % cols) pitch, y0 + (k // cols) pitch), k = id - 1.
    The discs above ``y_out`` are the outflow (``fix outflow ... ave/time`` -> ``file``).
    ``rows`` and ``box_top`` size the lot (box top = y0 + (rows - 1 + PARK_TOP_ROWS) pitch)."""

    y_out: float
    x0: float
    y0: float
    pitch: float
    cols: int
    rows: int = 1
    box_top: float = 0.0
    outflow_fix: str = "outflow"
    outflow_values: tuple[str, ...] = ("v_n_in", "v_n_out")
    file: str = OUTFLOW_FILE
    #: 3-d: the slots of a row also run along z, ``zcols`` of them from ``z0``
    z0: float = 0.0
    zcols: int = 1

    @staticmethod
    def left_height(geom: Geometry) -> float:
        """``y_out``: a disc above it (or at y <= 0) has left the hopper (2 L)."""
        return 2.0 * geom.length

    @classmethod
    def layout(cls, geom: Geometry, packing: Packing) -> Parking:
        """``[0, L)`` the hopper, ``[L, y_out = 2L)`` free space above its open top (free
        fall over L is the fastest motion, so no disc rises that high), then the lot."""
        pitch = PARK_PITCH_DIAMETERS * 2.0 * float(packing.radius.max())
        lo, hi = geom.x_limits(geom.length)  # the top: the widest part of the hopper
        cols = max(1, int(math.floor((float(hi) - float(lo)) / pitch)))
        rows = max(1, -(-packing.count // cols))
        y_out = cls.left_height(geom)
        x0 = float(lo) + 0.5 * ((float(hi) - float(lo)) - (cols - 1) * pitch)
        y0 = y_out + pitch
        if geom.dimension == 3:  # layers of cols x cols slots over the round top
            rows = max(1, -(-packing.count // (cols * cols)))
            box_top = y0 + (rows - 1 + PARK_TOP_ROWS) * pitch
            return cls(y_out, x0, y0, pitch, cols, rows, box_top, z0=x0, zcols=cols)
        box_top = y0 + (rows - 1 + PARK_TOP_ROWS) * pitch
        return cls(y_out, x0, y0, pitch, cols, rows, box_top)


@dataclass(frozen=True)
class RunSettings:
    """Run length, time step, gravity, neighbour rule, integrator, thermo interval."""

    steps: int
    sample_every: int
    overlap_every: int  # steps between evaluations of the overlap record (granwaves.overlaps)
    dt: float
    gravity: float
    skin: float
    neigh_every: int
    integrator: str  # the scenario's run.integrator: "verlet" (fix nve) | "gear5"
    rotation: bool  # fix nve/sphere
    thermo_every: int


@dataclass(frozen=True)
class DeckModel:
    """Everything the deck asks LAMMPS to do, as one value (see the module docstring).

    ``laws`` are the scenario's (pair, wall) contact laws, ``r_mean`` its mean radius:
    the index variables of the deck (``-var kn ...``). ``classes``: radius classes (K >= 1)
    or None; ``contact_classes``: the manifest's summary of the normal-force error.
    """

    name: str
    geometry: Geometry
    box: Box
    particles: Particles
    laws: tuple[ContactLaw, ContactLaw]
    r_mean: float
    contacts: Contacts
    walls: Walls
    bins: Bins
    dump: Dump | None
    parking: Parking | None
    run: RunSettings
    classes: RadiusClasses | None = None
    contact_classes: dict = field(default_factory=dict, compare=False)
    #: contact.model = "hertz_mindlin": the material law whose words every pair_coeff and
    #: wall fix says (granwaves.material_law); None: the paper's law of ``laws``
    material: HertzMindlin | None = None
    #: the scenario the model was built from (LIGGGHTS writes its own deck language from
    #: it: its contact law needs the paper's coefficients)
    scenario: ScenarioModel | None = field(default=None, compare=False, repr=False)

    @property
    def tangential(self) -> tuple[str, str]:
        """(contact.tangential, wall.tangential): "lammps" (what the deck says) or "paper"
        (eq. eq:fshear's total-displacement law: the numpy engine only)."""
        return self.laws[0].tangential, self.laws[1].tangential


def contact_mapping(scenario: ScenarioModel) -> tuple[LammpsContact, LammpsContact]:
    """Particle-particle and particle-wall LAMMPS coefficients at the mean radius (the
    material law: its Hertz ``k_N = 4/3 E*``, exact at every radius, Mindlin's words, and in
    ``eta_n0`` the restitution, which is what hertz/material's damping argument is)."""
    r_mean = scenario.particles.radius_mean
    law = scenario.material_law
    if law is not None:
        e, mu, _ = law.side(False)
        we, wmu, _ = law.side(True)
        return (
            LammpsContact(law.k_N, e, "mindlin", 0.0, law.x_gammat, mu, r_mean / 2.0),
            LammpsContact(law.k_N, we, "mindlin", 0.0, law.x_gammat, wmu, r_mean),
        )
    pair = map_to_lammps(scenario.contact, r_ref=r_mean / 2.0)
    wall = map_to_lammps(scenario.wall, r_ref=scenario.geometry.wall_r_eff(r_mean))
    return pair, wall


def as_evaluated(c: LammpsContact) -> LammpsContact:
    """``kN`` and ``xg`` are equal-style variables of the deck, substituted with %.15g;
    ``eta_n0``, ``k_t`` and ``mu`` are index variables (shortest round trip: exact)."""
    return replace(c, k_N=lammps_equal(c.k_N), x_gammat=lammps_equal(c.x_gammat))


def _class_contacts(classes: RadiusClasses, kn: float, wall_kn: float, normal: str):
    """Per type pair and per class wall k_N: the deck's formulas of the classes' reference
    radii (index variables, exact), evaluated as LAMMPS does, read back with %.15g."""
    r = [lammps_number(x) for x in classes.r_ref]
    pair = tuple(tuple(lammps_equal(class_pair_k_N(kn, ra, rb, normal)) for rb in r) for ra in r)
    wall = tuple(lammps_equal(class_wall_k_N(wall_kn, rc, normal)) for rc in r)
    return pair, wall


def build_model(scenario: ScenarioModel, packing: Packing) -> DeckModel:
    """The deck model of ``scenario`` starting from ``packing``."""
    geom, run, c, w = scenario.geometry, scenario.run, scenario.contact, scenario.wall
    r_mean = scenario.particles.radius_mean
    k = run.radius_classes
    if k > packing.count:
        raise InputError(
            f"run.radius_classes={k} is more than the {packing.count} discs of the packing; "
            "use at most one class per disc"
        )
    classes = radius_classes(packing.radius, k) if k >= 1 else None
    summary = contact_classes_summary(packing.radius, k, r_mean, c.kn, w.kn, c.normal)
    pair, wall = contact_mapping(scenario)
    contacts = Contacts(as_evaluated(pair), as_evaluated(wall), pair, wall)
    if classes is not None:
        pk, wk = _class_contacts(classes, lammps_number(c.kn), lammps_number(w.kn), c.normal)
        contacts = replace(contacts, pair_k_N=pk, wall_k_N=wk)
    tube = geom.plane_walls  # a periodic tube: xplane walls, the box's bins
    parking = None if geom.periodic else Parking.layout(geom, packing)
    nbins = scenario.nbins
    fixes: tuple[tuple[str, int | None], ...] = (("walls", None),)
    if classes is not None:
        fixes = tuple((f"walls_{t}", t) for t in range(1, classes.k + 1))
    if geom.dimension == 3:  # a round wall: the pipe's region cylinder, the cone's cone
        angle = lammps_number(geom.half_angle_deg)
        walls = Walls(geom.wall_style, width=lammps_number(geom.width), half_angle=angle)
        walls = replace(walls, fixes=fixes)
        tube = angle == 0  # the pipe: the box's bins (the tube's); the cone: [0, L)
        length = lammps_number(geom.length)
        bins = Bins(nbins, length, "0.0", (0.0, length), "yes", ("vy", "v_wall_fy", "mass"))
        if tube:
            bins = Bins(nbins, 0.0, "lower", None, "mixed", ("vy", "v_wall_fy", "mass"))
    elif tube:
        walls = Walls("xplane", lo=0.0, hi=lammps_number(geom.width), fixes=fixes)
        bins = Bins(nbins, 0.0, "lower", None, "mixed", ("vy", walls.force_columns[1], "mass"))
    else:
        walls = Walls(
            "halfplanes",
            width=lammps_number(geom.width),
            half_angle=lammps_number(geom.half_angle_deg),
            lid=geom.has_lid,
            fixes=fixes,
        )
        length = lammps_number(geom.length)
        bins = Bins(nbins, length, "0.0", (0.0, length), "yes", ("vy", "v_wall_fy", "mass"))
    types = np.ones(packing.count, dtype=np.int64) if classes is None else classes.types
    box = data_box(packing, geom, None if parking is None else parking.box_top)
    if tube:  # $(ly/v_nbins): the box's y extent
        bins = replace(bins, span=box.y[1] - box.y[0])
    stress = run.dump_stress  # issue 26: the pair virial for the coarse-grained stress
    layout = dump_layout(walls, stress)
    fmt = dump_format(stress, geom.dimension)
    dump = Dump(run.sample_every, *layout, fmt) if run.dump else None
    settings = RunSettings(
        steps=int(run.steps),
        sample_every=int(run.sample_every),
        overlap_every=int(run.overlap_every or run.sample_every),
        dt=lammps_number(run.dt),
        gravity=lammps_number(run.gravity),
        skin=lammps_number(NEIGHBOR_SKIN_RADII * r_mean),
        neigh_every=NEIGHBOR_EVERY,
        integrator=run.integrator,
        rotation=scenario.rotates,  # the material law rotates
        thermo_every=min(THERMO_EVERY_MAX, max(1, run.steps)),
    )
    particles = Particles(
        packing.x,
        packing.v,
        packing.radius,
        packing.density,
        types,
        1 if classes is None else classes.k,
        packing.mass_convention,
    )
    return DeckModel(
        name=f"scenario  N={packing.count}",  # (two spaces: the decks' header as it was)
        geometry=geom,
        box=box,
        particles=particles,
        laws=(c, w),
        r_mean=r_mean,
        contacts=contacts,
        walls=walls,
        bins=bins,
        dump=dump,
        parking=parking,
        run=settings,
        classes=classes,
        contact_classes=summary,
        material=scenario.material_law,
        scenario=scenario,
    )


def dump_layout(walls: Walls, stress: bool = False) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The dump's columns and the names its header gives them (``dump_modify colname``):
    docs/design.md's columns, the wall force as the walls name it; ``stress``
    (``run.dump_stress``): then the per-disc pair virial :data:`PAIR_VIRIAL_COLUMNS`."""
    fx, fy = walls.force_columns
    columns = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", fx, fy)
    names = columns if fx.startswith("f_") else (*columns[:-2], "wall_fx", "wall_fy")
    if stress:
        return (*columns, *PAIR_VIRIAL_COLUMNS), (*names, *PAIR_VIRIAL_COLUMNS)
    return columns, names


#: ``run.dump_stress``: flow.lmp's ``compute pair_virial all stress/atom NULL pair``, xx yy xy
#: (LAMMPS's sign: minus the virial sum_j r_ij F_ij / 2; dyn cm, cgs with dimension 2)
PAIR_VIRIAL_COLUMNS = ("c_pair_virial[1]", "c_pair_virial[2]", "c_pair_virial[4]")


#: the 3-d dump's ``format line``: z to 10 digits and vz to 8, as x, y and vx, vy
DUMP_FORMAT_3D = "%d %d %.10g %.10g %.10g %.8g %.8g %.8g %.8g %.8g %.8g"


def dump_format(stress: bool = False, dimension: int = 2) -> str:
    """The dump's ``format line``: :data:`DUMP_FORMAT` (2-d: z = vz = 0 to one digit) or
    :data:`DUMP_FORMAT_3D`, and the virial to 10 digits."""
    line = DUMP_FORMAT if dimension == 2 else DUMP_FORMAT_3D
    return line + " %.10g" * len(PAIR_VIRIAL_COLUMNS) if stress else line


def data_box(packing: Packing, geom: Geometry, y_high: float | None = None) -> Box:
    """The data file's box: x padded beyond the walls (a disc that crossed a wall is caught
    by the walls' force rather than lost at once); y is [0, L) periodic, or [0, ``y_high``)
    for an open bottom (room for the parked discs). Values as the data file writes them."""
    lo, hi = geom.x_extent()
    pad = max(4.0 * float(packing.radius.max()), 0.1 * (hi - lo))
    top = geom.length if y_high is None else y_high
    x = (lammps_number(lo - pad), lammps_number(hi + pad))
    z = geom.z_extent if geom.dimension == 2 else x  # 3-d: round about x = z
    return Box(x, (0.0, lammps_number(top)), z, geom.dump_boundary)
