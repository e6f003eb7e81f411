"""The numpy engine: the deck model run by the reference DEM, leaving LAMMPS's files.

``granwaves run SPEC --engine numpy`` builds the same packing and the same
:class:`~granwaves.deck.model.DeckModel` as the lammps engine, writes the same deck
and data file (the record of what it mirrors), then integrates the *model* with
:class:`granwaves.dem.ReferenceDEM` instead of LAMMPS. The DEM mirrors what the deck
asks LAMMPS to do (``pair_style granular`` hertz/mass_velocity/linear_(no)history,
``fix wall/gran ... xplane`` or ``fix wall/gran/region`` on two planes, ``fix nve``,
``fix gravity``, ``fix enforce2d``), so the only differences to LAMMPS are the order
of floating-point sums (round-off).

The model holds every number as LAMMPS evaluates it (:mod:`granwaves.deck.model`):
k_N and x_gammat substituted with ``%.15g``, per-type k_N of radius classes, masses
``pi r r density`` as ``set ... density/disc`` or ``4/3 pi r r r density`` as ``set ...
density`` (``particles.mass``, :func:`granwaves.geometry.particle_mass`), radii,
positions and velocities as the data file writes them, the neighbour skin and check
interval, the wall planes, the open bottom's parking rule, the bins and the dump. The
files are written by :mod:`granwaves.engines.lammps_files` as LAMMPS writes them.

Not mirrored (the capabilities): ``run.rotation = true`` (``nve/sphere``) and the
periodic hopper with theta > 0, whose top is closed by a block-region lid the DEM has
no model for. A disc that leaves the x extent of the box stops the run (RunFailed),
as LAMMPS stops with "Lost atoms" (``thermo_modify lost error``); checked at every
sample. ``run.integrator = "gear5"`` selects the paper's fifth-order Gear
predictor-corrector (:class:`granwaves.dem.integrators.Gear5`) instead of velocity Verlet.
"""

from __future__ import annotations

import pickle
import time
from contextlib import ExitStack
from pathlib import Path

import numpy as np

import granwaves
from granwaves import overlaps
from granwaves.checkpoint import (
    KEEP,
    chunks_between,
    cut_outputs,
    output_sizes,
    remove_checkpoints,
    write_state,
)
from granwaves.contact import LammpsContact
from granwaves.deck import Deck, DeckModel
from granwaves.dem import ReferenceDEM
from granwaves.dem.parking import parking_hook, run_sampled
from granwaves.dem.walls import WALL_GRAN, WALL_GRAN_REGION, StraightWall
from granwaves.engines.base import (
    ENGINE_CAPABILITIES,
    Engine,
    EngineResult,
    Progress,
    Session,
    Snapshot,
    advance_all,
    chunk_size,
)
from granwaves.engines.decks import DeckCache, deck_facts
from granwaves.engines.gas import GasForce, gas_force
from granwaves.engines.lammps_files import ChunkBins, DumpWriter, Outflow, need, per_atom
from granwaves.errors import RunFailed
from granwaves.model import ScenarioModel
from granwaves.packing import Packing

#: The pair list is searched with this skin (mean radii); LAMMPS's skin still decides when
#: to re-neighbour (and wrap y), so the trajectory is the same, bit for bit, with fewer
#: searches (``granwaves.dem.neighbors.VerletList``; 3 radii: 15 % faster on the tube).
LIST_SKIN_RADII = 3.0


def deck_contacts(deck: Deck) -> tuple[LammpsContact, LammpsContact]:
    """(pair, wall) coefficients exactly as LAMMPS uses them for ``deck``."""
    c = deck.model.contacts
    return c.pair, c.wall


def build_dem(
    model: DeckModel,
    external_force=None,
    contacts: tuple[LammpsContact, LammpsContact] | None = None,
    packing=None,
    **overrides,
):
    """A :class:`ReferenceDEM` holding exactly what the deck of ``model`` gives LAMMPS.

    ``contacts``: (pair, wall) instead of the model's (validation breaks them on purpose);
    ``packing``: other start positions and velocities for the same deck (a seeded run)."""
    if model.walls.lid:
        raise RunFailed("deck.lmp has a block-region lid the numpy engine cannot mirror")
    if model.box.y[0] != 0.0 or model.box.boundary.split()[1] != "pp":
        raise RunFailed("the numpy engine mirrors decks periodic in y with ylo = 0")
    style = WALL_GRAN if model.walls.style == "xplane" else WALL_GRAN_REGION
    walls = [StraightWall(pt, n, style, name) for pt, n, name in model.walls.planes()]
    p, run, c = model.particles, model.run, model.contacts
    pair, wall = contacts or (c.pair, c.wall)
    x, v = (p.x, p.v) if packing is None else (packing.x, packing.v)
    kwargs = dict(
        pair_contact=pair,
        wall_contact=wall,
        walls=walls,
        periodic_length=model.box.y[1],  # boundary f p p: the data file's y box is periodic
        gravity=run.gravity,
        dt=run.dt,
        integrator=run.integrator,
        density=p.density,  # masses as the deck's set ... density[/disc] (particles.mass)
        mass_convention=p.mass_convention,
        skin=run.skin,  # deck: neighbor ${skin} bin
        neigh_every=run.neigh_every,
        list_skin=_list_skin(run.skin, model.r_mean, p.radius, model.box.y[1]),
        external_force=external_force,
        tangential=model.tangential,  # contact.tangential, wall.tangential
    )
    if c.pair_k_N is not None:  # radius classes: atom types and their per-pair / wall k_N
        kwargs.update(types=p.types, pair_k_N=np.array(c.pair_k_N), wall_k_N=np.array(c.wall_k_N))
    kwargs.update(overrides)
    dem = ReferenceDEM(x, v, p.radius, **kwargs)
    dem.record_virial = model.dump is not None and "c_pair_virial[1]" in model.dump.columns
    return dem


class NumpySession(Session):
    """The DEM of one deck model writing ``bins.chunk``, the dump and ``outflow.dat``.

    Opening sets the DEM up and writes the step-0 sample; ``advance(n)`` continues the
    run by n steps (sampling every ``run.sample_every`` steps of the global count).
    """

    def __init__(
        self,
        model: DeckModel,
        directory: Path,
        dem,
        write_files: bool = True,
        resumed_step: int | None = None,
    ) -> None:
        self.model = model
        self.directory = Path(directory).resolve()
        self.dem = dem
        self.step, self._first = 0, True
        self.versions = {"numpy": np.__version__, "granwaves_dem": granwaves.__version__}
        self.park = None if model.parking is None else parking_hook(dem, model.parking)
        self._files = ExitStack()
        self.bins = self.dump = self.outflow = None
        t0 = time.perf_counter()
        try:
            if write_files:
                self._open_files(append=resumed_step is not None)
            if resumed_step is None:
                self.dem.setup()
                self._sample(dem)
            else:  # a checkpoint's DEM, set up and sampled at its step: continue it
                self.step, self._first = resumed_step, False
        except BaseException:
            self.abort()
            raise
        self.wall_s = time.perf_counter() - t0

    def _open_files(self, append: bool = False) -> None:
        """The output files (``append``: a resume's, cut back to the checkpoint: their
        headers are there already)."""
        model, d = self.model, self.directory

        def writer(name: str):
            fh = self._files.enter_context(open(d / name, "a" if append else "w"))
            return _AfterHeader(fh) if append else fh

        self.bins = ChunkBins(writer(model.bins.file), model.bins, model.box)
        if model.dump is not None:
            self.dump = DumpWriter(writer(model.dump.file), model.dump, model.box)
        if model.parking is not None:
            self.outflow = Outflow(writer(model.parking.file), model.parking)
        for out in (self.bins, self.dump, self.outflow):
            if out is not None and isinstance(out.fh, _AfterHeader):
                out.fh = out.fh.fh
        q0 = per_atom(self.dem, model.walls)
        need(q0, ("y", *model.bins.values), "fix ave/chunk")
        if self.dump is not None:
            need(q0, self.dump.columns, "dump")

    def _sample(self, d) -> None:
        if self.bins is None:
            return
        q = per_atom(d, self.model.walls)
        _check_inside(d, *self.model.box.x)
        self.bins.sample(d.step, q)
        if self.outflow is not None:
            self.outflow.sample(d.step, q["y"])
        if self.dump is not None:
            self.dump.frame(d.step, q)

    def advance(self, n: int, callback=None, every: int | None = None) -> None:
        """``n`` more steps; ``callback(dem)`` (validation) every ``every`` steps as well."""
        files_every = self.model.run.sample_every
        sample, callback_every, every = self._sample, every or files_every, files_every
        if callback is not None:

            def sample(d) -> None:
                if d.step % files_every == 0:
                    self._sample(d)
                if d.step % callback_every == 0:
                    callback(d)

            every = int(np.gcd(callback_every, files_every))
        t0 = time.perf_counter()
        run_sampled(self.dem, n, sample, every, self.park, setup=self._first)
        self.wall_s += time.perf_counter() - t0
        self.step += n
        self._first = False

    def checkpoint(self, wall_s: float) -> None:
        """The whole DEM (positions, velocities, forces, history springs, neighbour lists,
        the integrator's state) and the deck model pickled, the files' sizes in
        ``checkpoint.json`` (:mod:`granwaves.checkpoint`)."""
        for out in (self.bins, self.dump, self.outflow):
            if out is not None:
                out.fh.flush()
        name = f"checkpoint.{self.step}.pkl"
        tmp = self.directory / f".{name}.tmp"
        with open(tmp, "wb") as fh:
            pickle.dump({"model": self.model, "dem": self.dem}, fh, pickle.HIGHEST_PROTOCOL)
        tmp.replace(self.directory / name)
        state = {"step": self.step, "engine": "numpy", "files": [name], "wall_s": wall_s}
        state["outputs"] = output_sizes(self.directory)
        write_state(self.directory, state)
        remove_checkpoints(self.directory, keep=(*KEEP, name))

    def snapshot(self) -> Snapshot:
        d = self.dem
        return Snapshot(
            d.step, d.ids.copy(), d.positions.copy(), d.velocities.copy(), d.wall_forces.copy()
        )

    def close(self) -> EngineResult:
        self.abort()
        dem = self.dem
        info = {"integrator": dem.integrator.name, "neighbor_builds": dem.neighbors.builds}
        if getattr(dem, "gas", None) is not None:
            info["gas"] = dem.gas.held.summary()
        pair, wall = (float(x) for x in dem.overlap_record)  # cm, every step: exact
        r_mean = self.model.r_mean
        info["max_overlap_over_diameter"] = overlaps.record(
            pair, wall, r_mean, overlaps.METHOD_EXACT
        )
        return EngineResult(self.step, self.wall_s, dict(self.versions), info)

    def abort(self) -> None:
        self._files.close()


class NumpyEngine(Engine):
    """The reference DEM behind the Engine interface (one process, vectorised numpy).

    ``external_force``: optional extra force, an (N, dimension) array or
    ``f(dem) -> (N, dimension)`` added after gravity, as a ``fix addforce`` appended to
    the deck would be (for validation set-ups; a scenario has no such key).
    """

    name = "numpy"
    capabilities = ENGINE_CAPABILITIES["numpy"]

    def __init__(self, ranks: int = 1, external_force=None) -> None:
        self.ranks = ranks  # refused by check (its capabilities: one process)
        self.external_force = external_force
        self.deck = DeckCache()

    def describe(self, scenario: ScenarioModel, packing: Packing) -> dict:
        return deck_facts(self.deck(scenario, packing), scenario)

    def contacts(self, deck: Deck) -> tuple[LammpsContact, LammpsContact]:
        """(pair, wall) coefficients, as LAMMPS reads them from the deck (validation
        breaks them here on purpose)."""
        return deck_contacts(deck)

    def build_dem(self, scenario: ScenarioModel, packing: Packing, **overrides):
        """The DEM of the deck model of ``scenario`` started from ``packing`` with
        :meth:`contacts` (``overrides``: ReferenceDEM keywords, for validation)."""
        deck = self.deck(scenario, packing)
        external = gas_force(scenario, self.external_force)
        dem = build_dem(deck.model, external, self.contacts(deck), **overrides)
        dem.gas = external if isinstance(external, GasForce) else None
        return dem

    def open(
        self,
        scenario: ScenarioModel,
        packing: Packing,
        directory: Path,
        extra_commands: tuple[str, ...] = (),
        write_files: bool = True,
        **overrides,
    ) -> NumpySession:
        """A session of the deck model; it writes the deck it mirrors (``deck.lmp``,
        ``particles.data``) and LAMMPS's output files; ``write_files = False``: no files
        (snapshots only); ``overrides`` as :meth:`build_dem`."""
        if extra_commands:
            raise RunFailed("the numpy engine takes no LAMMPS commands (use external_force)")
        deck = self.deck(scenario, packing)
        if write_files:
            deck.write(directory)
        dem = self.build_dem(scenario, packing, **overrides)
        return NumpySession(deck.model, directory, dem, write_files)

    def resume(
        self,
        scenario: ScenarioModel,
        packing: Packing,
        directory: Path,
        state: dict,
        progress: Progress,
    ) -> EngineResult:
        """Continue from the pickled DEM of ``state``: bit for bit the uninterrupted run."""
        directory = Path(directory)
        with open(directory / state["files"][0], "rb") as fh:
            saved = pickle.load(fh)  # noqa: S301 - the run directory's own checkpoint
        cut_outputs(directory, state["outputs"], aside=False)
        step = int(state["step"])
        session = NumpySession(saved["model"], directory, saved["dem"], resumed_step=step)
        steps = scenario.run.steps
        sizes = chunks_between(step, steps, chunk_size(steps), scenario.run.checkpoint_every)
        with session:
            return advance_all(session, sizes, scenario, progress, float(state["wall_s"]))


class _AfterHeader:
    """A resumed output file: the writer's header is there already, not written again."""

    def __init__(self, fh) -> None:
        self.fh = fh

    def write(self, text: str) -> int:
        return len(text)


def _list_skin(skin: float, r_mean: float, radius: np.ndarray, length: float) -> float:
    """LIST_SKIN_RADII mean radii, but never so large that a listed pair could reach
    half the periodic length (the DEM's lists use the minimum image)."""
    wanted = max(LIST_SKIN_RADII * r_mean, skin)
    if 2.0 * float(radius.max()) + wanted >= 0.45 * length:
        return skin
    return wanted


def _check_inside(dem, xlo: float, xhi: float) -> None:
    """LAMMPS loses a disc that leaves the box in x (fixed boundary) and then stops."""
    x = dem.positions
    bad = ~np.isfinite(x).all(axis=1) | (x[:, 0] < xlo) | (x[:, 0] >= xhi)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise RunFailed(
            f"Lost atoms: disc {int(dem.ids[k])} left the box (x = {x[k, 0]:.6g} outside "
            f"[{xlo:.6g}, {xhi:.6g}]) by step {dem.step}; LAMMPS stops here with "
            "'ERROR: Lost atoms' (thermo_modify lost error)"
        )
