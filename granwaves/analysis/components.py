"""The up- and down-going components of a periodic run's density, each tracked on its own.

Why: a dense tube can carry two patterns at once (Table ``table:vdense``, N = 337): dense
bands climbing the tube (the kinetic wave) and the grains' own density texture falling
with the mean flow. In the space-time picture they cross; a dense region of the
sum is pulled by both, so tracking it measures neither (its speed falls between them),
and the falling texture has no region of its own that stands out of the bands.

The f-k *fan filter* of wave analysis (seismic profiles split into up- and down-going
waves the same way) separates them: the density fluctuation delta n(t, y) is Fourier
transformed in time and along the tube, and a component keeps only the modes whose
phase velocity -omega/k has its sign (:func:`directional_component`); the mean density
and the zero-frequency and zero-wavenumber modes (no direction) are kept in neither
fluctuation, so each component is <n> plus the part of delta n moving its way. Each
component is then tracked as the density itself is (:mod:`.tracking`): the speed of a
component's regions is free (0 to infinity in its direction), only its sign is set.

Periodic runs only (tubes and the re-fed hoppers, whose density the Fourier method
already treats as periodic): along an open tube or hopper the field is not periodic in
y and its Fourier modes are not travelling waves; there the density itself is tracked.
The zero-frequency modes (the time-mean profile: a hopper's dense bottom) belong to
neither component, as the hopper's tracking follows the fluctuations about each bin's
time mean (:mod:`.tracking`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from granwaves.analysis.fieldsio import Fields
from granwaves.analysis.tracking import Tracking, TrackingOptions, track_regions

#: direction name -> sign of the phase velocity kept
DIRECTIONS = {"up": 1.0, "down": -1.0}


def directional_component(fields: Fields, direction: str) -> Fields:
    """``fields`` with its density replaced by <n> plus the modes of delta n(t, y) that
    move ``direction`` ("up": -omega/k > 0, "down": < 0); velocities and forces kept."""
    sign = DIRECTIONS[direction]
    n = fields.density
    nbar = float(n.mean())
    spectrum = np.fft.fft2(n - nbar)
    # numpy's forward transform holds mode (f, q) as exp(+2 pi i (f t + q y)): phase
    # velocity -f / q, so a mode moves up iff f and q have opposite signs
    f = np.fft.fftfreq(fields.nt, fields.dt)[:, None]
    q = np.fft.fftfreq(fields.nb, fields.dy)[None, :]
    keep = -np.sign(f) * np.sign(q) == sign
    part = np.real(np.fft.ifft2(np.where(keep, spectrum, 0.0))) + nbar
    return replace(
        fields, count=part * fields.area[None, :], source=f"{fields.source} ({direction})"
    )


@dataclass
class Component:
    """One direction's part of a run's density and the regions tracked in it."""

    direction: str
    fields: Fields
    tracking: Tracking
    #: the component's share of the density's fluctuation variance: how much of the
    #: picture moves this way (a rigid pattern puts < 2 % into the other direction)
    power_share: float


def track_components(fields: Fields, opts: TrackingOptions | None = None) -> dict[str, Component]:
    """Each direction's component, tracked (module docstring); {} unless the run is
    periodic and long enough to be transformed."""
    if not fields.periodic or fields.nt < 8 or fields.nb < 4:
        return {}
    out = {}
    total = float(np.var(fields.density))
    for d in DIRECTIONS:
        part = directional_component(fields, d)
        share = float(np.var(part.density)) / total if total > 0 else 0.0
        out[d] = Component(d, part, track_regions(part, opts), share)
    return out
