"""The time step against the contact time: ``run.dt`` is checked and ``run.dt_from_contact``
resolved from the damped Hertz contact of a mean particle (:mod:`granwaves.contact`).

The contact time of ``m_eff d'' = -kn d**1.5`` scales as ``(m_eff / kn)**(2/5) v**(-1/5)``,
so both follow ``particles.mass`` (disc or sphere masses,
:func:`granwaves.geometry.particle_mass`). Pure functions of the scenario model; the
scenario module calls them from ``finalize`` and ``validate``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from granwaves.errors import InputError
from granwaves.geometry import MASS_CONVENTIONS

if TYPE_CHECKING:
    from granwaves.model import ScenarioModel

#: dt must not exceed this fraction of the Hertz contact time (docs/design.md, issue 2).
DT_FRACTION_OF_CONTACT = 0.1


def derived_timestep(model: ScenarioModel) -> dict[str, Any] | None:
    """``run.dt_from_contact = true``: the ``[run]`` values of dt = t_c / ``run.steps_per_contact``
    (None when dt is given, or when a value is bad: then ``validate`` names the key).

    t_c is :func:`granwaves.contact.contact_timescale` (twice the time to the deepest
    overlap of a damped Hertz contact, capped at 1 / (2 gamma_n)) of a mean particle
    (mass by ``particles.mass``) against another and against a wall at the free-fall
    speed over the length, whichever is shorter. The default 11.86 steps per contact
    gives the paper's dt = 5e-5 at gamma_n = 500 (and 1.4e-5 at 3e3, where the paper used 1e-5).
    ``run.steps`` and ``run.sample_every`` keep the durations they have at the written
    ``run.dt``; the resolved spec holds the derived dt, steps and sample_every, with
    ``dt_from_contact`` false (already applied).
    """
    run, p = model.run, model.particles
    if not run.dt_from_contact:
        return None
    # lazy: granwaves.contact +13 ms at import (bench_imports.py)
    from granwaves.contact import contact_timescale

    n = run.steps_per_contact
    if n <= 0:
        raise InputError(f"run.steps_per_contact must be positive, got {n}")
    for law in (model.contact, model.wall):
        if law.kn <= 0 or law.gamma_n < 0:
            return None  # validate() names the bad key
    if min(p.radius_mean, p.density, run.dt, model.geometry.length) <= 0:
        return None
    if run.gravity < 0 or p.mass not in MASS_CONVENTIONS:
        return None
    mass = p.mean_mass
    v = model.impact_speed
    c, w = model.contact, model.wall
    law, r = model.material_law, p.radius_mean
    if law is not None:  # the Hertz-Mindlin material law (granwaves.material_law)
        t_c = min(law.contact_timescale(mass / 2.0, r / 2.0, v), law.contact_timescale(mass, r, v))
    else:
        t_c = min(
            contact_timescale(c.kn, c.gamma_n, mass / 2.0, v, c.normal),
            contact_timescale(w.kn, w.gamma_n, mass, v, w.normal),
        )
    dt = t_c / n
    scale = run.dt / dt
    every = max(1, round(run.sample_every * scale))
    return {
        "dt": float(f"{dt:.6g}"),
        "sample_every": every,
        "steps": max(every, round(run.steps * scale / every) * every),
        "dt_from_contact": False,
    }


def contact_times(model: ScenarioModel) -> dict[str, float]:
    """Undamped contact times (s) of a mean particle with another, and with a wall, of the
    normal law (contact.normal: :meth:`granwaves.normal_law.NormalLaw.contact_time`)."""
    # lazy: granwaves.normal_law +5.1 ms at import (bench_imports.py)
    from granwaves.normal_law import normal_law

    mass = model.particles.mean_mass
    v = model.impact_speed
    c, w = model.contact, model.wall
    law, r = model.material_law, model.particles.radius_mean
    if law is not None:  # Hertz with E* (granwaves.material_law): R* = r / 2, r at a wall
        return {
            "contact": law.contact_time(mass / 2.0, r / 2.0, v),
            "wall": law.contact_time(mass, r, v),
        }
    return {
        "contact": normal_law(c.normal).contact_time(c.kn, mass / 2.0, v),
        "wall": normal_law(w.normal).contact_time(w.kn, mass, v),
    }


def check_timestep(model: ScenarioModel) -> None:
    """Refuse dt above a tenth of the shortest Hertz contact time; suggest a value."""
    times = contact_times(model)
    side = min(times, key=times.get)
    t_c = times[side]
    limit = DT_FRACTION_OF_CONTACT * t_c
    dt = model.run.dt
    if dt > limit:
        law = model.contact.normal
        stiffness = f"{side}.kn={getattr(model, side).kn:g}"
        if model.material_law is not None:
            law, stiffness = (
                "Hertz-Mindlin",
                f"material.youngs_modulus={model.material.youngs_modulus:g}",
            )
        raise InputError(
            f"run.dt={dt:g} is too large: the {law} contact time of a mean "
            "particle "
            f"(particles.mass={model.particles.mass!r}, {stiffness}, "
            f"impact speed {model.impact_speed:.4g} cm/s "
            f"= free fall over geometry.length) is {t_c:.3g} s, and dt must not exceed "
            f"{DT_FRACTION_OF_CONTACT:g} of it; try run.dt={_round_down(limit):g}"
        )


def _round_down(x: float) -> float:
    """``x`` rounded down to two significant digits (a tidy suggested dt)."""
    exp = math.floor(math.log10(x)) - 1
    return math.floor(x / 10**exp) * 10**exp
