"""Kinetic, dynamic or advected? A test that could say otherwise, per wave and per branch.

The paper's kinetic wave (eq. ``eq:kvel``) moves at the slope of the flux-density curve.
For small fluctuations that is the *tangent* dj/dn at the mean density; a cluster of
finite amplitude is a jam between a dilute and a dense state and moves at the *chord*
slope ``(j(n_dense) - j(n_dilute)) / (n_dense - n_dilute)`` between them (the
Lighthill-Whitham shock speed). The tangent comes from the run's own flux-density curve;
the chord from its density histogram split at the mean density: the dilute and dense
states are the mean density and mean flux of the bins below and above it (a bin is
classed by the density of its neighbours, two bins each side over 5 samples, itself left
out: its own counting noise then does not decide its class, and the conditional means
keep the chord of a two-state pattern exact),
``(<j>_dense - <j>_dilute) / (<n>_dense - <n>_dilute)`` (conditional means, so that
bins put in the wrong state by counting noise shift numerator and denominator alike),
with a block error over time blocks of at least 2 tau. This is mass conservation across
the jam (Rankine-Hugoniot): any pattern that translates rigidly between two states
satisfies it, so it checks the speed against the states; what separates a kinetic wave
from density carried by the flow or a growing instability are the next two tests.

Verdicts, in this order (``judge``):

* **dynamic**: the density contrast grows significantly (growth rate more than
  :data:`granwaves.stats.SIGNIFICANT_SIGMA` errors above zero and by at least
  ``GROWTH_FACTOR`` over the record), eq. ``eq:wk`` with Im omega > 0;
* **advected**: the pattern moves with the particles, speed = centre-of-mass velocity
  within :data:`granwaves.stats.AGREE_SIGMA` errors, and does not grow: density disorder
  carried by the flow, not a wave;
* **kinetic**: the speed matches the tangent or the chord, or lies between them (a
  disturbance of intermediate amplitude moves between the small-amplitude and the jam
  limits), and the contrast does not grow;
* **undetermined** otherwise, or when an error bar is missing.

The density-velocity correlation (slow where dense, :mod:`.character`) is reported as
supporting evidence only: any flow with slow clusters shows it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granwaves.fields import Fields
from granwaves.stats import AGREE_SIGMA, SIGNIFICANT_SIGMA, block_error, z_score

#: a contrast "grows" only if it grows by at least this factor over the record
GROWTH_FACTOR = 1.5

KINETIC = "kinetic"
DYNAMIC = "dynamic"
ADVECTED = "advected"
UNDETERMINED = "undetermined"


@dataclass(frozen=True)
class Comparison:
    """speed - reference, with its error and z (None when it cannot be tested)."""

    reference: float | None
    reference_err: float | None
    difference: float | None
    difference_err: float | None

    @property
    def z(self) -> float | None:
        return z_score(self.difference, self.difference_err, 0.0, None)

    @property
    def agree(self) -> bool | None:
        z = self.z
        return None if z is None else bool(abs(z) < AGREE_SIGMA)

    def to_json(self) -> dict:
        return {
            "reference": self.reference,
            "reference_err": self.reference_err,
            "difference": self.difference,
            "difference_err": self.difference_err,
            "z": self.z,
            "agree": self.agree,
        }


def compare(
    speed: float | None, speed_err: float | None, ref: float | None, ref_err: float | None
) -> Comparison:
    """Comparison of one run's speed with a reference (independent errors)."""
    ok = [v is not None and math.isfinite(v) for v in (speed, ref)]
    if not all(ok):
        return Comparison(ref, ref_err, None, None)
    errs = [e for e in (speed_err, ref_err) if e is not None and math.isfinite(e)]
    err = math.sqrt(sum(e * e for e in errs)) if speed_err is not None and errs else None
    return Comparison(ref, ref_err, speed - ref, err)  # type: ignore[operator]


@dataclass(frozen=True)
class States:
    """The dilute and dense states of a run (mean densities below / above the mean)."""

    dilute: float
    dense: float


def neighbour_density(fields: Fields, reach: int = 2, samples: int = 5) -> np.ndarray:
    """Mean density of the ``reach`` bins each side (the bin itself left out), averaged
    over ``samples`` samples."""
    # lazy: scipy.ndimage +272 ms at import (bench_imports.py)
    from scipy.ndimage import convolve1d, uniform_filter1d

    kernel = np.ones(2 * reach + 1)
    kernel[reach] = 0.0
    kernel /= kernel.sum()
    mode = "wrap" if fields.periodic else "nearest"
    n = convolve1d(fields.density, kernel, axis=1, mode=mode)
    return uniform_filter1d(n, size=samples, axis=0, mode="nearest")


def _chord(
    n: np.ndarray, j: np.ndarray, smooth: np.ndarray, split: float
) -> tuple[float, float, float]:
    lo, hi = smooth < split, smooth >= split
    if not lo.any() or not hi.any():
        return math.nan, math.nan, math.nan
    n_lo, n_hi = float(n[lo].mean()), float(n[hi].mean())
    if n_hi <= n_lo:
        return math.nan, n_lo, n_hi
    return float((j[hi].mean() - j[lo].mean()) / (n_hi - n_lo)), n_lo, n_hi


def chord_slope(
    fields: Fields, tau: float = 0.5, n_blocks: int = 8, min_block: int = 32
) -> tuple[float | None, float | None, States | None]:
    """Chord slope between the dilute and dense states (module docstring), its block
    error (None if fewer than 4 blocks of 2 tau) and the states."""

    # empty bins count, with n = j = 0: leaving them out would bias the dilute state
    occ = (fields.count == 0) | np.isfinite(fields.vy)
    n = fields.density
    j = np.where((fields.count > 0) & np.isfinite(fields.vy), fields.vy * n, 0.0)
    smooth = neighbour_density(fields)
    split = float(n[occ].mean()) if occ.any() else math.nan
    chord, n_lo, n_hi = _chord(n[occ], j[occ], smooth[occ], split)
    if not math.isfinite(chord):
        return None, None, None
    length = max(min_block, int(math.ceil(2 * tau)))
    nb = min(n_blocks, fields.nt // length)
    per_block = []
    if nb >= 4:
        size = fields.nt // nb
        for i in range(nb):
            sl = slice(i * size, (i + 1) * size)
            o = occ[sl]
            per_block.append(_chord(n[sl][o], j[sl][o], smooth[sl][o], split)[0])
    err = block_error(per_block) if len(per_block) >= 4 else None
    return chord, err, States(n_lo, n_hi)


def grows(growth: float | None, growth_err: float | None, record_s: float) -> bool:
    """Significant growth (SIGNIFICANT_SIGMA) by at least GROWTH_FACTOR over the record."""
    if (
        growth is None
        or growth_err is None
        or not (math.isfinite(growth) and math.isfinite(growth_err))
    ):
        return False
    return growth > SIGNIFICANT_SIGMA * growth_err and math.exp(growth * record_s) >= GROWTH_FACTOR


def judge(
    vs_flow: Comparison,
    vs_tangent: Comparison,
    vs_chord: Comparison,
    growth: float | None,
    growth_err: float | None,
    record_s: float,
) -> tuple[str, list[str]]:
    """The verdict (module docstring) and its reasons."""
    reasons = []

    def describe(name: str, c: Comparison) -> str:
        if c.z is None:
            return f"{name}: not testable (missing value or error)"
        word = "agrees" if c.agree else "differs"
        return (
            f"speed - {name} = {c.difference:.3g} +- {c.difference_err:.2g} (z = {c.z:.1f}): {word}"
        )

    growing = grows(growth, growth_err, record_s)
    g = "n/a" if growth is None or not math.isfinite(growth) else f"{growth:.3g}"
    ge = "n/a" if growth_err is None or not math.isfinite(growth_err) else f"{growth_err:.2g}"
    reasons.append(f"contrast growth {g} +- {ge} 1/s: " + ("grows" if growing else "no growth"))
    reasons += [
        describe("v_cm", vs_flow),
        describe("tangent dj/dn", vs_tangent),
        describe("chord dj/dn", vs_chord),
    ]
    if growing:
        return DYNAMIC, reasons
    if vs_flow.agree:
        return ADVECTED, reasons
    if vs_tangent.agree or vs_chord.agree:
        return KINETIC, reasons
    if vs_tangent.z is not None and vs_chord.z is not None and vs_tangent.z * vs_chord.z < 0:
        reasons.append("the speed lies between the tangent and the chord slope")
        return KINETIC, reasons
    if all(c.z is None for c in (vs_flow, vs_tangent, vs_chord)):
        reasons.append("no error bars: undetermined")
    return UNDETERMINED, reasons
