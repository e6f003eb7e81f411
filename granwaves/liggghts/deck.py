"""Scenario -> LIGGGHTS deck (``deck.lmp``) and data file (``particles.data``).

:func:`render_liggghts_deck` takes plain inputs (the resolved scenario dict and the
packing) and returns the files; templates are in ``liggghts_templates/``. Types
1..K are the discs' radius classes (``run.radius_classes``, K = 0: one type at the
mean radius), type K+1 the wall material; every type pair gets its own mapped
hertz/stiffness values (:mod:`granwaves.liggghts.mapping`).

Only the periodic tube has a LIGGGHTS deck so far; hoppers and open bottoms are
refused by :func:`check_supported` (InputError naming ``geometry.*``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granwaves import templates
from granwaves.contact import radius_classes
from granwaves.deck import NEIGHBOR_SKIN_RADII, THERMO_EVERY_MAX, data_file_text
from granwaves.errors import InputError
from granwaves.geometry import Geometry
from granwaves.liggghts.mapping import (
    LiggghtsPair,
    disc_mass,
    map_contact,
    reference_speed,
)
from granwaves.packing import Packing
from granwaves.rundir import atomic_write_text


def check_supported(spec: dict) -> None:
    """InputError, naming the key, for what the LIGGGHTS decks cannot do."""
    integrator = spec["run"].get("integrator", "verlet")
    if integrator != "verlet":
        raise InputError(
            f"run.integrator = {integrator!r} is not available with the liggghts engine: "
            "LIGGGHTS integrates with fix nve (velocity Verlet); the paper's Gear "
            "predictor-corrector runs with --engine numpy"
        )
    geom = Geometry.from_spec(spec)
    if not (geom.kind == "tube" and geom.periodic):
        raise InputError(
            f"geometry.kind = {geom.kind!r} with geometry.boundary = "
            f"{spec['geometry']['boundary']!r}: the liggghts engine runs periodic tubes "
            "only so far; hoppers and open bottoms run with --engine lammps"
        )
    for part in ("contact", "wall"):
        if spec[part]["gamma_n"] < 0 or spec[part]["kn"] <= 0:
            raise InputError(f"{part}.kn must be > 0 and {part}.gamma_n >= 0 for LIGGGHTS")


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


def type_pair_mapping(spec: dict, type_radii: np.ndarray) -> dict[tuple[int, int], LiggghtsPair]:
    """Mapped values for every (i, j) of types 1..K (discs) and K+1 (wall)."""
    p, run = spec["particles"], spec["run"]
    v_ref = reference_speed(run["gravity"], p["radius_mean"], "pair")
    v_wall = reference_speed(run["gravity"], p["radius_mean"], "wall")
    k = len(type_radii)
    out: dict[tuple[int, int], LiggghtsPair] = {}
    for a in range(k):
        ra, ma = float(type_radii[a]), disc_mass(p["density"], float(type_radii[a]))
        for b in range(a, k):
            rb, mb = float(type_radii[b]), disc_mass(p["density"], float(type_radii[b]))
            pair = map_contact(spec["contact"], ra * rb / (ra + rb), ma * mb / (ma + mb), v_ref)
            out[(a + 1, b + 1)] = pair
        out[(a + 1, k + 1)] = map_contact(spec["wall"], ra, ma, v_wall)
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


def render_liggghts_deck(spec: dict, packing: Packing) -> LiggghtsDeck:
    """Render ``deck.lmp`` and ``particles.data`` for ``spec`` from ``packing``."""
    check_supported(spec)
    geom = Geometry.from_spec(spec)
    run, p = spec["run"], spec["particles"]
    k = int(run.get("radius_classes", 0))
    if k > packing.count:
        raise InputError(f"run.radius_classes={k} is more than the {packing.count} discs")
    classes = radius_classes(packing.radius, k) if k >= 1 else None
    radii = np.asarray(classes.r_ref if classes else (p["radius_mean"],), dtype=float)
    ndisc = len(radii)
    ntypes = ndisc + 1
    pairs = type_pair_mapping(spec, radii)
    edges = geom.bin_edges(run["bin_height"])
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
    integration = _fill(
        "integrate.lmp",
        {
            "integrator": "nve/sphere" if run["rotation"] else "nve",
            "outflow_block": "",
            "thermo_every": min(THERMO_EVERY_MAX, max(1, run["steps"])),
        },
    ).rstrip()
    values = {
        "header": f"scenario {spec.get('_name', '')} N={packing.count}".strip(),
        "datafile": "particles.data",
        "steps": run["steps"],
        "dt": repr(float(run["dt"])),
        "gravity": repr(float(run["gravity"])),
        "sample_every": run["sample_every"],
        "bin_dy": repr(float(edges[1] - edges[0])),
        "dump_every": run["sample_every"] if run["dump"] else 0,
        "width": repr(float(geom.width)),
        "skin": repr(NEIGHBOR_SKIN_RADII * p["radius_mean"]),
        "ndisc_types": ndisc,
        "wall_type": ntypes,
        "tangential_wall": pairs[(1, ntypes)].tangential,
        "contact_block": contact,
        "integration_block": integration,
    }
    text = _fill("tube.lmp", values)
    types = None if classes is None else classes.types
    data = data_file_text(packing, geom, None, types, ntypes)
    named = {f"{a}-{b}": v for (a, b), v in pairs.items()}
    return LiggghtsDeck(text, data, named, nbins, float(edges[1] - edges[0]))
