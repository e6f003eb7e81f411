"""Synthetic fields with known answers, shaped like a run's ``fields.npz``.

Density bumps travel at given lab-frame speeds over a uniform background (optionally
growing, splitting and merging), counts are Poisson draws, and the bin velocity is
either kinetic, ``v = j(n) / n`` for a given flux law ``j(n)`` (paper eq. ``eq:kvel``:
small fluctuations then travel at ``dj/dn``), or independent of the density (the
paper's dynamic waves). Wall forces and masses follow the steady-state balance
``wall_fy = mass * g`` with noise, except in a chosen fraction of "unsteady" samples.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.special import erf

from granwaves.fields import Fields, save_fields
from granwaves.rundir import (
    FIELDS_FILE,
    MANIFEST_FILE,
    SPEC_FILE,
    atomic_write_json,
    atomic_write_text,
)

#: the paper's tube (Fig. fig:mdtube): 15 bins of 1 cm, samples every 100 x 5e-5 s
PAPER_TUBE = {"nb": 15, "length": 15.0, "width": 1.0, "dt": 5.0e-3, "nt": 1000}
#: mass of a disc of radius 0.1 cm and areal density 1 g/cm^2
PARTICLE_MASS = math.pi * 0.1**2


@dataclass(frozen=True)
class Bump:
    """A Gaussian density bump (peak ``amplitude`` in count/area, ``width`` = sigma, cm).

    The bump is centred at ``position + speed * t`` (periodic images included). Its
    amplitude is ``amplitude * exp(growth_rate * t)``. Between ``split_time`` and
    ``merge_time`` it is two half-amplitude bumps whose separation ramps linearly to
    ``split_distance`` over ``ramp`` seconds and back: the centroid always moves at
    ``speed``, which is the known answer.
    """

    speed: float
    amplitude: float
    width: float = 1.5
    position: float = 0.0
    growth_rate: float = 0.0
    split_time: float | None = None
    merge_time: float | None = None
    split_distance: float = 0.0
    ramp: float = 0.3

    def separation(self, t: np.ndarray) -> np.ndarray:
        """Distance between the two halves at times ``t`` (0 while merged)."""
        if self.split_time is None or self.split_distance <= 0:
            return np.zeros_like(t)
        merge = math.inf if self.merge_time is None else self.merge_time
        opening = np.clip((t - self.split_time) / self.ramp, 0.0, 1.0)
        closing = np.clip((merge + self.ramp - t) / self.ramp, 0.0, 1.0)
        return self.split_distance * np.minimum(opening, closing)


def parabolic_flux(alpha: float = 123.0, n_max: float = 30.0) -> Callable[[np.ndarray], np.ndarray]:
    """Traffic-like j(n) = -alpha n (1 - n / n_max) (downward flux, paper Fig. fig:fdtube)."""

    def flux(n: np.ndarray) -> np.ndarray:
        return -alpha * n * (1.0 - n / n_max)

    flux.slope = lambda n: -alpha * (1.0 - 2.0 * np.asarray(n) / n_max)  # type: ignore[attr-defined]
    return flux


def _bin_gaussian(edges: np.ndarray, centre: np.ndarray, sigma: float, period: float) -> np.ndarray:
    """Bin averages of a train of Gaussians exp(-(y - centre)^2 / 2 sigma^2) spaced
    ``period`` apart, shape (nt, nb)."""
    centre = np.mod(centre, period)
    images = np.arange(-2, 3) * period
    c = (centre[:, None] + images[None, :])[:, None, :]  # (nt, 1, nimg)
    a = edges[:-1][None, :, None]
    b = edges[1:][None, :, None]
    s = math.sqrt(2.0) * sigma
    mass = 0.5 * math.sqrt(2.0 * math.pi) * sigma * (erf((b - c) / s) - erf((a - c) / s))
    return mass.sum(axis=2) / np.diff(edges)[None, :]


def expected_density(
    bumps: Sequence[Bump],
    time: np.ndarray,
    edges: np.ndarray,
    period: float,
    background: float,
) -> np.ndarray:
    """Bin-averaged density n(y, t) of the bumps (each a train of spacing ``period``)."""
    n = np.full((time.size, edges.size - 1), float(background))
    for b in bumps:
        amp = b.amplitude * np.exp(b.growth_rate * time)
        centre = b.position + b.speed * time
        half = 0.5 * b.separation(time)
        if np.any(half > 0):
            for side in (-1.0, 1.0):
                prof = _bin_gaussian(edges, centre + side * half, b.width, period)
                n += 0.5 * amp[:, None] * prof
        else:
            n += amp[:, None] * _bin_gaussian(edges, centre, b.width, period)
    return n


def synthetic_fields(
    bumps: Sequence[Bump],
    *,
    nb: int = 15,
    length: float = 15.0,
    width: float = 1.0,
    nt: int = 1000,
    dt: float = 5.0e-3,
    background: float = 15.0,
    periodic: bool = True,
    period: float | None = None,
    flux: Callable[[np.ndarray], np.ndarray] | None = None,
    kinetic_bumps: Sequence[int] | None = None,
    velocity: float = -60.0,
    velocity_noise: float = 20.0,
    poisson: bool = True,
    gravity: float = 981.0,
    force_noise: float = 0.3,
    unsteady_fraction: float = 0.0,
    unsteady_bias: float = 0.0,
    unsteady_duration: int = 25,
    seed: int = 0,
) -> Fields:
    """Fields with known wave speeds (the ``speed`` of each :class:`Bump`).

    Each bump is a train of bumps ``period`` apart (default: the tube length, so a
    periodic tube holds one of each); an open tube (``periodic=False``) with a longer
    ``period`` sees bumps enter at one end and leave at the other.

    ``flux`` given: kinetic velocities ``vy = j(n)/n`` at the realised density n plus
    noise ``velocity_noise / sqrt(count)`` (the mean of ``count`` particles). ``flux``
    None: ``vy = velocity`` plus the same noise, independent of the density. With
    ``kinetic_bumps`` (indices), the kinetic velocity is ``j(n_k)/n_k`` with n_k the
    expected density of the background and those bumps only (not the sample noise, nor
    the other bumps): a kinetic and a dynamic wave at once, as in the paper's hoppers.
    A fraction
    ``unsteady_fraction`` of (sample, bin) pairs, in episodes of ``unsteady_duration``
    samples, violates the force balance (the wall force is below zero: ``|wall_fy -
    m g| > m g``) and has ``unsteady_bias`` added to its velocity.
    """
    rng = np.random.default_rng(seed)
    time = np.arange(nt) * dt
    edges = np.linspace(0.0, length, nb + 1)
    area = np.full(nb, width * length / nb)
    period = float(length if period is None else period)
    expected = np.clip(expected_density(bumps, time, edges, period, background), 0, None)
    mean_count = expected * area[None, :]
    count = rng.poisson(mean_count).astype(float) if poisson else mean_count
    density = count / area[None, :]
    occupied = count > 0
    felt = density
    if flux is not None and kinetic_bumps is not None:
        active = [b for i, b in enumerate(bumps) if i in set(kinetic_bumps)]
        felt = np.clip(expected_density(active, time, edges, period, background), 1e-3, None)
    with np.errstate(divide="ignore", invalid="ignore"):
        if flux is not None:
            vy = np.where(occupied, flux(felt) / felt, np.nan)
        else:
            vy = np.where(occupied, velocity, np.nan)
        noise = velocity_noise / np.sqrt(np.where(occupied, count, 1.0))
    vy = vy + noise * rng.standard_normal(vy.shape)
    mass = count * PARTICLE_MASS
    weight = mass * gravity
    wall_fy = weight * (1.0 + force_noise * rng.standard_normal(weight.shape))
    wall_fy = weight + np.clip(wall_fy - weight, -0.95 * weight, 0.95 * weight)
    if unsteady_fraction > 0:
        p_start = 1.0 - (1.0 - unsteady_fraction) ** (1.0 / unsteady_duration)
        starts = (rng.random(weight.shape) < p_start).astype(float)
        running = np.cumsum(np.pad(starts, ((unsteady_duration, 0), (0, 0))), axis=0)
        bad = (running[unsteady_duration:] - running[:-unsteady_duration]) > 0
        wall_fy = np.where(bad, -weight * rng.random(weight.shape), wall_fy)
        vy = np.where(bad, vy + unsteady_bias, vy)
    return Fields(
        time=time,
        edges=edges,
        count=count,
        vy=vy,
        area=area,
        length=float(length),
        periodic=bool(periodic),
        wall_fy=wall_fy,
        mass=mass,
        gravity=float(gravity),
        source="synthetic",
    )


def without_forces(fields: Fields) -> Fields:
    """The same fields without ``wall_fy``, ``mass``, ``gravity`` (a bare fields file)."""

    return replace(fields, wall_fy=None, mass=None, gravity=None)


def write_run(
    directory: str | Path,
    fields: Fields,
    *,
    count: int | None = None,
    status: str = "ok",
    engine: str = "synthetic",
) -> Path:
    """A minimal run directory (``fields.npz``, ``manifest.json``, ``spec.toml``)."""

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    save_fields(directory / FIELDS_FILE, fields)
    n = int(round(fields.count.sum(axis=1).mean())) if count is None else count
    atomic_write_json(directory / MANIFEST_FILE, {"status": status, "engine": engine})
    atomic_write_text(
        directory / SPEC_FILE,
        f'[geometry]\nkind = "tube"\nlength = {fields.length}\n'
        f"width = {float(fields.area.sum() / fields.length)}\nhalf_angle_deg = 0.0\n"
        f'boundary = "{"periodic" if fields.periodic else "open"}"\n\n'
        f"[particles]\ncount = {n}\n\n[run]\ndt = {fields.dt / 100}\nsample_every = 100\n"
        f"bin_height = {fields.dy}\n",
    )
    return directory
