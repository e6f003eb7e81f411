"""Synthetic fronts of known character for the kinetic test (:mod:`.equilibrium`).

Four classes, each a run-shaped :class:`~granwaves.fields.Fields` with Poisson counts
in the paper's tube bins (15 bins of 1 cm, samples every 0.005 s):

Counts are independent Poisson draws per sample (as in :mod:`.synthetic`). A run's
counts are correlated over ~10-15 samples and carried by the grains; with that noise
(``correlated_counts(..., tau=10)``) noise blobs moving with the flow compete with the
planted pattern and the classes are told apart less often (README, findings).

* ``kinetic``: a Lighthill-Whitham solution, n_t + J(n)_y = 0 with a known J(n), from
  a Gaussian bump on a uniform state (Godunov's scheme, exact for any convex J; the
  bump steepens into a jam front and a fan); velocities v = J(n)/n + noise.
* ``advected``: density disorder carried by the flow: a bump moving with the grains,
  v = v_cm everywhere.
* ``dynamic``: a bump whose amplitude grows, exp(growth t), at a speed of its own, the
  velocity independent of the density (eq. ``eq:wk`` with Im omega > 0).
* ``rigid``: a bump travelling rigidly at a speed c unrelated to J(n) (outside J's
  characteristic speeds for the densities present and away from the mean flow), with
  velocities that conserve mass across it, j = J(n0) + c (n - n0): its own bins satisfy
  "speed = chord" by continuity, the homogeneous states' J(n) does not.

:func:`homogeneous_states` gives the fields' J(n) the way the simulations do: uniform
runs at several densities (v = J(n)/n + noise), fitted by
:func:`.equilibrium.fundamental_diagram`-style means.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from granwaves.analysis.equilibrium import fit_equilibrium, judge_population
from granwaves.analysis.synthetic import PAPER_TUBE, Bump, expected_density, parabolic_flux
from granwaves.analysis.tracking import populations, track_regions
from granwaves.fields import Fields
from granwaves.stats import block_mean

CLASSES = ("kinetic", "advected", "dynamic", "rigid")
#: the verdict each class must get
EXPECTED = {k: k for k in CLASSES[:3]} | {"rigid": "undetermined"}


def godunov_flux_convex(
    ul: np.ndarray, ur: np.ndarray, flux: Callable, n_star: float
) -> np.ndarray:
    """Godunov's numerical flux for a convex J with its minimum at ``n_star``."""
    fl, fr = flux(ul), flux(ur)
    fmin = flux(np.full_like(ul, n_star))
    rising = ul <= ur  # min of J over [ul, ur]
    inside = (ul <= n_star) & (n_star <= ur)
    lo = np.where(inside, fmin, np.minimum(fl, fr))
    return np.where(rising, lo, np.maximum(fl, fr))


def lighthill_whitham(
    n0: np.ndarray, dx: float, t_samples: int, dt_sample: float, flux, slope, n_star: float
) -> np.ndarray:
    """Periodic LW solutions of the rows of ``n0`` (realisations, cells), sampled every
    ``dt_sample``: shape (realisations, samples, cells). CFL number 0.8."""
    n = np.array(n0, dtype=float)
    out = np.empty((n.shape[0], t_samples, n.shape[1]))
    for s in range(t_samples):
        out[:, s] = n
        t_left = dt_sample
        while t_left > 1e-15:
            cmax = float(np.max(np.abs(slope(n))))
            h = min(t_left, 0.8 * dx / max(cmax, 1e-9))
            f = godunov_flux_convex(n, np.roll(n, -1, axis=1), flux, n_star)  # at i + 1/2
            n = n - h / dx * (f - np.roll(f, 1, axis=1))
            t_left -= h
    return out


#: samples over which counting noise is correlated (0: independent Poisson draws); a
#: run's is ~10-15 (lag-1 autocorrelation 0.95 at N = 337)
NOISE_TAU = 0.0


def correlated_counts(
    mean: np.ndarray, rng, velocity: float, dt: float, dy: float, tau: float = NOISE_TAU
) -> np.ndarray:
    """Whole counts with Poisson variance (= mean), the noise carried by the grains at
    ``velocity`` and renewed over ``tau`` samples (AR(1) in the grains' frame, shifted
    exactly by a Fourier phase in the periodic tube), rounded: in a run the same
    grains stay together for a while and move with the flow."""
    nt, nb = mean.shape
    if tau <= 0:
        return rng.poisson(np.clip(mean, 0, None)).astype(float)
    rho = math.exp(-1.0 / tau)
    k = 2 * np.pi * np.fft.fftfreq(nb, d=dy)
    shift = np.exp(-1j * k * velocity * dt)
    xi = np.empty((nt, nb))
    cur = rng.standard_normal(nb)
    fresh = rng.standard_normal((nt, nb)) * math.sqrt(1 - rho * rho)
    for t in range(nt):
        xi[t] = cur
        cur = rho * np.fft.ifft(np.fft.fft(cur) * shift).real + fresh[t]
    return np.clip(np.rint(mean + np.sqrt(np.clip(mean, 0, None)) * xi), 0, None)


def _fields(
    expected: np.ndarray, vy: np.ndarray, rng, dt: float, length: float, v_flow: float
) -> Fields:
    nt, nb = expected.shape
    edges = np.linspace(0.0, length, nb + 1)
    area = np.full(nb, length / nb)
    count = correlated_counts(np.clip(expected, 0, None) * area[None, :], rng, v_flow, dt,
                              length / nb)  # fmt: skip
    occupied = count > 0
    noise = 20.0 / np.sqrt(np.where(occupied, count, 1.0))
    v = np.where(occupied, vy + noise * rng.standard_normal(vy.shape), np.nan)
    return Fields(
        time=np.arange(nt) * dt, edges=edges, count=count, vy=v, area=area,
        length=float(length), periodic=True, source="synthetic front",
    )  # fmt: skip


def homogeneous_states(
    densities=(8.0, 12.0, 16.0, 20.0, 24.0, 27.0), nt: int = 400, seed: int = 0, flux=None
) -> list[Fields]:
    """Uniform runs at the given densities, v = J(n)/n + noise (the fields' own J)."""
    flux = flux or test_flux()
    rng = np.random.default_rng(seed)
    nb, length, dt = PAPER_TUBE["nb"], PAPER_TUBE["length"], PAPER_TUBE["dt"]
    out = []
    for n in densities:
        expected = np.full((nt, nb), float(n))
        v = float(flux(np.array(n)) / n)
        out.append(_fields(expected, np.full((nt, nb), v), rng, dt, length, v))
    return out


def test_flux(alpha: float = 40.0):
    """The classes' J(n) = -alpha n (1 - n / 30): convex, J' = 0 at n = 15, v = J/n < 0.

    Flatter than the tube's (:func:`.synthetic.parabolic_flux`, alpha = 123): a
    Lighthill-Whitham bump of contrast ~1 spreads over the tube in ~1 s instead of
    0.1 s, long enough to be tracked (a periodic LW solution always decays)."""
    return parabolic_flux(alpha=alpha, n_max=30.0)


def front_fields(
    kind: str, seed: int, nt: int = 400, flux=None, length: float = 15.0
) -> tuple[Fields, dict]:
    """One realisation of class ``kind`` in a periodic tube of ``length`` (1-cm bins)
    and its truth (speed where known, parameters)."""
    flux = flux or test_flux()
    rng = np.random.default_rng(seed)
    nb, dt = int(round(length)), PAPER_TUBE["dt"]
    edges = np.linspace(0.0, length, nb + 1)
    time = np.arange(nt) * dt
    n0 = float(rng.uniform(12.0, 15.0))
    amp = float(rng.uniform(0.7, 1.0)) * n0
    width = float(rng.uniform(1.2, 1.8))
    pos = float(rng.uniform(0.0, length))
    v_flow = float(flux(np.array(n0)) / n0)
    truth: dict = {"kind": kind, "n0": n0, "amplitude": amp}
    if kind == "kinetic":
        cells = 8 * nb
        x = (np.arange(cells) + 0.5) * length / cells
        d = (x - pos + length / 2) % length - length / 2
        start = n0 + amp * np.exp(-0.5 * (d / width) ** 2)
        n_star = 15.0  # parabolic_flux's default minimum of J, n_max / 2
        fine = lighthill_whitham(start[None, :], length / cells, nt, dt, flux, flux.slope,
                                 n_star)[0]  # fmt: skip
        expected = fine.reshape(nt, nb, 8).mean(axis=2)
        vy = flux(expected) / expected
        truth["speed_range"] = (float(flux.slope(n0)), float(flux.slope(n0 + amp)))
    else:
        slopes = sorted((float(flux.slope(n0)), float(flux.slope(n0 + amp))))
        if kind == "advected":
            c = v_flow
            growth = 0.0
        elif kind == "dynamic":
            c = float(rng.uniform(-60.0, 60.0))
            growth = float(rng.uniform(1.0, 1.6)) / (nt * dt)  # x 2.7 .. 5 over the record
            amp = amp / math.exp(growth * nt * dt * 0.5)
        else:  # rigid, unrelated to J(n): outside its speeds and the mean flow by 15 cm/s
            while True:
                c = float(rng.uniform(-80.0, 80.0))
                if (c < slopes[0] - 15 or c > slopes[1] + 15) and abs(c - v_flow) > 15:
                    break
            growth = 0.0
        bump = Bump(speed=c, amplitude=amp, width=width, position=pos, growth_rate=growth)
        expected = expected_density([bump], time, edges, length, n0)
        if kind == "rigid":
            j = flux(np.array(n0)) + c * (expected - n0)
            vy = j / expected
        else:  # advected, dynamic: the grains' velocity does not depend on the density
            vy = np.full_like(expected, v_flow)
        truth["speed"] = c
    return _fields(expected, vy, rng, dt, length, v_flow), truth


def equilibrium_of(states: list[Fields]):
    """J(n) of homogeneous fields: per field <n> and <n> v_cm with its block error."""

    pts = []
    for f in states:
        v = block_mean(f.cm_velocity())
        nbar = f.mean_density()
        pts.append((nbar, nbar * v.mean, nbar * v.err))
    return fit_equilibrium(*zip(*pts, strict=True))


def planted_speed(truth: dict) -> float:
    """The speed the planted pattern is expected near (kinetic: the middle of J's
    characteristic speeds over its densities)."""
    if "speed" in truth:
        return float(truth["speed"])
    lo, hi = truth["speed_range"]
    return 0.5 * (lo + hi)


def classify(fields: Fields, truth: dict, eq) -> str:
    """Verdict of the tracking population nearest the planted speed ("none" if no
    population): the verdict itself never sees the truth."""

    pops = populations(track_regions(fields))
    if not pops:
        return "none"
    target = planted_speed(truth)
    pop = min(pops, key=lambda p: abs(p.speed - target))
    flow = block_mean(fields.cm_velocity())
    return judge_population(pop, (flow.mean, flow.err), eq).verdict
