"""Deck model -> LAMMPS deck (``deck.lmp``) and data file (``particles.data``).

:func:`render` fills a template from ``lammps_templates/`` with the model's values as
LAMMPS index variables, so ``lmp -in deck.lmp -var gamma_n 1000`` works on a cluster
without Python. The contact law is mapped as in :mod:`granwaves.contact`
(docs/design.md, "The LAMMPS mapping").

Recipes (``lammps_templates/``): ``flow.lmp`` is the skeleton of every deck; the
geometry names its space (``plane.lmp``: dimension, boundary, the 2-d-only commands) and
its walls' recipe, ``walls_tube.lmp`` (``fix wall/gran xplane``) or ``walls_hopper.lmp``
(hoppers of any theta, periodic or open, and open tubes: two ``region plane``
half-planes under ``fix wall/gran/region``, the periodic hopper's lid, the open bottom's
parking), which fill its geometry places; ``contact.lmp`` names the contact model once
(its ``[model]`` section) and holds the classes: K = 0 is one class holding every disc
at the mean mapping, K >= 1 radius classes (:func:`granwaves.contact.radius_classes`)
one atom type per class, one ``pair_coeff a b`` per type pair (k_N computed inside
LAMMPS from the classes' reference radii, so ``-var kn`` rescales them) and one wall fix
per class, whose per-atom forces are summed into ``v_wall_fx`` / ``v_wall_fy``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from granwaves import templates
from granwaves.contact import LammpsContact, RadiusClasses
from granwaves.deck.material import integration_title, integrator, material_block
from granwaves.deck.model import SORT_EVERY, DeckModel, Dump, build_model, dump_layout
from granwaves.model import ScenarioModel
from granwaves.normal_law import NormalLaw, normal_law
from granwaves.rundir import DATA_FILE, DECK_FILE, atomic_write_text

if TYPE_CHECKING:  # the deck reads a start's arrays; it needs no packing algorithm
    from granwaves.packing import Packing

#: ``particles.mass`` -> how the deck's comments and the data file's title say it
MASS_NOTE = {"disc": "density*pi*r^2", "sphere": "4/3*density*pi*r^3"}
DENSITY_COMMENT = {
    "disc": "areal density: mass = density*pi*r^2",
    "sphere": "volume density: mass = 4/3*density*pi*r^3",
}
MASS_COMMENT = {
    "disc": "2-d discs: m = density*pi*r^2",
    "sphere": "spheres, also in 2-d: m = 4/3*density*pi*r^3",
}


@dataclass(frozen=True)
class Deck:
    """A rendered deck: input text and data-file text of ``model``.

    ``pair`` and ``wall`` are the single mapping at the mean radius (with K >= 1 radius
    classes their tangential and damping words still hold; k_N is per class, in
    ``classes``); ``contact_classes`` is the manifest's summary of the normal-force
    error (:func:`granwaves.contact.contact_classes_summary`).
    """

    input_text: str
    data_text: str
    model: DeckModel

    @property
    def pair(self) -> LammpsContact:
        return self.model.contacts.mapped_pair

    @property
    def wall(self) -> LammpsContact:
        return self.model.contacts.mapped_wall

    @property
    def nbins(self) -> int:
        return self.model.bins.nbins

    @property
    def classes(self) -> RadiusClasses | None:
        return self.model.classes

    @property
    def contact_classes(self) -> dict:
        return self.model.contact_classes

    def write(self, directory: str | Path) -> None:
        directory = Path(directory)
        atomic_write_text(directory / DATA_FILE, self.data_text)
        atomic_write_text(directory / DECK_FILE, self.input_text)


def build_deck(scenario: ScenarioModel, packing: Packing) -> Deck:
    """Build the deck model of ``scenario`` starting from ``packing`` and render it."""
    return render(build_model(scenario, packing))


@dataclass(frozen=True)
class ContactClass:
    """One class of contact.lmp: its atom types, group, wall-fix suffix and k_N variables.
    K = 0 is one class holding every disc at the mean mapping."""

    group: str  # "all" or "class_c"
    suffix: str  # wall fix ids walls<suffix>, lid_left<suffix>, ...
    wall_k_N: str  # the equal-style variable of its wall k_N


def contact_classes(model: DeckModel) -> list[ContactClass]:
    """The classes of ``model`` as the deck names them."""
    if model.classes is None:
        return [ContactClass("all", "", "kN_wall")]
    return [
        ContactClass(f"class_{c}", f"_{c}", f"kN_wall_{c}") for c in range(1, model.classes.k + 1)
    ]


def contact_model(law: NormalLaw, k_N: str, eta_n0: str, tangential: str) -> str:
    """The contact model words of contact.lmp ``[model]``: named once, used everywhere."""
    values = {"normal": law.lammps_word, "k_N": k_N, "eta_n0": eta_n0, "tangential": tangential}
    return templates.section("contact.lmp", "model", values)


def deck_law(model: DeckModel) -> NormalLaw:
    """The normal law of the deck (contact.normal: discs and walls alike)."""
    return normal_law(model.laws[0].normal)


def _pct(x: float) -> str:
    return f"{100.0 * x:.3g} %"


def contact_block(model: DeckModel, classes: list[ContactClass]) -> str:
    """contact.lmp ``[contact]``: tangential words, the classes, one pair_coeff per pair
    (``[material]`` for the Hertz-Mindlin law: :func:`granwaves.deck.material.material_block`)."""
    if model.material is not None:
        return material_block(model)
    summary = model.contact_classes
    errors = {
        "pair_error": _pct(summary["largest_pair_error"]),
        "wall_error": _pct(summary["largest_wall_error"]),
    }
    law = deck_law(model)
    pair_model = {"eta_n0": "${gamma_n}", "tangential": "${tang_pp}"}
    rc = model.classes
    if rc is None:
        mapping = templates.section("contact.lmp", "mapping_mean", errors)
        k_N_mean = {
            "kN_pp": law.k_N_formula("${kn}", "${r_ref_pp}"),
            "kN_wall": law.k_N_formula("${wall_kn}", "${r_ref_wall}"),
        }
        per_class = [templates.section("contact.lmp", "mean", k_N_mean)]
        k_N = contact_model(law, "${kN_pp}", **pair_model)
        pairs = [templates.section("contact.lmp", "pair_coeff", {"a": "*", "b": "*", "model": k_N})]
    else:
        mean = summary["mean_mapping"]
        mapping = templates.section(
            "contact.lmp",
            "mapping_classes",
            {
                **errors,
                "nclasses": rc.k,
                "mean_pair_error": _pct(mean["largest_pair_error"]),
                "mean_wall_error": _pct(mean["largest_wall_error"]),
            },
        )
        per_class = [
            templates.section(
                "contact.lmp",
                "class",
                {
                    "c": c + 1,
                    "r_ref": _num(rc.r_ref[c]),
                    "count": rc.counts[c],
                    "lower": f"{rc.lower[c]:.6g}",
                    "upper": f"{rc.upper[c]:.6g}",
                    "kN_wall": law.k_N_formula("${wall_kn}", f"${{r_class_{c + 1}}}"),
                },
            )
            for c in range(rc.k)
        ]
        pairs = []
        for a in range(1, rc.k + 1):
            for b in range(a, rc.k + 1):
                ra, rb = f"${{r_class_{a}}}", f"${{r_class_{b}}}"
                r_ab = law.k_N_formula("${kn}", f"{ra}*{rb}/({ra}+{rb})")
                pairs.append(
                    templates.section("contact.lmp", "pair_k_N", {"a": a, "b": b, "kN": r_ab})
                )
                k_N = contact_model(law, f"${{kN_{a}_{b}}}", **pair_model)
                values = {"a": a, "b": b, "model": k_N}
                pairs.append(templates.section("contact.lmp", "pair_coeff", values))
    return templates.section(
        "contact.lmp",
        "contact",
        {
            "normal_law": templates.section("contact.lmp", f"normal_{law.name}"),
            "mapping": mapping,
            "classes": "\n".join(per_class),
            "pair_coeffs": "\n".join(pairs),
        },
    )


def _wall_model(model: DeckModel, cls: ContactClass) -> str:
    if model.material is not None:  # Hertz-Mindlin: the walls are of the grains' material
        return model.material.lammps_args(wall=True)
    law = deck_law(model)
    return contact_model(law, f"${{{cls.wall_k_N}}}", "${wall_gamma_n}", "${tang_wall}")


def _sum(classes: list[ContactClass], column: int, fixes: tuple[str, ...]) -> str:
    """The per-atom wall force: the sum of the class fixes' column ``column``."""
    return "+".join(f"f_{f}{c.suffix}[{column}]" for c in classes for f in fixes)


def geometry_values(model: DeckModel, classes: list[ContactClass]) -> dict[str, str]:
    """The places of flow.lmp that the geometry's recipe (``Geometry.wall_template``) fills.

    The recipe says what it needs by its sections: every recipe has ``walls`` (given the
    class fixes and the per-atom wall force summed over them, one ``sum_f<axis>`` per
    coordinate of the geometry); a ``sums`` section is used only when the force is not a
    single fix's own array (the periodic tube); an ``outflow`` section marks the recipe of
    a bounded geometry with an open bottom (the hopper's, the cone's): its parking
    parameters and the lines it adds to the system, the boundary and the thermo output,
    and, with a ``lid_fix`` section, the lid's fixes (the ids that section names) whose
    forces join the sums (the periodic 2-d hopper)."""
    geom, recipe = model.geometry, model.geometry.wall_template
    sections = templates.sections(recipe)
    numbers = {name: _num(value) for name, value in geom.deck_parameters().items()}

    def part(name: str, values: dict | None = None) -> str:
        return templates.section(recipe, name, values)

    def sums_of(fixes: tuple[str, ...], prefix: str) -> dict[str, str]:
        axes = enumerate(geom.coordinates, start=2)  # f_<fix>[1] is the contact flag
        return {f"{prefix}_f{a}": _sum(classes, k, fixes) for k, a in axes}

    fixes = "\n".join(
        part("fix", {"fix": f"walls{c.suffix}", "group": c.group, "model": _wall_model(model, c)})
        for c in classes
    )
    fx, fy = model.walls.force_columns
    sums = sums_of(("walls",), "sum")
    walls_values = {"fixes": fixes, **sums}
    if "sums" in sections:
        walls_values["sums"] = "" if fx.startswith("f_") else part("sums", sums)
    values = {
        "title": part("title"),
        "axes": part("axes"),
        "bins": part("bins"),
        "wall_force_extremes": part("wall_force_extremes", {"fx": fx}).rstrip("\n"),
        "wall_fy": fy,
        "wall_columns_note": (
            "f_walls[2..3] = wall force on each disc"
            if fx.startswith("f_")
            else "wall_fx, wall_fy = wall force on each disc"
        ),
    }
    if "outflow" not in sections:  # walls only: the periodic tube, the pipe
        values.update(
            parameters=part("parameters", numbers),
            system_note="",
            walls=part("walls", walls_values).rstrip("\n"),
            boundary="",
            outflow="",
            thermo="",
        )
        return values
    park = model.parking
    if park is None:
        extra = {"y_out": _num(geom.length), "park_x0": "0.0", "park_y0": "0.0"}
        extra.update(park_pitch="0.0", park_cols=1, park_z0="0.0", park_zcols=1)
    else:
        extra = {"y_out": _num(park.y_out), "park_x0": _num(park.x0)}
        extra.update(park_y0=_num(park.y0), park_pitch=_num(park.pitch), park_cols=park.cols)
        extra.update(park_z0=_num(park.z0), park_zcols=park.zcols)
    extra.update(numbers, open=0 if park is None else 1)
    if "lid_fix" in sections:  # the periodic 2-d hopper's lid over its shoulders
        lid = ("walls", *re.findall(r"\bfix (\w+)@\{suffix\}", sections["lid_fix"]))
        lid_fixes = "\n".join(
            part("lid_fix", {"suffix": c.suffix, "group": c.group, "model": _wall_model(model, c)})
            for c in classes
        )
        walls_values.update(lid_fixes=lid_fixes, **sums_of(lid, "lid_sum"))
    values.update(
        parameters=part("parameters", extra),
        system_note=sections["system"],
        walls=part("walls", walls_values),
        boundary=sections["boundary"],
        outflow=sections["outflow"],
        thermo="v_n_in ",
    )
    return values


def space_values(model: DeckModel) -> dict[str, object]:
    """The places of flow.lmp that the geometry's dimension fills (its space template:
    ``plane.lmp`` in 2-d, ``space3d.lmp`` in 3-d): ``dimension``, the ``boundary`` line,
    the 2-d-only commands, the grid of MPI ranks (3-d: along the axis), the largest
    eigenvalue of the pair virial (the overlap record)."""
    geom = model.geometry
    flags = {"flags": geom.lammps_boundary}
    denominator = deck_law(model).overlap_denominator(
        "${kN_pair_min}", "radius*${r_min}/(radius+${r_min})", "(radius+${r_min})"
    )
    processors = templates.section(geom.space_template, "processors")
    return {
        "dimension": geom.dimension,
        "space_boundary": templates.section(geom.space_template, "boundary", flags),
        "space_processors": processors + "\n" if processors else "",  # 3-d: along the axis
        "space_planar": templates.section(geom.space_template, "planar"),
        "space_overlap": templates.section(
            geom.space_template, "overlap", {"ov_denominator": denominator}
        ),
    }


def render(model: DeckModel) -> Deck:
    """``deck.lmp`` (flow.lmp + the geometry's recipe + contact.lmp) and ``particles.data``."""
    pair_law, wall_law = model.laws
    run = model.run
    classes = contact_classes(model)
    dump = model.dump or Dump(0, *dump_layout(model.walls))
    columns, names = dump.columns, dump.names
    colnames = "".join(f" colname {c} {n}" for c, n in zip(columns, names, strict=True) if c != n)
    values = {
        "header": model.name,
        "datafile": DATA_FILE,
        "density": _num(model.particles.density),
        "density_comment": DENSITY_COMMENT[model.particles.mass_convention],
        "mass_keyword": model.particles.set_keyword,
        "mass_comment": MASS_COMMENT[model.particles.mass_convention],
        "steps": run.steps,
        "dt": _num(run.dt),
        "gravity": _num(run.gravity),
        "sample_every": run.sample_every,
        "overlap_every": run.overlap_every,
        "overlap_repeat": run.sample_every // run.overlap_every,
        "nbins": model.bins.nbins,
        "dump_every": 0 if model.dump is None else model.dump.every,
        "kn": _num(pair_law.kn),
        "kt": _num(pair_law.kt),
        "gamma_n": _num(pair_law.gamma_n),
        "gamma_t": _num(pair_law.gamma_t),
        "mu": _num(pair_law.mu),
        "wall_kn": _num(wall_law.kn),
        "wall_kt": _num(wall_law.kt),
        "wall_gamma_n": _num(wall_law.gamma_n),
        "wall_gamma_t": _num(wall_law.gamma_t),
        "wall_mu": _num(wall_law.mu),
        "r_ref_pp": _num(model.contacts.mapped_pair.r_ref),
        "r_ref_wall": _num(model.contacts.mapped_wall.r_ref),
        "r_min": _num(float(model.particles.radius.min())),
        "kN_pair_min": _num(_k_N_min(model)),
        "elastic_formula": deck_law(model).elastic_formula,
        "ov_inequality": deck_law(model).ov_inequality,
        "pair_sampled": "",  # PAIR_SAMPLED perturbs frictional runs (see its comment)
        "pair_sampled_column": "",
        "skin": _num(run.skin),
        "neigh_every": run.neigh_every,
        "sort_every": SORT_EVERY,
        "integrator": integrator(model),
        "integration_title": integration_title(model),
        "thermo_every": run.thermo_every,
        "contact": contact_block(model, classes),
        "dump_columns": " ".join(columns),
        "dump_colnames": colnames,
        "dump_format": dump.format,
        **geometry_values(model, classes),
        **space_values(model),
    }
    text = templates.render("flow.lmp", values)
    return Deck(text, data_file_text(model), model)


#: flow.lmp's sampled pair force (granwaves.overlaps): left out of every deck, because
#: compute pair/local changes the trajectories of frictional runs at round-off (granwaves
#: validate's many_body_friction, the classes open hopper's hash); runs that have it
#: (made before) are still read
PAIR_SAMPLED = (
    "compute         pair_contacts all pair/local force cutoff radius\n"
    "compute         pair_fmax all reduce max c_pair_contacts inputs local"
)


def _k_N_min(model: DeckModel) -> float:
    """The smallest pair k_N of the deck (radius classes: of its table), for the overlap
    record of flow.lmp (granwaves.overlaps)."""
    c = model.contacts
    return float(c.pair.k_N if c.pair_k_N is None else min(min(row) for row in c.pair_k_N))


def _num(x: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(x))


def _xyz(vector) -> str:
    """Three components as the data file writes them; a 2-d vector's z is 0.0."""
    return " ".join([_num(c) for c in vector] + ["0.0"] * (3 - len(vector)))


def data_file_text(model: DeckModel) -> str:
    """LAMMPS data file, ``atom_style sphere``: id type diameter density x y z + velocities,
    the box of ``model.box`` (:func:`granwaves.deck.model.data_box`)."""
    p, box = model.particles, model.box
    what = templates.section(model.geometry.space_template, "particles")
    lines = [
        f"granwaves particles ({what}; mass set in the deck as {MASS_NOTE[p.mass_convention]})",
        "",
        f"{p.count} atoms",
        f"{p.ntypes} atom types",
        "",
        f"{_num(box.x[0])} {_num(box.x[1])} xlo xhi",
        f"{_num(box.y[0])} {_num(box.y[1])} ylo yhi",
        f"{_num(box.z[0])} {_num(box.z[1])} zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    rows = zip(p.x, p.radius, p.types.tolist(), strict=True)
    for k, (x, r, t) in enumerate(rows, start=1):  # x: (dimension,), z = 0.0 in 2-d
        lines.append(f"{k} {t} {_num(2 * r)} {_num(p.density)} {_xyz(x)}")
    lines += ["", "Velocities", ""]
    for k, v in enumerate(p.v, start=1):  # vx vy vz, then the angular velocity (0)
        lines.append(f"{k} {_xyz(v)} 0.0 0.0 0.0")
    return "\n".join(lines) + "\n"
