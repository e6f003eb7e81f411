"""The reference DEM: the LAMMPS deck's model and step, in numpy.

A step mirrors ``Verlet::run`` (src/verlet.cpp) with ``fix nve``:

1. ``FixNVE::initial_integrate``: v += dt/2 f/m, x += dt v;
2. ``Neighbor::decide``: rebuild when a particle moved more than skin/2 (then
   ``Domain::pbc`` wraps y into [0, L), an open boundary loses its particles,
   and the pair histories are carried over as ``FixNeighHistory`` does);
3. forces: ``PairGranular::compute`` (history updated: ``history_update = 1``), then
   the fixes' ``post_force`` in the deck's order: ``fix wall/gran`` (the walls),
   ``fix gravity`` (f_y += m * (-g)), an optional external force;
4. ``FixNVE::final_integrate``: v += dt/2 f/m.

Each :meth:`ReferenceDEM.run` starts, as each LAMMPS ``run`` does, with a setup
(``Verlet::setup``): wrap, rebuild, and forces with ``update->setupflag = 1``,
i.e. without updating tangential histories (``history_update = 0``).
The Gear integrator (the paper's) replaces 1 and 4 by predict / correct.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from granwaves.contact import LammpsContact
from granwaves.dem.forces import ContactModel, PairConstants, pair_forces, wall_forces
from granwaves.dem.integrators import Gear5, VelocityVerlet
from granwaves.dem.neighbors import (
    PairList,
    VerletList,
    build_pairs,
    transfer_history,
    wrap_periodic,
)
from granwaves.dem.state import ParticleState
from granwaves.dem.walls import WALL_GRAN_REGION, StraightWall, tube_walls
from granwaves.model.schema import DEFAULT_MASS
from granwaves.normal_law import normal_law

ExternalForce = Callable[["ReferenceDEM"], np.ndarray] | np.ndarray | None


class ReferenceDEM:
    """Discs in 2-D between straight walls, periodic (or open) along y, under gravity along -y.

    Parameters: particle arrays ``x`` (N, 2), ``v``, ``radius`` (and ``mass`` or the
    ``density`` with ``mass_convention``, "disc" or "sphere": ``particles.mass``); geometry:
    ``width`` (tube walls at x = 0 and W) or ``walls``; ``periodic_length`` L (y periodic in
    [0, L)) or None; ``pair_contact`` and ``wall_contact`` from
    :func:`granwaves.contact.map_to_lammps`; ``gravity`` g (cm/s^2, along -y); ``dt``;
    ``integrator`` ``"verlet"`` (LAMMPS ``fix nve``) or ``"gear5"``; ``skin`` and
    ``neigh_every`` as LAMMPS ``neighbor`` / ``neigh_modify``; ``list_skin`` (>= skin): a
    larger skin to build the pair list with, so that it is searched less often, with bit for
    bit the same forces (see ``VerletList``); ``outflow_below``: with y not periodic,
    particles below this height are removed at re-neighbouring (LAMMPS loses atoms leaving a
    fixed boundary then) and recorded in :attr:`removed`; ``remove_if`` a further hook
    ``f(dem) -> bool mask`` called then; ``external_force`` an (N, 2) array or ``f(dem) ->
    (N, 2)`` added after gravity (as ``fix addforce``; use the callable form when particles
    can be removed). Radius classes: ``types`` (N, LAMMPS atom types >= 1), ``pair_k_N`` (K,
    K) the Hertz k_N of each type pair and ``wall_k_N`` (K,) that of each type at a wall
    (indexed by type - 1), in place of the one k_N of ``pair_contact`` / ``wall_contact``
    (whose other coefficients all types share). ``tangential``: (pair, wall) law,
    "lammps" or "paper" (:class:`granwaves.dem.forces.ContactModel`).

    After :meth:`run`: :attr:`positions`, :attr:`velocities`, :attr:`forces` (total per
    atom, the f of the last half kick), :attr:`wall_forces` (per atom, all walls) and
    :attr:`wall_forces_per_wall`, :attr:`time`, :attr:`step`, :attr:`ids`, :attr:`removed`.
    """

    def __init__(
        self,
        x: np.ndarray,
        v: np.ndarray | None,
        radius: np.ndarray,
        *,
        pair_contact: LammpsContact,
        dt: float,
        wall_contact: LammpsContact | None = None,
        width: float | None = None,
        walls: list[StraightWall] | None = None,
        periodic_length: float | None = None,
        gravity: float = 0.0,
        integrator: str = "verlet",
        mass: np.ndarray | None = None,
        density: float = 1.0,
        ids: np.ndarray | None = None,
        skin: float = 0.1,
        list_skin: float | None = None,
        neigh_every: int = 1,
        outflow_below: float | None = None,
        remove_if: Callable[[ReferenceDEM], np.ndarray] | None = None,
        external_force: ExternalForce = None,
        gear_c0: float | None = None,
        types: np.ndarray | None = None,
        pair_k_N: np.ndarray | None = None,
        wall_k_N: np.ndarray | None = None,
        mass_convention: str = DEFAULT_MASS,
        tangential: tuple[str, str] = ("lammps", "lammps"),
    ) -> None:
        self.state = ParticleState.from_arrays(
            x, v, radius, mass, density, ids, types, mass_convention
        )
        self.pair_k_N = None if pair_k_N is None else np.asarray(pair_k_N, dtype=float)
        self.wall_k_N = None if wall_k_N is None else np.asarray(wall_k_N, dtype=float)
        ntypes = int(self.state.types.max()) if self.state.n else 1
        if self.pair_k_N is not None and (
            self.pair_k_N.ndim != 2
            or self.pair_k_N.shape[0] != self.pair_k_N.shape[1]
            or self.pair_k_N.shape[0] < ntypes
            or not np.array_equal(self.pair_k_N, self.pair_k_N.T)
        ):
            raise ValueError("pair_k_N must be a symmetric (K, K) table covering every type")
        if self.wall_k_N is not None and (self.wall_k_N.ndim != 1 or len(self.wall_k_N) < ntypes):
            raise ValueError("wall_k_N must hold one k_N per type")
        if width is not None and walls is not None:
            raise ValueError("give either width (tube walls) or walls, not both")
        self.walls: list[StraightWall] = (
            tube_walls(width) if width is not None else list(walls or [])
        )
        if self.walls and wall_contact is None:
            raise ValueError("walls need a wall_contact model")
        if periodic_length is not None and periodic_length <= 0:
            raise ValueError(f"periodic length must be positive, got {periodic_length}")
        if periodic_length is not None and outflow_below is not None:
            raise ValueError("an open (outflow) boundary cannot be periodic")
        if dt <= 0:
            raise ValueError(f"dt must be positive, got {dt}")
        self.length = None if periodic_length is None else float(periodic_length)
        self.pair_model = ContactModel.from_lammps(pair_contact, tangential[0])
        self.wall_model = (
            ContactModel.from_lammps(wall_contact, tangential[1]) if wall_contact else None
        )
        self.gravity = float(gravity)
        self.dt = float(dt)
        self.outflow_below = outflow_below
        self.remove_if = remove_if
        self.external_force = external_force
        if integrator == "verlet":
            self.integrator: VelocityVerlet | Gear5 = VelocityVerlet(dt)
        elif integrator == "gear5":
            self.integrator = Gear5(dt) if gear_c0 is None else Gear5(dt, gear_c0)
        else:
            raise ValueError(f"unknown integrator {integrator!r} (verlet | gear5)")
        self.neighbors = VerletList(skin, self.length, neigh_every, list_skin)
        self.step = 0
        self.removed: list[tuple[int, np.ndarray]] = []
        n = self.state.n
        self.pairs: PairList | None = None
        self.pair_history: np.ndarray | None = None
        self._pair_const: PairConstants | None = None
        whist = self.wall_model is not None and self.wall_model.history and self.walls
        self.wall_history = np.zeros((len(self.walls), n, 2)) if whist else None
        self.forces = np.zeros((n, 2))
        self.wall_forces_per_wall = np.zeros((len(self.walls), n, 2))
        self._dtfm = np.zeros(n)
        self._update_mass_terms()
        self._wall_k_N = self.particle_wall_k_N()
        self._gear_ready = False
        #: the largest pair and wall overlap (cm) of every force evaluation so far
        self.overlap_record = np.zeros(2)
        #: True: :attr:`pair_virial` holds each force evaluation's per-disc pair virial
        self.record_virial = False
        #: (N, 3) xx, yy, xy of ``compute stress/atom NULL pair`` (``run.dump_stress``)
        self.pair_virial: np.ndarray | None = None

    # ---- read-only views -------------------------------------------------
    @property
    def positions(self) -> np.ndarray:
        return self.state.x

    @property
    def velocities(self) -> np.ndarray:
        return self.state.v

    @property
    def radius(self) -> np.ndarray:
        return self.state.radius

    @property
    def mass(self) -> np.ndarray:
        return self.state.mass

    @property
    def ids(self) -> np.ndarray:
        return self.state.ids

    @property
    def types(self) -> np.ndarray:
        return self.state.types

    @property
    def n(self) -> int:
        return self.state.n

    def particle_wall_k_N(self) -> np.ndarray | None:
        """Each particle's wall k_N (its type's), or None for the one ``wall_contact`` k_N."""
        return None if self.wall_k_N is None else self.wall_k_N[self.state.types - 1]

    @property
    def time(self) -> float:
        return self.step * self.dt

    @property
    def wall_forces(self) -> np.ndarray:
        """Per-atom force of all walls (N, 2): ``fix wall/gran ... contacts`` columns 2-3."""
        return self.wall_forces_per_wall.sum(axis=0)

    def contact_histories(self) -> dict[tuple[int, int], np.ndarray]:
        """Non-zero pair tangential histories keyed by (id_i, id_j), id_i < id_j."""
        if self.pair_history is None or self.pairs is None:
            return {}
        ids = self.state.ids
        nz = np.flatnonzero(np.any(self.pair_history != 0.0, axis=1))
        return {
            (int(ids[self.pairs.i[k]]), int(ids[self.pairs.j[k]])): self.pair_history[k].copy()
            for k in nz
        }

    # ---- internals -------------------------------------------------------
    def _update_mass_terms(self) -> None:
        if isinstance(self.integrator, VelocityVerlet):
            self._dtfm = self.integrator.dtf / self.state.mass  # FixNVE: dtfm = dtf / rmass

    def _wrap(self, x: np.ndarray) -> None:
        """``Domain::pbc`` on y, in place."""
        if self.length is not None:
            x[:, 1] = wrap_periodic(x[:, 1], self.length)

    def _remove_lost(self, x: np.ndarray) -> np.ndarray | None:
        """Open boundary: mask of particles kept, or None when nothing leaves."""
        lost = np.zeros(self.state.n, bool)
        if self.outflow_below is not None:
            lost |= x[:, 1] < self.outflow_below
        if self.remove_if is not None:
            lost |= np.asarray(self.remove_if(self), bool)
        if not lost.any():
            return None
        self.removed.append((self.step, self.state.ids[lost].copy()))
        keep = ~lost
        self.state.keep(keep)
        if self.wall_history is not None:
            self.wall_history = self.wall_history[:, keep]
        self.forces = self.forces[keep]
        self.wall_forces_per_wall = self.wall_forces_per_wall[:, keep]
        self._update_mass_terms()
        self._wall_k_N = self.particle_wall_k_N()
        return keep

    def _reneighbor(self, x: np.ndarray) -> np.ndarray | None:
        """Wrap, drop lost particles, rebuild the list, carry the histories over."""
        self._wrap(x)  # in place: for Gear, x is the Nordsieck position row itself
        keep = self._remove_lost(x) if (self.outflow_below is not None or self.remove_if) else None
        if keep is not None and isinstance(self.integrator, Gear5):
            self.integrator.keep(keep)
            x = self.integrator.r[0]
        elif keep is not None:
            x = self.state.x
        if keep is None and self.neighbors.reuse(x):
            self.pairs = self.neighbors.pairs  # same pairs, renewed image shifts
            return keep
        old, old_hist = self.pairs, self.pair_history
        new = self.neighbors.build(x, self.state.radius, self.state.ids)
        if self.pair_model.history:
            if old is None or old_hist is None:
                self.pair_history = np.zeros((new.size, 2))
            else:
                self.pair_history = transfer_history(old, old_hist, new)
        self.pairs = new
        self._pair_const = PairConstants.of(
            new, self.state.radius, self.state.mass, self.state.types, self.pair_k_N
        )
        return keep

    def _virial_buffer(self, n: int) -> np.ndarray | None:
        """A fresh (n, 3) :attr:`pair_virial` when :attr:`record_virial`, else None."""
        if not self.record_virial:
            return None
        self.pair_virial = np.zeros((n, 3))
        return self.pair_virial

    def _compute_forces(self, x: np.ndarray, v: np.ndarray, history_update: bool) -> np.ndarray:
        """Pair forces, then walls, gravity and the external force (the deck's fix order)."""
        assert self.pairs is not None and self._pair_const is not None
        f = pair_forces(
            self.pair_model,
            self.pairs,
            self._pair_const,
            x,
            v,
            self.pair_history,
            self.dt,
            history_update,
            self.overlap_record[:1],
            self._virial_buffer(len(x)),
        )
        if self.walls:
            assert self.wall_model is not None
            wf = wall_forces(
                self.wall_model,
                self.walls,
                x,
                v,
                self.state.radius,
                self.state.mass,
                self.wall_history,
                self.dt,
                history_update,
                self._wall_k_N,
            )
            self.wall_forces_per_wall = wf
            self._record_wall_overlap(x)
            for k in range(len(self.walls)):
                f += wf[k]
        if self.gravity != 0.0:
            f[:, 1] += self.state.mass * (-self.gravity)  # FixGravity: f += massone * yacc
        if self.external_force is not None:
            ext = self.external_force
            f += ext(self) if callable(ext) else np.asarray(ext)
        self.forces = f
        return f

    def _record_wall_overlap(self, x: np.ndarray) -> None:
        """Raise ``overlap_record[1]`` to the largest r - (distance to a wall) (cm)."""
        if not len(x):
            return
        d = np.min([w.signed_distance(x) for w in self.walls], axis=0)
        self.overlap_record[1] = max(self.overlap_record[1], float(np.max(self.state.radius - d)))

    def setup(self) -> None:
        """``Verlet::setup``: pbc, neighbour build, forces without history update."""
        x = self.state.x
        if isinstance(self.integrator, Gear5) and self._gear_ready:
            return
        self._reneighbor(x)
        x = self.state.x
        f = self._compute_forces(x, self.state.v, history_update=False)
        if isinstance(self.integrator, Gear5):
            self.integrator.initialize(self.state.x, self.state.v, f / self.state.mass[:, None])
            self._gear_ready = True

    def _step_verlet(self) -> None:
        integ = self.integrator
        assert isinstance(integ, VelocityVerlet)
        st = self.state
        integ.initial_integrate(st.x, st.v, self.forces, self._dtfm)
        if self.neighbors.needs_rebuild(st.x):
            self._reneighbor(st.x)
        f = self._compute_forces(st.x, st.v, history_update=True)
        integ.final_integrate(st.v, f, self._dtfm)

    def _step_gear(self) -> None:
        integ = self.integrator
        assert isinstance(integ, Gear5) and integ.r is not None
        xp, vp = integ.predict()
        if self.neighbors.needs_rebuild(xp):
            self._reneighbor(xp)
            xp, vp = integ.r[0], integ.r[1] / integ.dt
        f = self._compute_forces(xp, vp, history_update=True)
        x, v = integ.correct(f / self.state.mass[:, None])
        self.state.x = x.copy()
        self.state.v = v.copy()

    def run(
        self,
        nsteps: int,
        callback: Callable[[ReferenceDEM], None] | None = None,
        every: int = 1,
        setup: bool = True,
    ) -> None:
        """Advance ``nsteps`` steps; ``callback(dem)`` is called after every ``every``-th
        step (counted on the global step number, like a LAMMPS dump).

        ``setup = False`` continues the previous call without a new setup, as LAMMPS
        ``run N pre no`` does: ``run(a); run(b, setup=False)`` equals ``run(a + b)``.

        With ``"verlet"`` every call starts with :meth:`setup`, as every LAMMPS ``run``
        does (forces recomputed from the full-step velocities, histories not updated),
        so ``run(a); run(b)`` equals LAMMPS ``run a`` then ``run b``, not ``run a+b``.
        With ``"gear5"`` only the first call sets up; the Nordsieck state carries over.
        """
        if nsteps < 0:
            raise ValueError("nsteps must be >= 0")
        if every < 1:
            raise ValueError("every must be >= 1")
        if setup:
            self.setup()
        step = self._step_verlet if isinstance(self.integrator, VelocityVerlet) else self._step_gear
        for _ in range(nsteps):
            self.step += 1
            step()
            if callback is not None and self.step % every == 0:
                callback(self)

    # ---- diagnostics -----------------------------------------------------
    def kinetic_energy(self) -> float:
        v = self.state.v
        return float(0.5 * np.sum(self.state.mass * (v[:, 0] ** 2 + v[:, 1] ** 2)))

    def elastic_energy(self) -> float:
        """Elastic energy stored in the contacts (Hertz: (2/5) k_N sqrt(R_eff) delta**2.5
        each; the normal law's :meth:`~granwaves.normal_law.NormalLaw.energy`)."""
        st = self.state
        e = 0.0
        if st.n >= 2:
            p = build_pairs(st.x, st.radius, st.ids, 0.0, self.length)
            dx = st.x[p.i, 0] - st.x[p.j, 0]
            dy = st.x[p.i, 1] - (st.x[p.j, 1] + p.shift)
            radsum = st.radius[p.i] + st.radius[p.j]
            delta = np.clip(radsum - np.sqrt(dx * dx + dy * dy), 0.0, None)
            reff = st.radius[p.i] * st.radius[p.j] / radsum
            k_N = self.pair_model.k_N
            if self.pair_k_N is not None:
                k_N = self.pair_k_N[st.types[p.i] - 1, st.types[p.j] - 1]
            e += float(np.sum(normal_law(self.pair_model.normal).energy(k_N, reff, delta)))
        if self.walls and self.wall_model is not None:
            for w in self.walls:
                d = w.signed_distance(st.x)
                if w.style == WALL_GRAN_REGION:  # one-sided: only from the inward side
                    d = np.where(d >= 0.0, d, np.inf)
                delta = np.clip(st.radius - np.abs(d), 0.0, None)
                k_N = self.wall_model.k_N if self._wall_k_N is None else self._wall_k_N
                law = normal_law(self.wall_model.normal)
                e += float(np.sum(law.energy(k_N, st.radius, delta)))
        return e

    def potential_energy(self) -> float:
        """Gravitational energy sum m g y (meaningful only while y is not wrapped)."""
        return float(self.gravity * np.sum(self.state.mass * self.state.x[:, 1]))
