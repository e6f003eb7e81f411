"""Ready-made set-ups for validation and benchmarks: collisions, a disc on a floor, the tube.

Paper parameters (section "Interactions between particles" and the MD paragraphs):
kn = 1e6 between discs and 5e6 at walls, kt = 1e4, gamma_n = gamma_t = 500,
mean radius 0.1 (sd 0.02), areal density 1, g = 981, dt = 5e-5. ``k_N`` is mapped at
``r_ref = r_mean / 2`` for pairs and ``r_mean`` for walls (:mod:`granwaves.contact`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwaves.contact import ContactLaw, LammpsContact, map_to_lammps
from granwaves.dem.simulation import ReferenceDEM
from granwaves.dem.state import gaussian_radii, spread_without_overlap
from granwaves.dem.walls import StraightWall
from granwaves.geometry import disc_mass

R_MEAN = 0.1
R_SD = 0.02
GRAVITY = 981.0
DT = 5.0e-5


def paper_contacts(
    mu: float = 0.0,
    gamma_n: float = 500.0,
    gamma_t: float = 500.0,
    kn_pair: float = 1.0e6,
    kn_wall: float = 5.0e6,
    kt: float = 1.0e4,
    r_mean: float = R_MEAN,
) -> tuple[LammpsContact, LammpsContact]:
    """(pair, wall) LAMMPS coefficients of the paper's law."""
    pair = map_to_lammps(ContactLaw(kn_pair, kt, gamma_n, gamma_t, mu), r_mean / 2)
    wall = map_to_lammps(ContactLaw(kn_wall, kt, gamma_n, gamma_t, mu), r_mean)
    return pair, wall


@dataclass(frozen=True)
class MeasuredContact:
    """Restitution (normal relative speed out / in) and contact time of one DEM collision."""

    restitution: float
    contact_time: float
    max_overlap: float


def _crossings(overlap: np.ndarray, dt: float) -> tuple[float, float]:
    """Times where the overlap turns positive and back, by linear interpolation."""
    pos = np.flatnonzero(overlap > 0.0)
    if len(pos) == 0 or pos[0] == 0 or pos[-1] == len(overlap) - 1:
        raise RuntimeError("the contact must start and end inside the recorded window")
    k0, k1 = pos[0], pos[-1]
    t0 = dt * (k0 - 1) - overlap[k0 - 1] * dt / (overlap[k0] - overlap[k0 - 1])
    t1 = dt * k1 - overlap[k1] * dt / (overlap[k1 + 1] - overlap[k1])
    return t0, t1


def head_on_pair(
    pair: LammpsContact,
    v_rel: float,
    dt: float,
    radii: tuple[float, float] = (0.1, 0.12),
    integrator: str = "verlet",
    gap: float = 1.0e-4,
) -> ReferenceDEM:
    """Two discs on the x axis approaching at relative speed ``v_rel``, zero momentum."""
    r = np.array(radii, dtype=float)
    m = disc_mass(r, 1.0)
    x = np.array([[0.0, 0.0], [r[0] + r[1] + gap, 0.0]])
    v = np.array([[v_rel * m[1] / (m[0] + m[1]), 0.0], [-v_rel * m[0] / (m[0] + m[1]), 0.0]])
    return ReferenceDEM(x, v, r, pair_contact=pair, dt=dt, integrator=integrator)


def measure_pair_collision(dem: ReferenceDEM, duration: float) -> MeasuredContact:
    """Run a :func:`head_on_pair` through its collision; interpolate contact start / end."""
    radsum = float(dem.radius[0] + dem.radius[1])
    v_in = float(dem.velocities[0, 0] - dem.velocities[1, 0])
    overlap = [radsum - float(dem.positions[1, 0] - dem.positions[0, 0])]

    def record(d: ReferenceDEM) -> None:
        overlap.append(radsum - float(d.positions[1, 0] - d.positions[0, 0]))

    dem.run(int(round(duration / dem.dt)), record)
    t0, t1 = _crossings(np.array(overlap), dem.dt)
    v_out = float(dem.velocities[1, 0] - dem.velocities[0, 0])
    return MeasuredContact(v_out / v_in, t1 - t0, max(overlap))


def wall_bounce(
    wall: LammpsContact,
    pair: LammpsContact,
    v_in: float,
    dt: float,
    radius: float = 0.1,
    width: float = 1.0,
    integrator: str = "verlet",
    gap: float = 1.0e-4,
) -> ReferenceDEM:
    """One disc in the tube moving at ``v_in`` towards the wall x = 0 (no gravity)."""
    x = np.array([[radius + gap, 0.5]])
    v = np.array([[-v_in, 0.0]])
    return ReferenceDEM(
        x,
        v,
        [radius],
        pair_contact=pair,
        wall_contact=wall,
        width=width,
        dt=dt,
        integrator=integrator,
    )


def measure_wall_bounce(dem: ReferenceDEM, duration: float) -> MeasuredContact:
    """Run a :func:`wall_bounce`; contact with the wall x = 0 from the overlap r - x."""
    r = float(dem.radius[0])
    v_in = -float(dem.velocities[0, 0])
    overlap = [r - float(dem.positions[0, 0])]

    def record(d: ReferenceDEM) -> None:
        overlap.append(r - float(d.positions[0, 0]))

    dem.run(int(round(duration / dem.dt)), record)
    t0, t1 = _crossings(np.array(overlap), dem.dt)
    return MeasuredContact(float(dem.velocities[0, 0]) / v_in, t1 - t0, max(overlap))


def disc_on_floor(
    wall: LammpsContact,
    pair: LammpsContact,
    dt: float,
    overlap: float,
    radius: float = 0.1,
    gravity: float = GRAVITY,
    push: float = 0.0,
    integrator: str = "verlet",
) -> ReferenceDEM:
    """A disc at rest on the floor y = 0 (a straight wall) with the given overlap, under
    gravity, pushed along +x by a constant force ``push`` (``fix addforce``)."""
    floor = [StraightWall((0.0, 0.0), (0.0, 1.0), name="floor")]
    x = np.array([[0.0, radius - overlap]])
    return ReferenceDEM(
        x,
        None,
        [radius],
        pair_contact=pair,
        wall_contact=wall,
        walls=floor,
        gravity=gravity,
        dt=dt,
        integrator=integrator,
        external_force=np.array([[push, 0.0]]),
    )


def paper_tube(
    n: int = 225,
    width: float = 1.0,
    length: float = 15.0,
    mu: float = 0.0,
    integrator: str = "verlet",
    seed: int = 1,
    speed: float = 50.0,
) -> ReferenceDEM:
    """The paper's tube (Fig. mdtube): discs spread at random without overlap, with
    Gaussian velocities of sd ``speed`` (discs at rest would fall together untouched)."""
    rng = np.random.default_rng(seed)
    radius = gaussian_radii(n, R_MEAN, R_SD, rng)
    x = spread_without_overlap(radius, width, length, rng)
    v = rng.normal(0.0, speed, (n, 2))
    pair, wall = paper_contacts(mu)
    return ReferenceDEM(
        x,
        v,
        radius,
        pair_contact=pair,
        wall_contact=wall,
        width=width,
        periodic_length=length,
        gravity=GRAVITY,
        dt=DT,
        integrator=integrator,
    )
