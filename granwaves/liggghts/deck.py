"""Scenario -> LIGGGHTS deck (``deck.lmp``) and data file (``particles.data``).

:func:`render_liggghts_deck` takes the scenario model and the
packing and returns the files; templates are in ``liggghts_templates/``. Types
1..K are the discs' radius classes (``run.radius_classes``, K = 0: one type at the
mean radius), type K+1 the wall material; every type pair gets its own mapped
hertz/stiffness values (:mod:`granwaves.liggghts.mapping`).

Tubes use ``tube.lmp`` (primitive xplane walls); hoppers use ``hopper.lmp`` with the
inclined walls (and a periodic hopper's lid) as STL meshes written next to the deck
(:mod:`granwaves.liggghts.meshes`). An open bottom parks the discs that left, as the
LAMMPS deck does, but every ``park_every`` steps (``run ... every``; LIGGGHTS 3.8
has no ``fix set``): see :func:`park_every` and ``liggghts_templates/open_bottom.lmp``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from granwaves import templates
from granwaves.contact import radius_classes
from granwaves.deck import (
    NEIGHBOR_SKIN_RADII,
    PARK_TOP_ROWS,
    THERMO_EVERY_MAX,
    Parking,
    build_model,
    data_file_text,
)
from granwaves.deck.model import DUMP_FORMAT as DUMP_FORMAT_2D
from granwaves.deck.model import DUMP_FORMAT_3D
from granwaves.errors import InputError
from granwaves.geometry import Geometry, particle_mass
from granwaves.liggghts.mapping import LiggghtsPair, map_contact, reference_speed
from granwaves.liggghts.meshes import hopper_meshes
from granwaves.model import RunParameters, ScenarioModel
from granwaves.packing import Packing
from granwaves.rundir import atomic_write_text


def check_supported(scenario: ScenarioModel) -> None:
    """InputError, naming the key, for what the LIGGGHTS decks cannot do."""
    integrator = scenario.run.integrator
    if integrator != "verlet":
        raise InputError(
            f"run.integrator = {integrator!r} is not available with the liggghts engine: "
            "LIGGGHTS integrates with fix nve (velocity Verlet); the paper's Gear "
            "predictor-corrector runs with --engine numpy"
        )
    geom, mass = scenario.geometry, scenario.particles.mass
    if geom.dimension == 2 and mass != "disc":
        raise InputError(
            f"particles.mass = {mass!r} is not available with the liggghts engine in 2-d: "
            "LIGGGHTS with dimension 2 gives discs the disc mass rho pi r^2; use "
            'particles.mass = "disc" or --engine lammps'
        )
    if geom.dimension == 3 and not geom.periodic:
        raise InputError(
            'geometry.boundary = "open" with geometry.dimension = 3 is not available with the '
            "liggghts engine (the LIGGGHTS pipe deck is periodic along its axis); use "
            'geometry.boundary = "periodic"'
        )
    for part in ("contact", "wall"):
        law = getattr(scenario, part)
        if law.gamma_n < 0 or law.kn <= 0:
            raise InputError(f"{part}.kn must be > 0 and {part}.gamma_n >= 0 for LIGGGHTS")


#: the data file's z box, and the z box of a deck with mesh walls: with a thin box
#: LIGGGHTS 3.8 stops at "assertion failed (./src/region_neighbor_list_I.h:165)" when
#: it builds the particle-mesh neighbour list. Measured: L = 5 fails at z in
#: [-0.5, 0.5] and runs at [-2, 2]; L = 15 fails at [-3, 3] and runs at [-4, 4]. The
#: decks use a z box as thick as the box's largest extent (at least [-2, 2]); it
#: costs ~10 % (L = 15: 0.37 s at [-4, 4], 0.40 s at [-7.5, 7.5] for 5000 steps).
Z_BOX_DATA = "-0.5 0.5"
Z_HALF_MIN = 2.0
#: integrate.lmp's plane constraint per dimension: discs stay in z = 0; spheres move in 3-d
PLANAR = {
    2: "fix             plane all enforce2d",
    3: "# 3-d: spheres move in x, y and z (no fix enforce2d)",
}
#: the dump's format per dimension, the LAMMPS decks': 2-d z = vz = 0 to one digit, 3-d z
#: and vz as x and vx
DUMP_FORMAT = {2: DUMP_FORMAT_2D, 3: DUMP_FORMAT_3D}
#: thermo lines per run (at most every THERMO_EVERY_MAX steps): the engine's progress
PROGRESS_LINES = 20
#: open bottom: park at most this many steps apart (a leaving disc falls freely in between)
PARK_EVERY_MAX = 10


def park_every(run: RunParameters, fall_room: float, length: float) -> int:
    """Steps between parkings of an open bottom: the largest divisor of both
    ``run.steps`` and ``run.sample_every`` (so every sample sees parked discs at the
    same phase), at most :data:`PARK_EVERY_MAX`, such that a disc falling at twice
    the free-fall speed over the hopper, 2 sqrt(2 g L), travels less than half of
    ``fall_room`` (the empty band at the box top it wraps into) between parkings."""
    v_max = 2.0 * (2.0 * float(run.gravity) * length) ** 0.5
    g = np.gcd(int(run.steps), int(run.sample_every)) if run.steps else 1
    for m in range(min(PARK_EVERY_MAX, int(g)), 0, -1):
        if g % m == 0 and v_max * m * float(run.dt) < 0.5 * fall_room:
            return m
    return 1


@dataclass(frozen=True)
class LiggghtsDeck:
    """A rendered LIGGGHTS deck: the files, the mapping per type pair, the bins."""

    input_text: str
    data_text: str
    pairs: dict[str, LiggghtsPair]
    nbins: int
    bin_dy: float
    extra_files: dict[str, str] = field(default_factory=dict)

    def write(self, directory: str | Path) -> None:
        directory = Path(directory)
        atomic_write_text(directory / "particles.data", self.data_text)
        atomic_write_text(directory / "deck.lmp", self.input_text)
        for name, text in self.extra_files.items():
            atomic_write_text(directory / name, text)

    def coefficients(self) -> dict:
        """The manifest's record: hertz/stiffness values per type pair."""
        return {k: v.as_dict() for k, v in self.pairs.items()}


def _read(name: str) -> str:
    return (templates.liggghts_template_dir() / name).read_text()


def _fill(name: str, values: dict) -> str:
    lines = _read(name).splitlines(keepends=True)
    text = "".join(ln for ln in lines if not ln.startswith("##"))
    return templates.DeckTemplate(text).substitute({k: str(v) for k, v in values.items()})


def type_pair_mapping(
    scenario: ScenarioModel, type_radii: np.ndarray
) -> dict[tuple[int, int], LiggghtsPair]:
    """Mapped values for every (i, j) of types 1..K (discs) and K+1 (wall)."""
    p, run = scenario.particles, scenario.run
    v_ref = reference_speed(run.gravity, p.radius_mean, "pair")
    v_wall = reference_speed(run.gravity, p.radius_mean, "wall")
    k = len(type_radii)
    out: dict[tuple[int, int], LiggghtsPair] = {}
    for a in range(k):
        # LIGGGHTS with dimension 2 sets m = density pi r^2, with dimension 3 the
        # sphere's 4/3 pi r^3 density (checked): particles.mass as check_supported allows
        ra = float(type_radii[a])
        ma = float(particle_mass(ra, p.density, p.mass))
        for b in range(a, k):
            rb = float(type_radii[b])
            mb = float(particle_mass(rb, p.density, p.mass))
            pair = map_contact(scenario.contact, ra * rb / (ra + rb), ma * mb / (ma + mb), v_ref)
            out[(a + 1, b + 1)] = pair
        out[(a + 1, k + 1)] = map_contact(scenario.wall, ra, ma, v_wall)
    return out


def _matrix(pairs: dict[tuple[int, int], LiggghtsPair], n: int, attr: str) -> str:
    """n x n row-major values; the wall-wall entry (unused) repeats the last wall one."""
    vals = []
    for i in range(1, n + 1):
        for j in range(1, n + 1):
            key = (min(i, j), max(i, j))
            if key == (n, n):
                key = (n - 1, n)
            vals.append(repr(float(getattr(pairs[key], attr))))
    return " ".join(vals)


def render_liggghts_deck(scenario: ScenarioModel, packing: Packing) -> LiggghtsDeck:
    """Render ``deck.lmp`` and ``particles.data`` for ``scenario`` from ``packing``."""
    check_supported(scenario)
    geom, run, p = scenario.geometry, scenario.run, scenario.particles
    k = int(run.radius_classes)
    if k > packing.count:
        raise InputError(f"run.radius_classes={k} is more than the {packing.count} discs")
    classes = radius_classes(packing.radius, k) if k >= 1 else None
    radii = np.asarray(classes.r_ref if classes else (p.radius_mean,), dtype=float)
    ndisc = len(radii)
    ntypes = ndisc + 1
    pairs = type_pair_mapping(scenario, radii)
    edges = geom.bin_edges(run.bin_height)
    nbins = len(edges) - 1
    notes = [
        f"#   type {t + 1}: reference radius {radii[t]:.6g} cm"
        + (f" ({classes.counts[t]} discs)" if classes else " (all discs)")
        for t in range(ndisc)
    ]
    any_pair = pairs[(1, 1)]
    contact = _fill(
        "contact.lmp",
        {
            "v_ref": f"{any_pair.v_ref:.6g}",
            "v_wall": f"{pairs[(1, ntypes)].v_ref:.6g}",
            "wall_type": ntypes,
            "type_notes": "\n".join(notes),
            "ntypes": ntypes,
            "kn_matrix": _matrix(pairs, ntypes, "k_n"),
            "kt_matrix": _matrix(pairs, ntypes, "k_t"),
            "gn_matrix": _matrix(pairs, ntypes, "gamma_n"),
            "gt_matrix": _matrix(pairs, ntypes, "gamma_t"),
            "cof_matrix": _matrix(pairs, ntypes, "cof"),
            "tangential_pair": any_pair.tangential,
        },
    ).rstrip()
    tube = geom.plane_walls  # a periodic tube: primitive xplane walls (tube.lmp)
    park = None if geom.periodic else Parking.layout(geom, packing)
    outflow, run_block = "", "run             ${steps}"
    if park is not None:
        m = park_every(run, PARK_TOP_ROWS * park.pitch, geom.length)
        outflow = _fill(
            "open_bottom.lmp",
            {
                "y_out": repr(park.y_out),
                "park_x0": repr(park.x0),
                "park_y0": repr(park.y0),
                "park_pitch": repr(park.pitch),
                "park_cols": park.cols,
                "park_every": m,
            },
        ).rstrip()
        run_block = (
            "run             ${steps} pre no post no every ${park_every} &\n"
            '                "set region gone x v_slot_x y v_slot_y vx 0.0 vy 0.0"'
        )
    integration = _fill(
        "integrate.lmp",
        {
            "integrator": "nve/sphere" if run.rotation else "nve",
            "outflow_block": outflow,
            "thermo_every": min(THERMO_EVERY_MAX, max(1, run.steps // PROGRESS_LINES)),
            "run_block": run_block,
            "planar": PLANAR[geom.dimension],
            "dump_format": DUMP_FORMAT[geom.dimension],
        },
    ).rstrip()
    values = {
        "header": f"scenario  N={packing.count}",  # (two spaces: the decks' header as it was)
        "datafile": "particles.data",
        "steps": run.steps,
        "dt": repr(float(run.dt)),
        "gravity": repr(float(run.gravity)),
        "sample_every": run.sample_every,
        "bin_dy": repr(float(edges[1] - edges[0])),
        "dump_every": run.sample_every if run.dump else 0,
        "width": repr(float(geom.width)),
        "skin": repr(NEIGHBOR_SKIN_RADII * p.radius_mean),
        "ndisc_types": ndisc,
        "wall_type": ntypes,
        "tangential_wall": pairs[(1, ntypes)].tangential,
        "contact_block": contact,
        "integration_block": integration,
    }
    # the LAMMPS model's data file (same box, discs, classes as types), with one more
    # atom type: the walls' (LIGGGHTS gives walls a type of their own)
    model = build_model(scenario, packing)
    data = data_file_text(replace(model, particles=replace(model.particles, ntypes=ntypes)))
    if not tube and geom.dimension == 2:
        data = data.replace(f"{Z_BOX_DATA} zlo zhi", f"{_mesh_z_box(data)} zlo zhi")
    named = {f"{a}-{b}": v for (a, b), v in pairs.items()}
    bin_dy = float(edges[1] - edges[0])
    if tube:
        return LiggghtsDeck(_fill("tube.lmp", values), data, named, nbins, bin_dy)
    if geom.dimension == 3:  # the pipe: a primitive ycylinder (pipe.lmp)
        values["diameter"] = values.pop("width")
        return LiggghtsDeck(_fill("pipe.lmp", values), data, named, nbins, bin_dy)
    meshes = _meshes(geom, data)
    ids = [name.removesuffix(".stl") for name in meshes]
    values.update(
        length=repr(float(geom.length)),
        half_angle=repr(float(geom.half_angle_deg)),
        wall_span="0 <= y <= L",
        mesh_block="\n".join(
            f"fix             {i} all mesh/surface file {i}.stl type {ntypes}" for i in ids
        ),
        n_meshes=len(ids),
        mesh_ids=" ".join(ids),
    )
    text = _fill("hopper.lmp", values)
    return LiggghtsDeck(text, data, named, nbins, bin_dy, meshes)


def _box(data_text: str, axis: str) -> tuple[float, float]:
    line = next(ln for ln in data_text.splitlines() if ln.endswith(f"{axis}lo {axis}hi"))
    lo, hi = line.split()[:2]
    return float(lo), float(hi)


def _mesh_z_box(data_text: str) -> str:
    """``zlo zhi`` of a deck with mesh walls: see :data:`Z_BOX_DATA`."""
    extent = max(b - a for a, b in (_box(data_text, "x"), _box(data_text, "y")))
    half = max(Z_HALF_MIN, 0.5 * extent)
    return f"{-half!r} {half!r}"


def _meshes(geom: Geometry, data_text: str) -> dict[str, str]:
    """The STL walls (and lid) for the box of ``data_text``."""
    xlo, xhi = _box(data_text, "x")
    # the walls end at y = 0: mesh nodes outside the periodic box would be wrapped
    # to its top (LIGGGHTS: "elements will be deleted or wrapped around")
    return hopper_meshes(geom, 0.0, geom.length, (xlo, xhi))
