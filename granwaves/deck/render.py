"""Deck model -> LAMMPS deck (``deck.lmp``) and data file (``particles.data``).

:func:`render` fills a template from ``lammps_templates/`` with the model's values as
LAMMPS index variables, so ``lmp -in deck.lmp -var gamma_n 1000`` works on a cluster
without Python. The contact law is mapped as in :mod:`granwaves.contact`
(docs/design.md, "The LAMMPS mapping").

Templates: ``tube.lmp`` for the periodic tube (``fix wall/gran xplane``), and
``hopper.lmp`` for hoppers (any theta, periodic or open) and open tubes: the
walls are two ``region plane`` half-planes intersected, under ``fix
wall/gran/region``; a periodic hopper's top is closed over its shoulders by a
lid; an open bottom parks the discs that leave (see
:class:`granwaves.deck.model.Parking` and the comments in ``hopper.lmp``).

Radius classes (``run.radius_classes = K >= 1``, the paper's ``kn * delta**1.5`` to a
known tolerance; :func:`granwaves.contact.radius_classes`): the data file gives every
disc the atom type of its class, ``contact.lmp`` is replaced by
``contact_classes.lmp`` (one ``pair_coeff a b`` per type pair, k_N computed inside
LAMMPS from the classes' reference radii), and the walls become one fix per class
group, whose per-atom forces are summed into ``v_wall_fx`` / ``v_wall_fy`` for the
bins and the dump.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from granwaves import templates
from granwaves.contact import LammpsContact, RadiusClasses
from granwaves.deck.model import SORT_EVERY, DeckModel, build_model
from granwaves.geometry import Geometry
from granwaves.packing import Packing
from granwaves.rundir import DATA_FILE, DECK_FILE, atomic_write_text

DATA_FILE_NAME = DATA_FILE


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


def build_deck(spec: dict, packing: Packing, geom: Geometry | None = None) -> Deck:
    """Build the model of ``spec`` starting from ``packing`` and render it."""
    return render(build_model(spec, packing, geom))


def render(model: DeckModel) -> Deck:
    """``deck.lmp`` and ``particles.data`` of ``model``."""
    geom = model.geometry
    if model.walls.kind == "xplane":
        template, extra = "tube.lmp", {}
    else:
        template = "hopper.lmp"
        park = model.parking
        if park is None:
            extra = {"y_out": _num(geom.length), "park_x0": "0.0", "park_y0": "0.0"}
            extra.update(park_pitch="0.0", park_cols=1)
        else:
            extra = {"y_out": _num(park.y_out), "park_x0": _num(park.x0)}
            extra.update(park_y0=_num(park.y0), park_pitch=_num(park.pitch), park_cols=park.cols)
        extra.update(
            length=_num(geom.length),
            half_angle=_num(geom.half_angle_deg),
            open=0 if park is None else 1,
        )
    pair_law, wall_law = model.laws
    run = model.run
    values = {
        "header": model.name,
        "datafile": DATA_FILE_NAME,
        "width": _num(geom.width),
        "density": _num(model.particles.density),
        "steps": run.steps,
        "dt": _num(run.dt),
        "gravity": _num(run.gravity),
        "sample_every": run.sample_every,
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
        "skin": _num(run.skin),
        "neigh_every": run.neigh_every,
        "sort_every": SORT_EVERY,
        "integrator": "nve/sphere" if run.rotation else "nve",
        "thermo_every": run.thermo_every,
        "contact_block": templates.read_template("contact.lmp").rstrip(),
        **extra,
    }
    classes = model.classes
    if classes is None:
        values.update(_single_walls(template))
    else:
        values["contact_block"] = _classes_contact_block(classes, model.contact_classes)
        values.update(_class_walls(template, classes))
    text = templates.render(template, values)
    return Deck(text, data_file_text(model), model)


def snippet(name: str, values: dict | None = None) -> str:
    """Template snippet ``name`` of ``lammps_templates/`` filled with ``values``, without
    its ``##`` documentation lines and its final newline."""
    lines = templates.read_template(name).splitlines(keepends=True)
    text = "".join(ln for ln in lines if not ln.startswith("##"))
    filled = templates.DeckTemplate(text).substitute({k: str(v) for k, v in (values or {}).items()})
    return filled.rstrip("\n")


def _single_walls(template: str) -> dict:
    """K = 0: the walls of the single mean mapping (one fix on all discs)."""
    if template == "tube.lmp":
        return {
            "walls_block": snippet("walls_tube.lmp"),
            "wall_fx": "f_walls[2]",
            "wall_fy": "f_walls[3]",
            "wall_columns_note": "f_walls[2..3] = wall force on each disc",
            "dump_colnames": "",
        }
    return {"walls_block": snippet("walls_hopper.lmp"), "lid_block": snippet("lid_hopper.lmp")}


def _pct(x: float) -> str:
    return f"{100.0 * x:.3g} %"


def _classes_contact_block(classes: RadiusClasses, summary: dict) -> str:
    """contact_classes.lmp: the class variables and one pair_coeff per type pair a <= b."""
    per_class = [
        snippet(
            "class.lmp",
            {
                "c": c + 1,
                "r_ref": _num(classes.r_ref[c]),
                "count": classes.counts[c],
                "lower": f"{classes.lower[c]:.6g}",
                "upper": f"{classes.upper[c]:.6g}",
            },
        )
        for c in range(classes.k)
    ]
    pairs = [
        snippet("class_pair.lmp", {"a": a, "b": b})
        for a in range(1, classes.k + 1)
        for b in range(a, classes.k + 1)
    ]
    mean = summary["mean_mapping"]
    return snippet(
        "contact_classes.lmp",
        {
            "nclasses": classes.k,
            "classes": "\n".join(per_class),
            "pair_coeffs": "\n".join(pairs),
            "pair_error": _pct(summary["largest_pair_error"]),
            "wall_error": _pct(summary["largest_wall_error"]),
            "mean_pair_error": _pct(mean["largest_pair_error"]),
            "mean_wall_error": _pct(mean["largest_wall_error"]),
        },
    )


def _class_walls(template: str, classes: RadiusClasses) -> dict:
    """K >= 1: one wall fix per class group, the per-atom wall force summed over them."""
    ks = range(1, classes.k + 1)

    def fixes(style: str, where: str) -> str:
        return "\n".join(
            snippet("class_wall.lmp", {"c": c, "style": style, "where": where}) for c in ks
        )

    def total(col: int, fixes_of_class: tuple[str, ...] = ("walls",)) -> str:
        return "+".join(f"f_{f}_{c}[{col}]" for c in ks for f in fixes_of_class)

    if template == "tube.lmp":
        sums = f"variable        wall_fx atom {total(2)}\nvariable        wall_fy atom {total(3)}"
        block = snippet(
            "classes_walls.lmp",
            {
                "title": "side walls x = 0 and x = W",
                "fixes": fixes("wall/gran", "xplane 0.0 ${width}"),
                "sums": sums,
            },
        )
        return {
            "walls_block": block,
            "wall_fx": "v_wall_fx",
            "wall_fy": "v_wall_fy",
            "wall_columns_note": "wall_fx, wall_fy = wall force on each disc",
            "dump_colnames": "colname v_wall_fx wall_fx colname v_wall_fy wall_fy ",
        }
    lid = ("walls", "lid_left", "lid_right")
    block = "\n" + snippet(
        "classes_walls.lmp",
        {
            "title": "the walls of region hopper",
            "fixes": fixes("wall/gran/region", "region hopper"),
            "sums": "# (wall_fx, wall_fy: the sums over these fixes and the lid's, below)",
        },
    )
    lid_block = snippet(
        "classes_lid.lmp",
        {
            "lid_fixes": "\n".join(snippet("class_lid.lmp", {"c": c}) for c in ks),
            "lid_sum_fx": total(2, lid),
            "lid_sum_fy": total(3, lid),
            "sum_fx": total(2),
            "sum_fy": total(3),
        },
    )
    return {"walls_block": block, "lid_block": lid_block}


def _num(x: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(x))


def data_file_text(model: DeckModel) -> str:
    """LAMMPS data file, ``atom_style sphere``: id type diameter density x y z + velocities,
    the box of ``model.box`` (:func:`granwaves.deck.model.data_box`)."""
    p, box = model.particles, model.box
    lines = [
        "granwaves particles (2-d discs; mass set in the deck as density*pi*r^2)",
        "",
        f"{p.count} atoms",
        f"{p.ntypes} atom types",
        "",
        f"{_num(box.x[0])} {_num(box.x[1])} xlo xhi",
        f"{_num(box.y[0])} {_num(box.y[1])} ylo yhi",
        "-0.5 0.5 zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    rows = zip(p.x, p.radius, p.types.tolist(), strict=True)
    for k, ((x, y), r, t) in enumerate(rows, start=1):
        lines.append(f"{k} {t} {_num(2 * r)} {_num(p.density)} {_num(x)} {_num(y)} 0.0")
    lines += ["", "Velocities", ""]
    for k, (vx, vy) in enumerate(p.v, start=1):
        lines.append(f"{k} {_num(vx)} {_num(vy)} 0.0 0.0 0.0 0.0")
    return "\n".join(lines) + "\n"
