"""Is a run physically meaningful? The largest overlaps it recorded, else an inference.

**Measured** (every run of granwaves writes it, :mod:`granwaves.overlaps`): the manifest's
``max_overlap_over_diameter`` holds the largest pair and wall overlap the run reached,
caught every step (the numpy engine exactly; LAMMPS as an upper bound, or exactly with
``run.overlap_record = "exact"``, :mod:`granwaves.engines.exact_overlaps`). A run is
**invalid** when either exceeds ``MAX_OVERLAP_FRACTION``. Where LAMMPS's per-step pair
bound exceeds it (or runs past its range), its estimate from the samples
(``pair_sampled``) decides, and the note says so. A run that lost a disc ("Lost atoms")
has failed and is counted invalid by the point-level analysis.

**Inferred** (only for run directories without that record, e.g. LIGGGHTS runs or runs
made before it existed; the result says "inferred"): the Hertz overlap at the impact
speeds the fields show, as follows.

The paper's normal law ``F = kn delta^1.5 + ...`` (eq. ``eq:fnormal``) is a small-strain
contact law. Two particles of effective mass ``m_eff = m / 2`` (the run's own mass,
``particles.mass``: discs ``rho pi r^2``, spheres ``4/3 rho pi r^3``) meeting at relative speed v
compress, in the undamped limit (energy conservation of ``m_eff delta'' = -kn
delta^1.5``), to

    delta_max(v) = (5 m_eff v^2 / (4 kn))^(2/5)        (granwaves.contact.hertz_max_overlap)

and damping only lowers it. The model stops describing a granular contact network when
overlaps reach the scale of the discs: in a chain compressed by delta per contact, a
disc touches its next-nearest neighbour when delta = d / 2 (d the mean diameter), and a
disc whose centre passes another's rim is lost (LAMMPS "Lost atoms"). With the paper's
polydispersity (radius sd 20 % of the mean) and a factor 2 of safety, a run is
**invalid** when ``delta_max > MAX_OVERLAP_FRACTION * d`` with MAX_OVERLAP_FRACTION =
0.25. For the paper's discs (r = 0.1 cm, areal density 1, kn = 1e6) that is an impact
speed of about 170 cm/s; the frictionless tube's fastest collisions (gaps at -115 cm/s
falling on clusters at -20) stay near 95 cm/s (delta_max ~ 0.16 d), a free-falling
frictional tube at 600 cm/s reaches 0.7 d.

The impact speed is measured from the fields, as a robust maximum (99.9th percentile over
samples and bins; bins are averages, so single discs can be faster) of

* the approach speed of adjacent bins, ``vy(lower) - vy(upper)`` when positive (the
  upper bin falls onto the lower one; across the seam too when periodic);
* the speed relative to the container, when the walls have static friction
  (``wall.mu > 0``): a disc can then stick to a wall (the paper's static columns) and
  be hit at the full speed of the flow; without wall friction, only the component
  normal to an inclined wall, ``|vy| sin theta``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granwaves.analysis.fieldsio import Fields
from granwaves.model import ScenarioModel
from granwaves.normal_law import DEFAULT_NORMAL, normal_law

#: invalid when the undamped Hertz overlap at the impact speed exceeds this x mean diameter
MAX_OVERLAP_FRACTION = 0.25
#: what an inferred validity says of itself
INFERRED_NOTE = "inferred from the fields' speeds (the run directory has no recorded overlaps)"
#: percentile of the bins' approach speeds taken as the impact speed
IMPACT_PERCENTILE = 99.9


@dataclass(frozen=True)
class Validity:
    valid: bool
    invalid_reason: str | None
    impact_speed: float | None  # cm/s
    max_overlap: float | None  # cm
    overlap_over_diameter: float | None
    threshold: float = MAX_OVERLAP_FRACTION
    note: str = ""
    method: str = "inferred"  # "recorded": from the run's own record of its overlaps
    recorded: dict | None = None  # the manifest's max_overlap_over_diameter

    def to_json(self) -> dict:
        return {
            "validity_method": self.method,
            "max_overlap_over_diameter": self.recorded,
            "valid": self.valid,
            "invalid_reason": self.invalid_reason,
            "impact_speed": self.impact_speed,
            "max_hertz_overlap": self.max_overlap,
            "overlap_over_diameter": self.overlap_over_diameter,
            "max_overlap_fraction": self.threshold,
            "note": self.note,
        }


def container_speed(fields: Fields, scenario: ScenarioModel) -> float:
    """Robust largest speed at which a disc can hit a disc held by the walls (cm/s)."""
    vy = np.abs(fields.vy[(fields.count > 0) & np.isfinite(fields.vy)])
    if vy.size == 0:
        return 0.0
    v = float(np.percentile(vy, IMPACT_PERCENTILE))
    wall_mu = float(scenario.wall.mu)
    theta = float(scenario.geometry.half_angle_deg)
    return v if wall_mu > 0 else v * math.sin(math.radians(theta))


def impact_speed(fields: Fields) -> float:
    """Robust largest approach speed of adjacent bins (cm/s, 0 if none approach)."""
    vy = np.where(fields.count > 0, fields.vy, np.nan)
    lower, upper = vy[:, :-1], vy[:, 1:]
    approach = [lower - upper]
    if fields.periodic and vy.shape[1] > 1:
        approach.append((vy[:, -1] - vy[:, 0])[:, None])  # bin 0 sits above the top bin
    a = np.concatenate(approach, axis=1).ravel()
    a = a[np.isfinite(a)]
    if a.size == 0:
        return 0.0
    return float(max(0.0, np.percentile(a, IMPACT_PERCENTILE)))


def hertz_overlap(kn: float, m_eff: float, v: float, normal: str = DEFAULT_NORMAL) -> float:
    """Undamped overlap at impact speed v of the normal law (Hertz by default:
    granwaves.normal_law.NormalLaw.max_overlap)."""
    return normal_law(normal).max_overlap(kn, m_eff, v) if v > 0 else 0.0


def recorded_validity(record: dict) -> Validity:
    """Validity from a run's recorded ``max_overlap_over_diameter`` {"pair", "wall", "method"}."""
    pair, wall = record.get("pair"), record.get("wall")
    sampled = record.get("pair_sampled")
    note = ""
    if sampled is not None and (pair is None or pair > MAX_OVERLAP_FRACTION):
        # LAMMPS: the per-step bound cannot decide; the sampled estimate does
        shown = "beyond its range" if pair is None else f"{pair:.3g}"
        note = (
            f"pair: the per-step bound ({shown}) exceeds {MAX_OVERLAP_FRACTION:g}; "
            f"decided by the sampled estimate {sampled:.3g} (granwaves.overlaps)"
        )
        pair = sampled
    worst = [(k, v) for k, v in (("pair", pair), ("wall", wall))]
    beyond = [k for k, v in worst if v is None]
    over = [(k, v) for k, v in worst if v is not None and v > MAX_OVERLAP_FRACTION]
    largest = max((v for _, v in worst if v is not None), default=None)
    common = dict(
        method="recorded",
        recorded=record,
        note="; ".join(x for x in (str(record.get("method", "")), note) if x),
    )
    if beyond or over:
        what = [f"{k} overlap beyond the bound's range" for k in beyond]
        what += [f"{k} overlap {v:.3g} mean diameters" for k, v in over]
        reason = (
            "recorded " + " and ".join(what) + f" (> {MAX_OVERLAP_FRACTION:g}): the contact "
            "model is meaningless at these overlaps"
        )
        return Validity(False, reason, None, None, largest, **common)
    return Validity(True, None, None, None, largest, **common)


def check_validity(
    fields: Fields, scenario: ScenarioModel | None, manifest: dict | None = None
) -> Validity:
    """From the run's recorded overlaps (manifest) when it has them; otherwise inferred:
    valid unless the Hertz overlap at the measured impact speed exceeds the threshold."""
    record = (manifest or {}).get("max_overlap_over_diameter")
    fallback = ""
    if isinstance(record, dict):
        measured = recorded_validity(record)
        if measured.valid or not _bound_only(record):
            return measured
        # a LAMMPS pair bound above the limit proves nothing (it is loose in dense
        # packings): the inference decides, and says the record was inconclusive
        fallback = f"recorded pair bound inconclusive ({measured.invalid_reason}); "
    if scenario is None:
        return Validity(True, None, None, None, None, note="no spec.toml: validity not checked")
    kn = float(scenario.contact.kn)
    r = float(scenario.particles.radius_mean)
    if scenario.material_law is not None:  # Hertz-Mindlin: kn of 4/3 E* at the mean pair
        kn = scenario.material_law.equivalent_kn(r / 2.0)
    # with a recorded wall overlap (fallback), the record replaces the container term,
    # which took |v_y| as an impact speed whenever wall.mu > 0 (a factor 50 too high for
    # free-falling tubes, issue 21)
    container = 0.0 if fallback else container_speed(fields, scenario)
    v = max(impact_speed(fields), container)
    m_eff = 0.5 * scenario.particles.mean_mass
    delta = hertz_overlap(kn, m_eff, v, scenario.contact.normal)
    frac = delta / (2.0 * r)
    if frac > MAX_OVERLAP_FRACTION:
        reason = (
            f"impact speed {v:.0f} cm/s gives a Hertz overlap of {delta:.3g} cm = "
            f"{frac:.2f} mean diameters (> {MAX_OVERLAP_FRACTION:g}): the contact model "
            "is meaningless at these speeds"
        )
        reason = fallback + "inferred: " + reason
        return Validity(
            False, reason, v, delta, frac, note=fallback + INFERRED_NOTE, recorded=record
        )
    return Validity(True, None, v, delta, frac, note=fallback + INFERRED_NOTE, recorded=record)


def _bound_only(record: dict) -> bool:
    """A LAMMPS record whose pair value is a bound above the limit (or past its range),
    without a sampled estimate, and whose wall value is within the limit."""
    pair, wall = record.get("pair"), record.get("wall")
    return (
        "bound" in str(record.get("method", ""))
        and record.get("pair_sampled") is None
        and (pair is None or pair > MAX_OVERLAP_FRACTION)
        and (wall is not None and wall <= MAX_OVERLAP_FRACTION)
    )
