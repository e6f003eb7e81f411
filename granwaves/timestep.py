"""The time step against the contact time: ``run.dt`` is checked and ``run.dt_from_contact``
resolved from the damped Hertz contact of a mean particle (:mod:`granwaves.contact`).

The contact time of ``m_eff d'' = -kn d**1.5`` scales as ``(m_eff / kn)**(2/5) v**(-1/5)``,
so both follow ``particles.mass`` (disc or sphere masses,
:func:`granwaves.geometry.particle_mass`). Pure functions of a scenario dict; the
scenario module calls them from ``finalize`` and ``validate``.
"""

from __future__ import annotations

import math
from typing import Any

from granwaves.errors import InputError
from granwaves.geometry import MASS_CONVENTIONS, particle_mass

#: dt must not exceed this fraction of the Hertz contact time (docs/design.md, issue 2).
DT_FRACTION_OF_CONTACT = 0.1


def resolve_timestep(spec: dict[str, dict[str, Any]]) -> None:
    """``run.dt_from_contact = true``: dt = t_c / ``run.steps_per_contact``.

    t_c is :func:`granwaves.contact.contact_timescale` (twice the time to the deepest
    overlap of a damped Hertz contact, capped at 1 / (2 gamma_n)) of a mean particle
    (mass by ``particles.mass``) against another and against a wall at the free-fall
    speed over the length, whichever is shorter. The default 11.86 steps per contact
    gives the paper's dt = 5e-5 at gamma_n = 500 (and 1.4e-5 at 3e3, where the paper used 1e-5).
    ``run.steps`` and ``run.sample_every`` keep the durations they have at the written
    ``run.dt``; the resolved spec holds the derived dt, steps and sample_every, with
    ``dt_from_contact`` false (already applied).
    """
    run = spec["run"]
    if not run["dt_from_contact"]:
        return
    from granwaves.contact import contact_timescale

    n = run["steps_per_contact"]
    if n <= 0:
        raise InputError(f"run.steps_per_contact must be positive, got {n}")
    for side in ("contact", "wall"):
        if spec[side]["kn"] <= 0 or spec[side]["gamma_n"] < 0:
            return  # validate() names the bad key
    p = spec["particles"]
    if min(p["radius_mean"], p["density"], run["dt"], spec["geometry"]["length"]) <= 0:
        return
    if run["gravity"] < 0 or p["mass"] not in MASS_CONVENTIONS:
        return
    mass = mean_particle_mass(spec)
    v = impact_speed(spec)
    t_c = min(
        contact_timescale(spec["contact"]["kn"], spec["contact"]["gamma_n"], mass / 2.0, v),
        contact_timescale(spec["wall"]["kn"], spec["wall"]["gamma_n"], mass, v),
    )
    dt = t_c / n
    scale = run["dt"] / dt
    every = max(1, round(run["sample_every"] * scale))
    run.update(
        dt=float(f"{dt:.6g}"),
        sample_every=every,
        steps=max(every, round(run["steps"] * scale / every) * every),
        dt_from_contact=False,
    )


def impact_speed(spec: dict[str, dict[str, Any]]) -> float:
    """The largest impact speed the scenario can reach: free fall over its length."""
    return math.sqrt(2.0 * spec["run"]["gravity"] * spec["geometry"]["length"]) or 1.0


def mean_particle_mass(spec: dict[str, dict[str, Any]]) -> float:
    """Mass of a particle of radius ``radius_mean`` under ``particles.mass``."""
    p = spec["particles"]
    return float(particle_mass(p["radius_mean"], p["density"], p["mass"]))


def contact_times(spec: dict[str, dict[str, Any]]) -> dict[str, float]:
    """Undamped Hertz contact times (s) of a mean particle with another, and with a wall."""
    from granwaves.contact import hertz_contact_time

    mass = mean_particle_mass(spec)
    v = impact_speed(spec)
    return {
        "contact": hertz_contact_time(spec["contact"]["kn"], mass / 2.0, v),
        "wall": hertz_contact_time(spec["wall"]["kn"], mass, v),
    }


def check_timestep(spec: dict[str, dict[str, Any]]) -> None:
    """Refuse dt above a tenth of the shortest Hertz contact time; suggest a value."""
    times = contact_times(spec)
    side = min(times, key=times.get)
    t_c = times[side]
    limit = DT_FRACTION_OF_CONTACT * t_c
    dt = spec["run"]["dt"]
    if dt > limit:
        raise InputError(
            f"run.dt={dt:g} is too large: the Hertz contact time of a mean particle "
            f"(particles.mass={spec['particles']['mass']!r}, {side}.kn={spec[side]['kn']:g}, "
            f"impact speed {impact_speed(spec):.4g} cm/s "
            f"= free fall over geometry.length) is {t_c:.3g} s, and dt must not exceed "
            f"{DT_FRACTION_OF_CONTACT:g} of it; try run.dt={_round_down(limit):g}"
        )


def _round_down(x: float) -> float:
    """``x`` rounded down to two significant digits (a tidy suggested dt)."""
    exp = math.floor(math.log10(x)) - 1
    return math.floor(x / 10**exp) * 10**exp
