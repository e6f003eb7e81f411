"""Contact forces of the paper's law as LAMMPS computes it (eqs. ``eq:fnormal``, ``eq:fshear``).

One vectorised kernel, :func:`granular_contact`, mirrors
``GranularModel::calculate_forces`` (src/GRANULAR/granular_model.cpp) for the
sub-models the deck uses:

* normal ``hertz``: ``Fne = k_N * a * delta`` with ``a = sqrt(R_eff * delta)``
  (``GranSubModNormalHertz::calculate_forces``), or ``hooke``: ``Fne = k_N * delta``
  (``GranSubModNormalHooke``; the law's :meth:`~granwaves.normal_law.NormalLaw.elastic`),
  ``Fncrit = |Fntot|``
  (``GranSubModNormal::set_fncrit``);
* ``damping mass_velocity``: ``damp_prefactor = eta_n0 * m_eff``,
  ``Fdamp = -damp_prefactor * vnnr`` (``GranSubModDampingMassVelocity``);
* ``tangential linear_nohistory x_gammat mu`` (``GranSubModTangentialLinearNoHistory``)
  or ``linear_history k_t x_gammat mu`` (``GranSubModTangentialLinearHistory``,
  with ``synchronized_verlet`` off, the default).

The relative velocity at the contact is ``vr - vn - (r_i w_i + r_j w_j) x n``; the
DEM does not rotate (``fix nve``), the spins stay 0 and the last term vanishes
exactly. ``pair_forces`` mirrors the loop of ``PairGranular::compute`` and
``wall_forces`` that of ``FixWallGran::post_force`` / ``FixWallGranRegion::post_force``.

Radius classes (atom types with per-pair coefficients, ``run.radius_classes >= 1``):
every other coefficient is shared, only k_N differs, so the kernels take an optional
``k_N`` array (one value per contact) in place of ``model.k_N``: per listed pair from
the two types (``PairConstants.k_N``, LAMMPS's ``models[itype][jtype]``), per particle
at a wall (the class's ``fix wall/gran`` on its group).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwaves.contact import LammpsContact
from granwaves.dem.neighbors import PairList
from granwaves.dem.walls import WALL_GRAN_REGION, StraightWall
from granwaves.normal_law import DEFAULT_NORMAL, normal_law

#: gran_sub_mod_tangential.cpp: ``static constexpr double EPSILON = 1e-10``
EPSILON = 1e-10


@dataclass(frozen=True)
class ContactModel:
    """The coefficients one ``GranularModel`` holds (pair_coeff or fix wall/gran words)."""

    k_N: float
    eta_n0: float
    history: bool
    k_t: float
    x_gammat: float
    mu: float
    paper: bool = False  # eq:fshear's law (total shear displacement, spring never truncated)
    normal: str = DEFAULT_NORMAL  # the normal law (granwaves.normal_law): its elastic force

    @classmethod
    def from_lammps(cls, c: LammpsContact, law: str = "lammps") -> ContactModel:
        """``law``: "lammps" (what the deck asks LAMMPS) or "paper" (:func:`_paper_history`
        in place of linear_history; with mu = 0 both are the viscous term alone)."""
        if c.tangential not in ("linear_nohistory", "linear_history"):
            raise ValueError(f"unsupported tangential model {c.tangential!r}")
        if law not in ("lammps", "paper"):
            raise ValueError(f"unknown tangential law {law!r} (lammps | paper)")
        history = c.tangential == "linear_history"
        # GranSubModTangentialLinearNoHistory::coeffs_to_local: k = 0
        k_t = c.k_t if history else 0.0
        paper = history and law == "paper"
        return cls(c.k_N, c.eta_n0, history, k_t, c.x_gammat, c.mu, paper, c.normal)


def _rotate_rescale(h: np.ndarray, n: np.ndarray) -> None:
    """``gk_rotate_rescale_vec``: project h (M, 2) onto the plane normal to n, keep |h|."""
    rsht = h[:, 0] * n[:, 0] + h[:, 1] * n[:, 1]
    shrmag = np.sqrt(h[:, 0] * h[:, 0] + h[:, 1] * h[:, 1])
    h[:, 0] -= rsht * n[:, 0]
    h[:, 1] -= rsht * n[:, 1]
    prjmag = np.sqrt(h[:, 0] * h[:, 0] + h[:, 1] * h[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(prjmag > 0.0, shrmag / prjmag, 0.0)
    h *= scale[:, None]


def _linear_history(
    model: ContactModel,
    nx: np.ndarray,
    vtr: np.ndarray,
    damp: np.ndarray,
    fscrit: np.ndarray,
    history: np.ndarray,
    dt: float,
    history_update: bool,
) -> np.ndarray:
    """``GranSubModTangentialLinearHistory::calculate_forces``; updates ``history`` in place."""
    k = model.k_t
    if history_update:
        # rotate the stored displacement into the current tangent plane (Luding 2008, eq. 17)
        rsht = history[:, 0] * nx[:, 0] + history[:, 1] * nx[:, 1]
        frame = np.abs(rsht) * k > EPSILON * fscrit
        if frame.any():
            h = history[frame]
            _rotate_rescale(h, nx[frame])
            history[frame] = h
        # accumulate with the half-step velocity (Thornton et al. 2013, eq. 18)
        history += dt * vtr
    fs = -k * history
    fdamp = -damp[:, None] * vtr
    fs = fs + fdamp
    magfs = np.sqrt(fs[:, 0] * fs[:, 0] + fs[:, 1] * fs[:, 1])
    slip = magfs > fscrit
    if slip.any():
        shrmag = np.sqrt(history[:, 0] * history[:, 0] + history[:, 1] * history[:, 1])
        rescale = slip & (shrmag != 0.0)
        if rescale.any():
            # scale3(Fscrit * magfs_inv, fs) with magfs_inv = 1.0 / magfs, as LAMMPS rounds it
            fsr = fs[rescale] * (fscrit[rescale] * (1.0 / magfs[rescale]))[:, None]
            fs[rescale] = fsr
            # set the shear to the elastic part of the rescaled force
            history[rescale] = (fsr - fdamp[rescale]) * (-1.0 / k)
        fs[slip & (shrmag == 0.0)] = 0.0
    return fs


def _paper_history(
    model: ContactModel,
    nx: np.ndarray,
    vtr: np.ndarray,
    damp: np.ndarray,
    fscrit: np.ndarray,
    history: np.ndarray,
    dt: float,
    history_update: bool,
) -> np.ndarray:
    """The paper's shear force (eq. ``eq:fshear``): ``-gamma_s m_e v_s - sign(ds) min(k_s
    |ds|, mu |F_n|)`` with ds the *total* shear displacement of the contact.

    ``history`` holds ds as a vector in the tangent plane (kept there as linear_history
    does: rotated with the contact, its length kept), accumulated with the half-step
    relative tangential velocity and **never truncated**: a contact that slid far must
    slide all the way back before its spring force changes sign. The damping term is
    outside the Coulomb cap (LAMMPS caps the sum)."""
    k = model.k_t
    if history_update:
        rsht = history[:, 0] * nx[:, 0] + history[:, 1] * nx[:, 1]
        frame = np.abs(rsht) * k > EPSILON * fscrit
        if frame.any():
            h = history[frame]
            _rotate_rescale(h, nx[frame])
            history[frame] = h
        history += dt * vtr
    mag = np.sqrt(history[:, 0] * history[:, 0] + history[:, 1] * history[:, 1])
    spring = np.minimum(k * mag, fscrit)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(mag > 0.0, spring / mag, 0.0)
    return -scale[:, None] * history - damp[:, None] * vtr


def granular_contact(
    model: ContactModel,
    dx: np.ndarray,
    r: np.ndarray,
    radsum: np.ndarray,
    reff: np.ndarray,
    meff: np.ndarray,
    vr: np.ndarray,
    history: np.ndarray | None,
    dt: float,
    history_update: bool,
    k_N: np.ndarray | None = None,
) -> np.ndarray:
    """Force on particle i of each touching contact (C, 2): ``GranularModel::calculate_forces``.

    ``dx`` is x_i - x_j (or the particle minus the wall foot point), ``r`` its
    length, ``vr = v_i - v_j``; ``history`` (C, 2) is the tangential history of
    ``linear_history`` and is updated in place. ``k_N`` (C,): per-contact Hertz
    stiffness (radius classes), else ``model.k_N`` for all.
    """
    rinv = 1.0 / r
    delta = radsum - r
    nx = dx * rinv[:, None]
    vnnr = vr[:, 0] * nx[:, 0] + vr[:, 1] * nx[:, 1]
    vtr = vr - vnnr[:, None] * nx  # vt; minus (wr x n) = 0 without rotation
    stiffness = model.k_N if k_N is None else k_N
    fnormal = normal_law(model.normal).elastic(stiffness, reff, delta)  # eq:fnormal, elastic
    damp_prefactor = model.eta_n0 * meff
    fntot = fnormal + (-damp_prefactor * vnnr)  # eq:fnormal, damping part
    fncrit = np.abs(fntot)
    damp = model.x_gammat * damp_prefactor
    if model.history:
        assert history is not None
        law = _paper_history if model.paper else _linear_history
        fs = law(model, nx, vtr, damp, fncrit * model.mu, history, dt, history_update)
    else:
        # eq:fshear with mu = 0: the viscous term, capped at mu_s |F_n| (mu_s = 1e30)
        vrel = np.sqrt(vtr[:, 0] * vtr[:, 0] + vtr[:, 1] * vtr[:, 1])
        fscrit = model.mu * fncrit
        fsmag = damp * vrel
        with np.errstate(divide="ignore", invalid="ignore"):
            ft = np.where(vrel != 0.0, np.minimum(fscrit, fsmag) / vrel, 0.0)
        fs = -ft[:, None] * vtr
    return fntot[:, None] * nx + fs


@dataclass
class PairConstants:
    """Per-pair constants of a :class:`PairList` (radii sums, R_eff, m_eff; k_N by types)."""

    radsum: np.ndarray
    radsum_sq: np.ndarray
    reff: np.ndarray
    meff: np.ndarray
    k_N: np.ndarray | None = None

    @classmethod
    def of(
        cls,
        pairs: PairList,
        radius: np.ndarray,
        mass: np.ndarray,
        types: np.ndarray | None = None,
        k_N_by_type: np.ndarray | None = None,
    ) -> PairConstants:
        """``k_N_by_type`` (K, K), indexed by type - 1, gives each pair its k_N."""
        ri, rj = radius[pairs.i], radius[pairs.j]
        mi, mj = mass[pairs.i], mass[pairs.j]
        radsum = ri + rj
        k_N = None
        if k_N_by_type is not None:
            assert types is not None
            k_N = k_N_by_type[types[pairs.i] - 1, types[pairs.j] - 1]
        # GranularModel::check_contact (PAIR) and PairGranular::compute
        return cls(radsum, radsum * radsum, ri * rj / radsum, mi * mj / (mi + mj), k_N)


def pair_forces(
    model: ContactModel,
    pairs: PairList,
    const: PairConstants,
    x: np.ndarray,
    v: np.ndarray,
    history: np.ndarray | None,
    dt: float,
    history_update: bool,
    overlap_max: np.ndarray | None = None,
    virial: np.ndarray | None = None,
) -> np.ndarray:
    """Total pair force on every particle (N, 2): ``PairGranular::compute``.

    ``virial`` (N, 3), zeros: filled in place with ``compute stress/atom NULL pair``'s
    xx, yy, xy: minus half of sum_pairs r_ij F_ij on each disc (issue 26's contact stress).

    History of pairs that do not touch is zeroed (``touch[jj] = 0``) before the
    touching ones are evaluated; forces are summed in key order. ``overlap_max`` (1,):
    raised in place to the largest overlap of the touching pairs (granwaves.overlaps).
    """
    n = len(x)
    f = np.zeros((n, 2))
    if pairs.size == 0:
        return f
    i, j = pairs.i, pairs.j
    dx0 = x[i, 0] - x[j, 0]
    # Across the periodic boundary LAMMPS's half list (newton on) holds the pair on the
    # atom whose partner's ghost lies *above* it (NPairHalfSizeBinNewton): for shift = +L
    # that is i with the ghost of j at y_j + L; for shift = -L it is j with the ghost of
    # i at y_i + L, and LAMMPS's dy is y_j - (y_i + L). Every other per-pair quantity is
    # exactly antisymmetric under i <-> j, so evaluating that dy (negated) reproduces
    # LAMMPS's rounding of the pair; y_i - (y_j - L) would differ in the last bit.
    shift = pairs.shift
    yi, yj = x[i, 1], x[j, 1]
    dx1 = np.where(shift < 0.0, (yi - shift) - yj, yi - (yj + shift))
    rsq = dx0 * dx0 + dx1 * dx1
    touch = rsq < const.radsum_sq
    c = np.flatnonzero(touch)
    if history is not None:
        history[~touch] = 0.0
    if len(c) == 0:
        return f
    ic, jc = i[c], j[c]
    dx = np.stack((dx0[c], dx1[c]), axis=1)
    vr = v[ic] - v[jc]
    hc = history[c] if history is not None else None
    r = np.sqrt(rsq[c])
    if overlap_max is not None:
        overlap_max[0] = max(overlap_max[0], float(np.max(const.radsum[c] - r)))
    forces = granular_contact(
        model,
        dx,
        r,
        const.radsum[c],
        const.reff[c],
        const.meff[c],
        vr,
        hc,
        dt,
        history_update,
        None if const.k_N is None else const.k_N[c],
    )
    if history is not None:
        history[c] = hc
    f[:, 0] = np.bincount(ic, forces[:, 0], n) - np.bincount(jc, forces[:, 0], n)
    f[:, 1] = np.bincount(ic, forces[:, 1], n) - np.bincount(jc, forces[:, 1], n)
    if virial is not None:
        w = -0.5 * np.stack(
            (dx[:, 0] * forces[:, 0], dx[:, 1] * forces[:, 1], dx[:, 0] * forces[:, 1])
        )
        for k in range(3):
            virial[:, k] = np.bincount(ic, w[k], n) + np.bincount(jc, w[k], n)
    return f


def wall_forces(
    model: ContactModel,
    walls: list[StraightWall],
    x: np.ndarray,
    v: np.ndarray,
    radius: np.ndarray,
    mass: np.ndarray,
    history: np.ndarray | None,
    dt: float,
    history_update: bool,
    k_N: np.ndarray | None = None,
) -> np.ndarray:
    """Force of every wall on every particle (n_walls, N, 2); ``history`` is (n_walls, N, 2).

    ``FixWallGran::post_force`` for ``wall/gran`` walls and
    ``FixWallGranRegion::post_force`` for ``wall/gran/region`` walls (see
    :mod:`granwaves.dem.walls`); ``R_eff = r_i``, ``m_eff = m_i``, the wall at rest.
    The result is what the ``contacts`` keyword stores in columns 2-3. ``k_N`` (N,):
    each particle's wall stiffness (its class's wall fix), else ``model.k_N``.
    """
    n = len(x)
    out = np.zeros((len(walls), n, 2))
    if n == 0 or not walls:
        return out
    inside = np.ones(n, bool)
    dists = [w.signed_distance(x) for w in walls]
    for w, d in zip(walls, dists, strict=True):
        if w.style == WALL_GRAN_REGION:
            inside &= d >= 0.0  # Region::match of the intersection
    rsq_r = radius * radius
    # the touching (wall, disc) contacts of all walls, evaluated in one kernel call
    # (element-wise the same arithmetic as one call per wall)
    kk, cc, d0s, d1s, rs = [], [], [], [], []
    for k, (w, d) in enumerate(zip(walls, dists, strict=True)):
        n0, n1 = w.unit_normal
        dxx, dyy = d * n0, d * n1
        if w.style == WALL_GRAN_REGION:
            # RegPlane::surface_interior (0 <= d < r) then check_contact (r*r < radi^2)
            touch = inside & (d >= 0.0) & (d < radius) & (d * d < rsq_r)
        else:
            rsq = dxx * dxx + dyy * dyy
            touch = rsq < rsq_r
        if history is not None:
            history[k][~touch] = 0.0
        c = np.flatnonzero(touch)
        if len(c) == 0:
            continue
        kk.append(np.full(len(c), k))
        cc.append(c)
        d0s.append(dxx[c])
        d1s.append(dyy[c])
        if w.style == WALL_GRAN_REGION:
            rs.append(d[c])  # the region's r is d itself
        else:
            rs.append(np.sqrt(dxx[c] * dxx[c] + dyy[c] * dyy[c]))
    if not cc:
        return out
    k_all = np.concatenate(kk)
    c_all = np.concatenate(cc)
    dx = np.empty((len(c_all), 2))
    dx[:, 0] = np.concatenate(d0s)
    dx[:, 1] = np.concatenate(d1s)
    r = np.concatenate(rs)
    rad = radius[c_all]
    hc = history[k_all, c_all] if history is not None else None
    kc = None if k_N is None else k_N[c_all]
    forces = granular_contact(
        model, dx, r, rad, rad, mass[c_all], v[c_all], hc, dt, history_update, kc
    )
    if history is not None:
        history[k_all, c_all] = hc
    out[k_all, c_all] = forces
    return out
