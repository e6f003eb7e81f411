"""The paper's contact law (eqs. ``eq:fnormal``, ``eq:fshear``) and its LAMMPS mapping.

The paper's normal force is ``kn * delta**1.5 - gamma_n * m_eff * v_n``. LAMMPS
``pair_style granular`` with ``hertz`` computes ``k_N * sqrt(R_eff) * delta**1.5``
and, with ``damping mass_velocity``, a damping force ``eta_n0 * m_eff * v_n``.
We take ``k_N = kn / sqrt(R_ref)`` with ``R_ref`` the effective radius of the
mean pair (``r_mean / 2`` between particles, ``r_mean`` at a wall, where
``R_eff = r_i``), so the elastic force is exact for mean-sized contacts and off
by the factor ``sqrt(R_eff / R_ref)`` otherwise (see :func:`hertz_force_error`).

Radius classes (``run.radius_classes = K >= 1``) make the law paper-exact to a
known tolerance: the discs are split into K classes by radius
(:func:`radius_classes`), class c gets a reference radius r_c, type pair (a, b)
gets ``k_N = kn / sqrt(R_ref(a, b))`` with ``R_ref(a, b) = r_a r_b / (r_a + r_b)``
and a wall ``k_N = wall_kn / sqrt(r_c)``; the largest force error the classes
leave is :func:`class_force_errors` (the single mean mapping's is
:func:`mean_mapping_errors`).

Tangential (paper eq. ``eq:fshear``):

* ``mu == 0``: only the viscous shear term ``-gamma_t * m_eff * v_t``. LAMMPS
  ``tangential linear_nohistory x_gammat mu_s`` gives ``-min(mu_s |F_n|,
  x_gammat * eta_n0 * m_eff * |v_t|)``; with ``x_gammat = gamma_t / gamma_n`` and
  ``mu_s = NO_CAP_MU`` (an effectively infinite Coulomb cap) it is exact.
* ``mu > 0``: ``tangential linear_history k_t x_gammat mu``: a history spring
  plus damping, the *sum* capped at ``mu |F_n|``. The paper caps only the spring
  and never truncates its displacement, so the two agree exactly only for
  ``gamma_t = 0`` while sliding is one-directional (see README).

Everything here is pure (no I/O); :mod:`granwaves.deck` and the reference DEM
both read the same :class:`LammpsContact`, so the two engines cannot drift apart.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from granwaves.normal_law import DEFAULT_NORMAL, DampedContact, Hertz, normal_law

#: "Effectively infinite" Coulomb coefficient for the mu = 0 viscous-shear mapping.
NO_CAP_MU = 1.0e30


@dataclass(frozen=True)
class ContactLaw:
    """One side of the paper's contact law (particle-particle or particle-wall): the
    ``[contact]`` or ``[wall]`` table. ``tangential``: "lammps" (linear_history, what the
    deck says) or "paper" (eq. eq:fshear's total-displacement law: the numpy engine only).
    ``normal``: the normal submodel (contact.normal: :data:`granwaves.normal_law.NORMAL_LAWS`);
    ``model``: contact.model (``"hertz_mindlin"``: :mod:`granwaves.material_law` instead)."""

    kn: float
    kt: float
    gamma_n: float
    gamma_t: float
    mu: float
    tangential: str = "lammps"
    normal: str = DEFAULT_NORMAL
    model: str = "paper"  # contact.model: "paper" (this law) | "hertz_mindlin"


@dataclass(frozen=True)
class LammpsContact:
    """Coefficients of ``pair_style granular`` / ``fix wall/gran granular``.

    ``tangential`` is ``"linear_nohistory"`` (mu = 0) or ``"linear_history"``.
    ``r_ref`` is the effective radius at which the mapped force is the paper's
    (``k_N * sqrt(r_ref) == kn`` for Hertz); ``normal`` the normal law's name.
    """

    k_N: float
    eta_n0: float
    tangential: str
    k_t: float
    x_gammat: float
    mu: float
    r_ref: float
    normal: str = DEFAULT_NORMAL

    def lammps_args(self) -> str:
        """The model words after ``granular`` (pair_coeff or fix wall/gran)."""
        word = normal_law(self.normal).lammps_word
        normal = f"{word} {self.k_N:.17g} {self.eta_n0:.17g} damping mass_velocity"
        if self.tangential == "linear_nohistory":
            tang = f"tangential linear_nohistory {self.x_gammat:.17g} {self.mu:.17g}"
        else:
            tang = f"tangential linear_history {self.k_t:.17g} {self.x_gammat:.17g} {self.mu:.17g}"
        return f"{normal} {tang}"

    def as_dict(self) -> dict:
        return asdict(self)


def map_to_lammps(law: ContactLaw, r_ref: float) -> LammpsContact:
    """Map the paper's law onto LAMMPS's granular models at effective radius ``r_ref``.

    Raises ``ValueError`` where no mapping exists (``gamma_n = 0`` with ``gamma_t > 0``:
    LAMMPS scales tangential damping by the normal one).
    """
    if r_ref <= 0:
        raise ValueError(f"reference radius must be positive, got {r_ref}")
    if law.gamma_n == 0:
        if law.gamma_t != 0:
            raise ValueError(
                "gamma_t > 0 needs gamma_n > 0: LAMMPS sets the tangential damping "
                "as x_gammat * gamma_n"
            )
        x_gammat = 0.0
    else:
        x_gammat = law.gamma_t / law.gamma_n
    k_N = normal_law(law.normal).k_N(law.kn, r_ref)
    if law.mu == 0:
        return LammpsContact(
            k_N, law.gamma_n, "linear_nohistory", 0.0, x_gammat, NO_CAP_MU, r_ref, law.normal
        )
    return LammpsContact(
        k_N, law.gamma_n, "linear_history", law.kt, x_gammat, law.mu, r_ref, law.normal
    )


def hertz_force_error(r_eff: float, r_ref: float) -> float:
    """Relative error of the mapped elastic force for a pair of effective radius ``r_eff``.

    LAMMPS gives ``kn * sqrt(r_eff / r_ref) * delta**1.5``; the paper ``kn * delta**1.5``.
    """
    return math.sqrt(r_eff / r_ref) - 1.0


def hertz_contact_time(kn: float, m_eff: float, v_impact: float) -> float:
    """Duration of an undamped Hertz contact (:meth:`granwaves.normal_law.Hertz.contact_time`)."""
    return normal_law(Hertz.name).contact_time(kn, m_eff, v_impact)


def hertz_max_overlap(kn: float, m_eff: float, v_impact: float) -> float:
    """Largest overlap of an undamped Hertz contact at impact speed ``v_impact``."""
    return normal_law(Hertz.name).max_overlap(kn, m_eff, v_impact)


def hertz_collision_ode(
    stiff: float, gamma: float, v_impact: float, horizon: float, rtol: float, atol: float
):
    """The Hertz collision ODE (:meth:`granwaves.normal_law.NormalLaw.collision_ode`)."""
    return normal_law(Hertz.name).collision_ode(stiff, gamma, v_impact, horizon, rtol, atol)


def damped_contact(
    kn: float, gamma_n: float, m_eff: float, v_impact: float, normal: str = DEFAULT_NORMAL
) -> DampedContact:
    """One head-on contact ``m_eff d'' = -F_e(d) - gamma_n m_eff d'`` of the normal law
    ``normal`` (:meth:`granwaves.normal_law.NormalLaw.collision`)."""
    return normal_law(normal).collision(kn, gamma_n, m_eff, v_impact)


def contact_timescale(
    kn: float, gamma_n: float, m_eff: float, v_impact: float, normal: str = DEFAULT_NORMAL
) -> float:
    """The time a step must resolve: min(2 t_peak, 1 / (2 gamma_n)).

    2 t_peak is the damped contact's elastic time scale; 1 / (2 gamma_n) caps it
    where damping is strong (explicit integration of the damping force needs
    gamma_n dt << 1: the paper kept gamma_n dt ~ 0.03, 5e-5 at 500 and 1e-5 at 3e3).
    """
    t = 2.0 * damped_contact(kn, gamma_n, m_eff, v_impact, normal).t_peak
    return min(t, 0.5 / gamma_n) if gamma_n > 0 else t


# ---- radius classes: the paper's kn * delta**1.5 by atom types ---------------------


@dataclass(frozen=True)
class RadiusClasses:
    """K radius classes of a packing: bins, members' bounds, reference radii, types.

    The bins split ``[r_min, r_max]`` of the radii geometrically (equal width in
    ``log r``: :func:`geometric_class_edges`). Class c holds the radii in
    ``[edges[c], edges[c+1])`` (the last bin closed); its bounds ``lower[c]``,
    ``upper[c]`` are the smallest and largest member radius (an empty class keeps its
    bin edges, and contributes no contacts and no error), and its reference radius is
    the minimax one ``r_c = ((sqrt(lower) + sqrt(upper)) / 2)**2``
    (:func:`minimax_reference_radius`). ``types`` are the LAMMPS atom types (class + 1).
    """

    edges: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    r_ref: tuple[float, ...]
    counts: tuple[int, ...]
    types: np.ndarray = field(compare=False, repr=False)

    @property
    def k(self) -> int:
        return len(self.r_ref)


def geometric_class_edges(r_min: float, r_max: float, k: int) -> np.ndarray:
    """``k + 1`` bin edges ``r_min (r_max / r_min)**(c / k)``, first and last exact.

    Why geometric: the worst relative force error of a class whose radii span
    ``[lo, hi]`` (at its minimax reference radius) is ``(sqrt(q) - 1) / (sqrt(q) + 1)``,
    ``q = hi / lo``, a function of the ratio alone; K classes covering ``[r_min, r_max]``
    minimise the largest one when every class has the same ratio
    ``q = (r_max / r_min)**(1 / K)``. ``R_eff`` is homogeneous of degree one in the two
    radii, so every class *pair* then has the same ratio q too, and the same error:
    geometric bins are minimax for pairs and walls at once. (Equal-width bins leave
    the small-radius classes with the largest ratio; equal-count quantile classes
    the tails: both are worse, see :func:`class_force_errors`.)
    """
    if k < 1:
        raise ValueError(f"need at least one class, got {k}")
    if not 0 < r_min <= r_max:
        raise ValueError(f"need 0 < r_min <= r_max, got {r_min}, {r_max}")
    edges = r_min * (r_max / r_min) ** (np.arange(k + 1) / k)
    edges[0], edges[-1] = r_min, r_max
    return edges


def minimax_reference_radius(lo: float, hi: float) -> float:
    """The r_c minimising ``max |sqrt(r / r_c) - 1|`` over ``r`` in ``[lo, hi]``.

    ``1 - sqrt(lo / r_c) = sqrt(hi / r_c) - 1`` gives ``sqrt(r_c) = (sqrt(lo) + sqrt(hi)) / 2``;
    ``lo == hi`` gives ``r_c = lo`` (to rounding): a class of one radius is exact.
    """
    return ((math.sqrt(lo) + math.sqrt(hi)) / 2.0) ** 2


def radius_classes(radii: np.ndarray, k: int) -> RadiusClasses:
    """Split ``radii`` into ``k`` geometric classes (see :class:`RadiusClasses`)."""
    radii = np.asarray(radii, dtype=float)
    if k < 1 or len(radii) < k:
        raise ValueError(f"need 1 <= k <= {len(radii)} (the number of discs), got {k}")
    return classes_from_edges(
        radii, geometric_class_edges(float(radii.min()), float(radii.max()), k)
    )


def classes_from_edges(radii: np.ndarray, edges: np.ndarray) -> RadiusClasses:
    """Classes ``[edges[c], edges[c+1])`` (the last closed) of ``radii``, members' bounds
    and minimax reference radii; any increasing edges (e.g. to compare bin schemes)."""
    radii = np.asarray(radii, dtype=float)
    edges = np.asarray(edges, dtype=float)
    k = len(edges) - 1
    cls = np.searchsorted(edges[1:-1], radii, side="right")
    lower, upper, counts = [], [], []
    for c in range(k):
        members = radii[cls == c]
        counts.append(len(members))
        if len(members):
            lower.append(float(members.min()))
            upper.append(float(members.max()))
        else:
            lower.append(float(edges[c]))
            upper.append(float(edges[c + 1]))
    r_ref = tuple(minimax_reference_radius(lo, hi) for lo, hi in zip(lower, upper, strict=True))
    return RadiusClasses(
        tuple(float(e) for e in edges),
        tuple(lower),
        tuple(upper),
        r_ref,
        tuple(counts),
        (cls + 1).astype(np.int64),
    )


def effective_radius(r_i: float, r_j: float) -> float:
    """``R_eff = r_i r_j / (r_i + r_j)``, evaluated as the deck's ``kN_a_b`` does."""
    return r_i * r_j / (r_i + r_j)


def class_pair_k_N(kn: float, r_a: float, r_b: float, normal: str = DEFAULT_NORMAL) -> float:
    """``kn / sqrt(R_ref(a, b))`` (Hertz): the operations of the deck's ``kN_a_b`` in their
    order."""
    return normal_law(normal).k_N(kn, r_a * r_b / (r_a + r_b))


def class_wall_k_N(kn: float, r_c: float, normal: str = DEFAULT_NORMAL) -> float:
    """``wall_kn / sqrt(r_c)`` (Hertz): the deck's ``kN_wall_c`` (R_eff = r_i at a wall)."""
    return normal_law(normal).k_N(kn, r_c)


@dataclass(frozen=True)
class ClassErrors:
    """Largest ``|sqrt(R_eff / R_ref) - 1|`` per class pair (K, K) and per wall class (K,).

    NaN for an empty class; ``pair`` and ``wall`` are the maxima over the rest.
    """

    pair_matrix: np.ndarray = field(compare=False)
    wall_by_class: np.ndarray = field(compare=False)
    pair: float
    wall: float


def class_force_errors(classes: RadiusClasses, normal: str = DEFAULT_NORMAL) -> ClassErrors:
    """The largest relative elastic-force error the classes leave.

    Between discs of classes a and b, LAMMPS gives ``kn delta**1.5 sqrt(R_eff / R_ref(a, b))``.
    ``R_eff`` grows with both radii, so over ``r_i`` in ``[lower_a, upper_a]`` and ``r_j``
    in ``[lower_b, upper_b]`` the error is largest at ``(lower_a, lower_b)`` or
    ``(upper_a, upper_b)``; at a wall (``R_eff = r_i``) at ``lower_c`` or ``upper_c``.
    """
    err = normal_law(normal).force_error
    k = classes.k
    lo, hi, ref = classes.lower, classes.upper, classes.r_ref
    filled = [n > 0 for n in classes.counts]
    pair = np.full((k, k), np.nan)
    wall = np.full(k, np.nan)
    for a in range(k):
        if not filled[a]:
            continue
        wall[a] = max(abs(err(lo[a], ref[a])), abs(err(hi[a], ref[a])))
        for b in range(k):
            if not filled[b]:
                continue
            r_ref = effective_radius(ref[a], ref[b])
            pair[a, b] = max(
                abs(err(effective_radius(lo[a], lo[b]), r_ref)),
                abs(err(effective_radius(hi[a], hi[b]), r_ref)),
            )
    return ClassErrors(pair, wall, float(np.nanmax(pair)), float(np.nanmax(wall)))


def mean_mapping_errors(
    r_min: float, r_max: float, r_mean: float, normal: str = DEFAULT_NORMAL
) -> tuple[float, float]:
    """(pair, wall) largest error of the single mapping at the mean radius (K = 0).

    Pairs: ``R_ref = r_mean / 2`` against ``R_eff`` in ``[r_min / 2, r_max / 2]``; walls:
    ``r_mean`` against ``[r_min, r_max]``.
    """
    err = normal_law(normal).force_error
    pair = max(
        abs(err(effective_radius(r_min, r_min), r_mean / 2.0)),
        abs(err(effective_radius(r_max, r_max), r_mean / 2.0)),
    )
    wall = max(abs(err(r_min, r_mean)), abs(err(r_max, r_mean)))
    return pair, wall


def geometric_class_bound(r_min: float, r_max: float, k: int) -> float:
    """``(sqrt(q) - 1) / (sqrt(q) + 1)``, ``q = (r_max / r_min)**(1 / k)``: the largest error
    of k geometric classes at their bin edges; the members' bounds can only lower it."""
    sq = (r_max / r_min) ** (0.5 / k)
    return (sq - 1.0) / (sq + 1.0)


def contact_classes_summary(
    radii: np.ndarray,
    k: int,
    r_mean: float,
    kn: float | None = None,
    wall_kn: float | None = None,
    normal: str = DEFAULT_NORMAL,
) -> dict:
    """The manifest's ``contact_classes``: K, bounds, reference radii and largest errors.

    Always holds the single mean mapping's errors (``mean_mapping``) for comparison;
    for K >= 1 also the classes (geometric bins), their members' bounds, counts,
    reference radii, the largest pair and wall errors, and (given ``kn``, ``wall_kn``)
    the k_N per type pair and per wall class as the deck computes them.
    """
    radii = np.asarray(radii, dtype=float)
    r_min, r_max = float(radii.min()), float(radii.max())
    mean_pair, mean_wall = mean_mapping_errors(r_min, r_max, r_mean, normal)
    out: dict = {
        "K": int(k),
        "radius_range": [r_min, r_max],
        "mean_mapping": {
            "reference_radius": r_mean,
            "largest_pair_error": mean_pair,
            "largest_wall_error": mean_wall,
        },
    }
    if k == 0:
        out.update(largest_pair_error=mean_pair, largest_wall_error=mean_wall)
        return out
    classes = radius_classes(radii, k)
    err = class_force_errors(classes, normal)
    out.update(
        scheme="geometric bins over [r_min, r_max]; r_c = ((sqrt(lo) + sqrt(hi)) / 2)**2",
        bin_edges=list(classes.edges),
        class_bounds=[[lo, hi] for lo, hi in zip(classes.lower, classes.upper, strict=True)],
        counts=list(classes.counts),
        reference_radii=list(classes.r_ref),
        largest_pair_error=err.pair,
        largest_wall_error=err.wall,
        geometric_bound=geometric_class_bound(r_min, r_max, k) if r_max > r_min else 0.0,
    )
    if kn is not None:
        ref = classes.r_ref
        out["pair_k_N"] = [[class_pair_k_N(kn, ra, rb, normal) for rb in ref] for ra in ref]
    if wall_kn is not None:
        out["wall_k_N"] = [class_wall_k_N(wall_kn, r, normal) for r in classes.r_ref]
    return out
