"""The engine interface: ``Engine.open(scenario, packing, directory) -> Session``;
capabilities as data.

An engine is given the typed model (:class:`~granwaves.model.ScenarioModel` and the
start, a :class:`~granwaves.packing.Packing`) and renders its own input files from it
(LAMMPS and the numpy engine: the deck of :mod:`granwaves.deck`; LIGGGHTS: its own
deck, :mod:`granwaves.liggghts.deck`). A :class:`Session` holds one running simulation
inside a run directory: :meth:`Session.advance` continues the run by n steps (as ``run n pre no``),
:meth:`Session.snapshot` copies the discs' state, :meth:`Session.close` ends it and
reports. :meth:`Engine.run` is the whole run in progress-sized chunks. What an engine
can do is a :class:`Capabilities` value, checked against a scenario in one place,
:func:`check_capabilities`, which raises InputError naming the scenario key.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from granwaves.checkpoint import chunks_between
from granwaves.errors import InputError

if TYPE_CHECKING:  # annotations only: this module loads without numpy
    import numpy as np

    from granwaves.model import ScenarioModel
    from granwaves.packing import Packing

#: progress(steps_done) is called as the run advances.
Progress = Callable[[int], None]


@dataclass
class EngineResult:
    """What an engine reports back; the run directory holds the files."""

    steps: int
    wall_s: float
    versions: dict[str, str] = field(default_factory=dict)
    info: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Snapshot:
    """The particles at ``step`` in atom-id order: x, v and the wall force, each
    (N, dimension) doubles (the geometry's dimension: 2 for discs)."""

    step: int
    ids: np.ndarray
    x: np.ndarray
    v: np.ndarray
    wall_force: np.ndarray


@dataclass(frozen=True)
class Capabilities:
    """What an engine supports (checked by :func:`check_capabilities`).

    ``incremental``: ``advance(n)`` may stop and resume (else one ``advance`` runs the whole
    deck); ``snapshot``: in-memory state; ``max_ranks``: MPI ranks (1 = serial only);
    ``integrators``: ``run.integrator`` values; ``rotation``: ``run.rotation = true``;
    ``radius_classes``: ``run.radius_classes >= 1``; ``open_bottom``: ``geometry.boundary =
    "open"``; ``lid``: the periodic hopper with theta > 0 (its block-region lid);
    ``masses``: ``particles.mass`` conventions; ``tangential``: ``contact.tangential`` /
    ``wall.tangential`` laws; ``normal``: ``contact.normal`` laws (granwaves.normal_law);
    ``exact_overlaps``: ``run.overlap_record = "exact"``; ``models``: ``contact.model`` laws.
    ``dimensions``: the geometries' dimensions (``Geometry.dimension``: 2 for discs).
    """

    incremental: bool = True
    snapshot: bool = True
    max_ranks: int = 1
    integrators: tuple[str, ...] = ("verlet",)
    rotation: bool = True
    radius_classes: bool = True
    open_bottom: bool = True
    lid: bool = True
    masses: tuple[str, ...] = ("disc", "sphere")
    tangential: tuple[str, ...] = ("lammps",)  # contact.tangential / wall.tangential
    # contact.normal; None: every law of granwaves.normal_law (a literal, not imported
    # from there: the LAMMPS worker imports this module and must not load numpy)
    normal: tuple[str, ...] | None = None
    # run.overlap_record = "exact": the exact largest overlaps every step (the numpy engine
    # always has them; LAMMPS through granwaves.engines.exact_overlaps, on one rank)
    exact_overlaps: bool = True
    # the engine's own code is dimension-free (x, v: (N, dimension)); what renders a 3-d
    # geometry's deck is the geometry's and the deck's business
    dimensions: tuple[int, ...] = (2, 3)
    # run.dump_stress = true: the per-disc pair virial in the dump (issue 26)
    dump_stress: bool = True
    # contact.model: the paper's law, and the Hertz-Mindlin material law (issue 25,
    # granwaves.material_law: LAMMPS's hertz/material + mindlin words)
    models: tuple[str, ...] = ("paper", "hertz_mindlin")
    # gas.enabled = true: the 1-D gas (issue 27; LAMMPS through a fix external callback)
    gas: bool = True
    # run.checkpoint_every > 0: checkpoints and granwaves run --resume (issue 25 item 9)
    checkpoints: bool = True


#: what each engine can do: the one table the scenario is checked against (an engine
#: added to granwaves adds its row here)
ENGINE_CAPABILITIES: dict[str, Capabilities] = {
    # fix nve (velocity Verlet) only; every deck feature; MPI through mpiexec
    "lammps": Capabilities(max_ranks=1024),
    # the reference DEM: one process, Verlet or Gear, no nve/sphere, no lid; discs (2-d)
    "numpy": Capabilities(
        integrators=("verlet", "gear5"),
        rotation=False,
        lid=False,
        tangential=("lammps", "paper"),
        dimensions=(2,),
        # the material law needs rotation, Mindlin's radius-dependent spring, rolling sds:
        # not in the reference DEM (refused, not approximated)
        models=("paper",),
    ),
    # LIGGGHTS 3.8 as a subprocess (granwaves.liggghts): one run of the whole deck, no
    # in-memory state, Verlet (fix nve, nve/sphere); 2-d LIGGGHTS gives discs disc masses
    # LIGGGHTS has only the normal laws with a mapping (NormalLaw.liggghts_model: hertz)
    "liggghts": Capabilities(
        incremental=False,
        snapshot=False,
        max_ranks=1024,
        # particles.mass: 2-d discs' (LIGGGHTS's 2-d mass), 3-d spheres' (its 3-d mass);
        # granwaves.liggghts.deck.check_supported refuses the other per dimension
        masses=("disc", "sphere"),
        normal=("hertz",),
        exact_overlaps=False,
        dimensions=(2, 3),  # granwaves.liggghts: the 2-d tube and hopper, the 3-d pipe
        dump_stress=False,
        # the material law: LIGGGHTS 3.8's 2-d discs would rotate with a sphere's inertia
        # (its nve/sphere has no disc keyword): a wrong mapping, refused (README)
        models=("paper",),
        gas=False,
        checkpoints=False,  # one subprocess run of the whole deck
    ),
}

#: the scenario key and value behind each boolean capability, for the error message
_NEEDS = {
    "rotation": ("run.rotation", "= true (nve/sphere)"),
    "radius_classes": ("run.radius_classes", ">= 1"),
    "open_bottom": ("geometry.boundary", '= "open"'),
    "dump_stress": ("run.dump_stress", "= true (the pair virial in the dump)"),
    "gas": ("gas.enabled", "= true (the 1-D gas coupled through a Python callback)"),
    "checkpoints": ("run.checkpoint_every", "> 0 (checkpoints for granwaves run --resume)"),
    "lid": (
        "geometry.half_angle_deg",
        '> 0 with geometry.boundary = "periodic" (the top closed by a block-region lid)',
    ),
}


def _elsewhere(test) -> str:
    """``; use --engine X`` for the engines whose capabilities pass ``test``."""
    names = [name for name, caps in ENGINE_CAPABILITIES.items() if test(caps)]
    return f"; use --engine {' or '.join(names)}" if names else ""


def check_capabilities(
    engine: str, caps: Capabilities, scenario: ScenarioModel, ranks: int = 1
) -> None:
    """InputError naming the key when ``scenario`` (on ``ranks`` ranks) asks for what
    ``caps`` lack: the one place where a scenario meets an engine."""
    if ranks > caps.max_ranks:
        raise InputError(
            f"--np {ranks}: the {engine} engine runs on at most {caps.max_ranks} process(es)"
            + _elsewhere(lambda c: c.max_ranks >= ranks)
        )
    g = scenario.geometry  # first: a 3-d scenario's other keys are for 3-d
    if g.dimension not in caps.dimensions:
        raise InputError(
            f"geometry.dimension = {g.dimension} (geometry.kind = {g.kind!r}) is not available "
            f"with the {engine} engine (it runs "
            f"{' and '.join(f'{d}-d' for d in caps.dimensions)} geometries)"
            + _elsewhere(lambda c: g.dimension in c.dimensions)
        )
    integrator = scenario.run.integrator
    if integrator not in caps.integrators:
        known = ", ".join(repr(i) for i in caps.integrators)
        raise InputError(
            f"run.integrator = {integrator!r} is not available with the {engine} engine "
            f"(it has {known})" + _elsewhere(lambda c: integrator in c.integrators)
        )
    mass = scenario.particles.mass
    if mass not in caps.masses:
        raise InputError(
            f"particles.mass = {mass!r} is not available with the {engine} engine"
            + _elsewhere(lambda c: mass in c.masses)
        )
    for side in ("contact", "wall"):
        law = getattr(scenario, side).tangential
        if law not in caps.tangential:
            raise InputError(
                f"{side}.tangential = {law!r} is not available with the {engine} engine "
                "(LAMMPS's linear_history truncates its spring at the Coulomb limit; the "
                "paper's total-displacement law is in the reference DEM)"
                + _elsewhere(lambda c, v=law: v in c.tangential)
            )
    model = scenario.contact.model
    if model not in caps.models:
        raise InputError(
            f"contact.model = {model!r} is not available with the {engine} engine (it has "
            f"{', '.join(repr(m) for m in caps.models)})" + _elsewhere(lambda c: model in c.models)
        )
    normal = scenario.contact.normal
    if caps.normal is not None and normal not in caps.normal:
        raise InputError(
            f"contact.normal = {normal!r} is not available with the {engine} engine "
            "(granwaves maps only these normal laws onto it: "
            f"{', '.join(caps.normal)})"
            + _elsewhere(lambda c: c.normal is None or normal in c.normal)
        )
    if scenario.gas.enabled and ranks > 1:
        raise InputError(
            f"gas.enabled = true needs one rank, not --np {ranks}: its callback runs in "
            "the process of the lammps Python module"
        )
    if scenario.run.checkpoint_every > 0 and (
        scenario.gas.enabled or scenario.run.overlap_record == "exact"
    ):
        key = "gas.enabled = true" if scenario.gas.enabled else "run.overlap_record = 'exact'"
        raise InputError(
            f"run.checkpoint_every > 0 with {key} is not available: the state this keeps "
            "in Python beside the engine is not in the checkpoints; set run.checkpoint_every = 0"
        )
    if scenario.run.overlap_record == "exact":
        if not caps.exact_overlaps:
            raise InputError(
                f"run.overlap_record = 'exact' is not available with the {engine} engine "
                "(it has only the deck's bound)" + _elsewhere(lambda c: c.exact_overlaps)
            )
        if ranks > 1:
            raise InputError(
                f"run.overlap_record = 'exact' needs one rank, not --np {ranks}: its "
                "callback runs in the process of the lammps Python module"
            )
    wants = {
        "rotation": bool(scenario.run.rotation),
        "radius_classes": scenario.run.radius_classes >= 1,
        "open_bottom": not g.periodic,
        "lid": g.has_lid,
        "dump_stress": bool(scenario.run.dump_stress),
        "gas": bool(scenario.gas.enabled),
        "checkpoints": scenario.run.checkpoint_every > 0,
    }
    for name, wanted in wants.items():
        if wanted and not getattr(caps, name):
            key, value = _NEEDS[name]
            raise InputError(
                f"{key} {value} is not available with the {engine} engine"
                + _elsewhere(lambda c, n=name: getattr(c, n))
            )


class Session(ABC):  # noqa: B024 - abort() and snapshot() have defaults on purpose
    """One simulation of a rendered deck, open in a run directory (use as a context)."""

    #: steps done since the deck's start
    step: int = 0

    @abstractmethod
    def advance(self, n: int) -> None:
        """Continue the run by ``n`` steps (the first call also sets the run up)."""

    def snapshot(self) -> Snapshot:
        """The discs' state now; InputError where the engine holds none in memory."""
        raise InputError(f"the {type(self).__name__} cannot take snapshots")

    @abstractmethod
    def close(self) -> EngineResult:
        """End the run (files flushed and closed); what the engine reports."""

    def checkpoint(self, wall_s: float) -> None:
        """Write a checkpoint of the state now (:mod:`granwaves.checkpoint`); ``wall_s``:
        the run's wall time so far."""
        raise InputError(f"the {type(self).__name__} cannot write checkpoints")

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc) -> None:
        self.abort()

    def abort(self) -> None:
        """Release everything without a report (after an error); closing twice is harmless."""
        return None


def chunk_size(steps: int) -> int:
    """Steps per ``advance``: about 100 progress updates, at least 1000 steps each."""
    return max(1000, steps // 100)


def chunks(steps: int, checkpoint_every: int = 0) -> list[int]:
    """The ``advance`` sizes of a whole run of ``steps`` (one, of 0 steps, for 0), ending
    on every checkpoint step (``run.checkpoint_every``; 0: none)."""
    return chunks_between(0, steps, chunk_size(steps), checkpoint_every)


class Engine(ABC):
    """An engine renders a scenario's input files itself and opens sessions of them in a
    run directory.

    A session must leave ``bins.chunk`` (in-run bins, ``fix ave/chunk`` text format) and,
    when the scenario dumps, ``dump.lammpstrj`` in the directory; it raises
    :class:`~granwaves.errors.RunFailed` with the engine's own message on failure.
    """

    name: str = "?"
    capabilities: Capabilities = Capabilities()
    ranks: int = 1

    def check(self, scenario: ScenarioModel) -> None:
        """Refuse (InputError, naming the key) a scenario this engine cannot run."""
        check_capabilities(self.name, self.capabilities, scenario, self.ranks)

    def prepare(self) -> None:
        """Start ahead of a run what the engine will need (a process, a library), so that
        its start-up overlaps the packing; nothing by default."""
        return None

    def describe(self, scenario: ScenarioModel, packing: Packing) -> dict:
        """The manifest's record of what the engine is given, known before the run (the
        place where rendering the input files may refuse bad input before a file is
        written); nothing by default."""
        return {}

    def overlap_record(
        self, directory: Path, scenario: ScenarioModel, packing: Packing
    ) -> dict | None:
        """``max_overlap_over_diameter`` (:mod:`granwaves.overlaps`) from what a run in
        ``directory`` left, for a run that failed (a finished run's record is in its
        :attr:`EngineResult.info`); None when the engine keeps no such record."""
        return None

    @abstractmethod
    def open(
        self,
        scenario: ScenarioModel,
        packing: Packing,
        directory: Path,
        extra_commands: tuple[str, ...] = (),
    ) -> Session:
        """Write the engine's input files for ``scenario`` started from ``packing`` into
        ``directory`` and start them; ``extra_commands``: LAMMPS commands appended before
        the run (validation loads)."""

    def run(
        self, scenario: ScenarioModel, packing: Packing, directory: Path, progress: Progress
    ) -> EngineResult:
        """The whole run, advanced in chunks so ``progress`` can follow."""
        steps = scenario.run.steps
        with self.open(scenario, packing, Path(directory)) as session:
            if not self.capabilities.incremental:
                session.advance(steps)
                progress(steps)
                return session.close()
            return advance_all(
                session, chunks(steps, scenario.run.checkpoint_every), scenario, progress
            )

    def resume(
        self,
        scenario: ScenarioModel,
        packing: Packing,
        directory: Path,
        state: dict,
        progress: Progress,
    ) -> EngineResult:
        """Continue the run of ``directory`` from its checkpoint ``state`` to the end."""
        raise InputError(f"the {self.name} engine cannot resume a run")


def advance_all(
    session: Session, sizes: list[int], scenario: ScenarioModel, progress: Progress, wall_s=0.0
) -> EngineResult:
    """Advance ``session`` by ``sizes`` (a checkpoint after each one that ends on a
    multiple of ``run.checkpoint_every`` before the end), then close it; ``wall_s``: the
    wall time of the run before this session (a resume)."""
    every, end = scenario.run.checkpoint_every, session.step + sum(sizes)
    for n in sizes:
        session.advance(n)
        if every and session.step % every == 0 and session.step < end:
            session.checkpoint(wall_s + getattr(session, "wall_s", 0.0))
        progress(session.step)
    result = session.close()
    result.wall_s += wall_s
    return result
