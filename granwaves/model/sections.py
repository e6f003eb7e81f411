"""The typed scenario: one frozen value built from the resolved spec, asked by everything
downstream (engines, packing, time step, fields, validity, LIGGGHTS, bundles, reports).

:func:`granwaves.scenario.load` reads and validates the TOML and ``--set`` into the
resolved ``{section: {key: value}}`` dict of docs/design.md (what ``spec.toml`` records
and ``spec_hash`` hashes); :meth:`ScenarioModel.from_spec` turns it into sections:
the geometry (:class:`~granwaves.geometry.Geometry`), the particles, the pair and wall
contact laws (:class:`~granwaves.contact.ContactLaw`, eqs. eq:fnormal, eq:fshear) and the
run settings. A key a spec lacks (a ``spec.toml`` written before the key existed) takes
its default from :data:`granwaves.model.schema.DEFAULTS`, the one place defaults live.
:meth:`ScenarioModel.to_spec` gives the resolved dict back, key for key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

from granwaves.contact import ContactLaw
from granwaves.geometry import Geometry, particle_mass
from granwaves.material_law import MATERIAL_MODEL, HertzMindlin, MaterialSettings
from granwaves.model.schema import DEFAULTS
from granwaves.model.shapes3d import shape_from_section

#: spec sections -> key -> value
Spec = dict[str, dict[str, Any]]


@dataclass(frozen=True)
class ParticleSettings:
    """``[particles]``: how many, their radius distribution, density and mass convention,
    the start and its seed (docs/design.md, "The scenario")."""

    count: int
    radius_mean: float
    radius_sd: float
    density: float
    mass: str  # "disc" (m = rho pi r^2) | "sphere" (m = 4/3 rho pi r^3)
    init: str
    init_file: str
    init_velocity_sd: float
    seed: int

    @property
    def mean_mass(self) -> float:
        """Mass of a particle of radius ``radius_mean`` under ``particles.mass``."""
        return float(particle_mass(self.radius_mean, self.density, self.mass))


@dataclass(frozen=True)
class RunParameters:
    """``[run]``: gravity, time step and length, sampling, bins, integrator, rotation,
    radius classes (the paper's dt = 5e-5, g = 981)."""

    gravity: float
    dt: float
    steps: int
    sample_every: int
    overlap_every: int
    overlap_record: str
    bin_height: float
    dump: bool
    rotation: bool
    integrator: str
    dt_from_contact: bool
    steps_per_contact: float
    radius_classes: int
    dump_stress: bool = False
    checkpoint_every: int = 0  # steps between checkpoints (granwaves.checkpoint); 0: none

    @property
    def samples(self) -> int:
        """Samples the fields hold: ``steps // sample_every + 1`` (t = 0 included)."""
        return self.steps // max(1, self.sample_every) + 1


@dataclass(frozen=True)
class GasSettings:
    """``[gas]``: the 1-D gas coupled to the grains (issue 27, docs/gas.md); off by default."""

    enabled: bool
    viscosity: float
    density: float
    model: str
    drag: str
    coupling_interval: int
    cell_height: float
    bottom: str = "open"

    def drag_law(self, dimension: int) -> str:
        """The law ``drag`` names (``auto``: happel for discs, di_felice for spheres)."""
        if self.drag != "auto":
            return self.drag
        return "happel" if dimension == 2 else "di_felice"


def _section(cls: type, name: str, table: dict[str, Any]) -> Any:
    """``cls`` from a spec table, the keys it lacks at their defaults."""
    values = {**DEFAULTS[name], **table}
    return cls(**{f.name: values[f.name] for f in fields(cls) if f.name in values})


def _geometry(table: dict[str, Any]) -> Geometry:
    return shape_from_section({**DEFAULTS["geometry"], **table})


@dataclass(frozen=True)
class ScenarioModel:
    """A resolved scenario as typed sections (see the module docstring)."""

    geometry: Geometry
    particles: ParticleSettings
    contact: ContactLaw  # between particles
    wall: ContactLaw  # a particle against a wall
    run: RunParameters
    #: ``[material]`` (SI): the constants of contact.model = "hertz_mindlin"
    material: MaterialSettings = field(
        default_factory=lambda: MaterialSettings(**DEFAULTS["material"])
    )
    gas: GasSettings = GasSettings(**DEFAULTS["gas"])
    #: dotted keys the spec lacked (taken at their defaults): a spec.toml written before
    #: they existed, or a hand-written one (e.g. without run.steps: no frame count known)
    defaulted: frozenset[str] = field(default=frozenset(), compare=False)

    @classmethod
    def from_spec(cls, spec: Spec) -> ScenarioModel:
        """The model of a resolved spec (missing keys at their defaults)."""
        contact = _section(ContactLaw, "contact", spec.get("contact", {}))
        wall = _section(ContactLaw, "wall", spec.get("wall", {}))
        return cls(
            geometry=_geometry(spec.get("geometry", {})),
            particles=_section(ParticleSettings, "particles", spec.get("particles", {})),
            contact=contact,
            # contact.normal and contact.model are both sides' law
            wall=replace(wall, normal=contact.normal, model=contact.model),
            run=_section(RunParameters, "run", spec.get("run", {})),
            material=_section(MaterialSettings, "material", spec.get("material", {})),
            gas=_section(GasSettings, "gas", spec.get("gas", {})),
            defaulted=frozenset(
                f"{s}.{k}"
                for s, table in DEFAULTS.items()
                for k in table
                if k not in spec.get(s, {})
            ),
        )

    def to_spec(self) -> Spec:
        """The resolved ``{section: {key: value}}`` dict (sections and keys in schema order)."""
        tables = {
            "geometry": self.geometry.to_section(),
            "particles": _table(self.particles),
            "contact": _table(self.contact),
            "wall": _table(self.wall),
            "run": _table(self.run),
            "material": _table(self.material),
            "gas": _table(self.gas),
        }
        return {s: {k: tables[s][k] for k in DEFAULTS[s]} for s in DEFAULTS}

    def with_count(self, count: int) -> ScenarioModel:
        """The scenario as run from a packing of ``count`` discs (``init = "file"``: the file
        decides ``particles.count``)."""
        if count == self.particles.count:
            return self
        return replace(self, particles=replace(self.particles, count=count))

    @property
    def impact_speed(self) -> float:
        """The largest impact speed the scenario can reach: free fall over its length."""
        return math.sqrt(2.0 * self.run.gravity * self.geometry.length) or 1.0

    @property
    def material_law(self) -> HertzMindlin | None:
        """The Hertz-Mindlin law in cgs (contact.model = "hertz_mindlin"), else None."""
        if self.contact.model != MATERIAL_MODEL:
            return None
        return HertzMindlin.from_settings(self.material)

    @property
    def rotates(self) -> bool:
        """Whether the deck integrates rotation: run.rotation, or the material law."""
        return bool(self.run.rotation) or self.material_law is not None

    @property
    def nbins(self) -> int:
        """Bins of the fields along the flow axis (:meth:`Geometry.bin_edges`)."""
        return len(self.geometry.bin_edges(self.run.bin_height)) - 1


def _table(section: Any) -> dict[str, Any]:
    return {f.name: getattr(section, f.name) for f in fields(section)}
