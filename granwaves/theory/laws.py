"""Material laws f_ij(p) of eq. ``eq:bagnold`` and checks of formula domains.

The paper leaves f_xx, f_xy, f_yy "system dependent"; it fits them by power laws
``f0 * p**m`` in the hopper section (before eq. ``eq:hopsteady2``). A law here is
any callable of the packing fraction p; :class:`PowerLaw` also knows its exact
derivatives; :class:`PolynomialSurface` and :class:`MeasuredClosure` are closures
f(rho, V) measured from a simulation's coarse-grained fields (issue 26), with their
jackknife band. All domain errors are :class:`granwaves.errors.InputError` naming
the parameter, so the command line exits with code 2.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from granwaves.errors import InputError

Law = Callable[[float], float]

#: relative step of the central difference used for laws without a derivative
_DIFF_STEP = 1.0e-5


@dataclass(frozen=True)
class PowerLaw:
    """``f(p) = coefficient * p**exponent``, the paper's fit f_ij ~ f_ij^o p^m."""

    coefficient: float
    exponent: float = 0.0

    def __call__(self, p):
        return self.coefficient * p**self.exponent

    def derivative(self, p):
        """df/dp."""
        return self.coefficient * self.exponent * p ** (self.exponent - 1.0)

    def second_derivative(self, p):
        """d^2f/dp^2."""
        m = self.exponent
        return self.coefficient * m * (m - 1.0) * p ** (m - 2.0)


def derivative(law: Law, p: float) -> float:
    """df/dp: exact for a :class:`PowerLaw` (or any object with ``.derivative``),
    otherwise a central difference with relative step 1e-5."""
    exact = getattr(law, "derivative", None)
    if exact is not None:
        return float(exact(p))
    h = _DIFF_STEP * max(abs(p), 1.0e-3)
    return float((law(p + h) - law(p - h)) / (2.0 * h))


def require_finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise InputError(f"{name} = {value!r} must be a finite number")
    return value


def require_positive(name: str, value: float) -> float:
    value = require_finite(name, value)
    if value <= 0.0:
        raise InputError(f"{name} = {value:g} must be > 0")
    return value


def require_nonnegative(name: str, value: float) -> float:
    value = require_finite(name, value)
    if value < 0.0:
        raise InputError(f"{name} = {value:g} must be >= 0")
    return value


def require_packing_fraction(name: str, p: float) -> float:
    """A volume (area) fraction p of eq. ``eq:bagnold``: 0 < p < 1."""
    p = require_finite(name, p)
    if not 0.0 < p < 1.0:
        raise InputError(f"packing fraction {name} = {p:g} must lie in (0, 1)")
    return p


def require_law_positive(name: str, law: Law, p: float) -> float:
    """f_ij(p) > 0: the Bagnold stresses of eq. ``eq:bagnold`` are positive."""
    value = require_finite(f"{name}(p)", law(p))
    if value <= 0.0:
        raise InputError(f"{name}(p={p:g}) = {value:g} must be > 0 (a Bagnold stress coefficient)")
    return value


# --------------------------------------------------------------------------- measured closures


@dataclass(frozen=True)
class PolynomialSurface:
    """A closure fitted to measurements: sum_ij c_ij a^i b^j with a = (rho - rho_c) /
    rho_s, b = (V - v_c) / v_s (``powers`` the (i, j) pairs; j = 0 only: a law of rho
    alone). Callable as law(rho, V) with exact partial derivatives ``d_rho``, ``d_v``
    (what :mod:`granwaves.theory.measured` uses)."""

    powers: tuple[tuple[int, int], ...]
    coefficients: tuple[float, ...]
    rho_c: float
    rho_s: float
    v_c: float = 0.0
    v_s: float = 1.0

    def _ab(self, rho, v):
        return (np.asarray(rho, float) - self.rho_c) / self.rho_s, (
            np.asarray(v, float) - self.v_c
        ) / self.v_s

    def _pows(self, rho, v):
        a, b = self._ab(rho, v)
        n = max(max(i, j) for i, j in self.powers) + 1
        pa, pb = [np.ones_like(a)], [np.ones_like(b)]
        for _ in range(n):
            pa.append(pa[-1] * a)
            pb.append(pb[-1] * b)
        return pa, pb

    def __call__(self, rho, v=0.0):
        pa, pb = self._pows(rho, v)
        return sum(c * pa[i] * pb[j] for (i, j), c in self._items())

    def d_rho(self, rho, v=0.0):
        pa, pb = self._pows(rho, v)
        out = sum((c * i * pa[i - 1] * pb[j] for (i, j), c in self._items() if i), 0.0 * pa[0])
        return out / self.rho_s

    def d_v(self, rho, v=0.0):
        pa, pb = self._pows(rho, v)
        out = sum((c * j * pa[i] * pb[j - 1] for (i, j), c in self._items() if j), 0.0 * pa[0])
        return out / self.v_s

    def _items(self):
        return zip(self.powers, self.coefficients, strict=True)


@dataclass(frozen=True)
class LogPolynomialSurface:
    """exp(log_law(rho, V)): a positive closure whose logarithm is a
    :class:`PolynomialSurface` (stresses and friction that rise steeply towards
    jamming), with exact partial derivatives."""

    log_law: PolynomialSurface

    def __call__(self, rho, v=0.0):
        return np.exp(self.log_law(rho, v))

    def d_rho(self, rho, v=0.0):
        return self(rho, v) * self.log_law.d_rho(rho, v)

    def d_v(self, rho, v=0.0):
        return self(rho, v) * self.log_law.d_v(rho, v)


@dataclass(frozen=True)
class MeasuredClosure:
    """A measured closure: the fit to all the data (``law``) and the same fit with each
    replicate (seed, or time block of a single run) left out in turn (``jackknife``),
    over the domain it was measured on (``rho_range``, ``v_range``). ``band`` and
    :func:`jackknife_error` give the delete-one jackknife's standard error of the law or
    of anything computed from it."""

    law: PolynomialSurface | LogPolynomialSurface
    jackknife: tuple[PolynomialSurface | LogPolynomialSurface, ...]
    rho_range: tuple[float, float]
    v_range: tuple[float, float]
    replicate_kind: str  # "seeds" or "time blocks of one run"

    def __call__(self, rho, v=0.0):
        return self.law(rho, v)

    def d_rho(self, rho, v=0.0):
        return self.law.d_rho(rho, v)

    def d_v(self, rho, v=0.0):
        return self.law.d_v(rho, v)

    def band(self, rho, v=0.0):
        """(value, standard error) of the law at (rho, V)."""
        return self.law(rho, v), jackknife_error([j(rho, v) for j in self.jackknife])


def jackknife_error(values) -> np.ndarray:
    """sqrt((m - 1)/m sum (x_i - mean)^2) of m delete-one estimates (NaN if m < 2)."""
    x = np.asarray(values, dtype=float)
    m = x.shape[0]
    if m < 2:
        return np.full(x.shape[1:], np.nan)
    return np.sqrt((m - 1) / m * np.sum((x - x.mean(axis=0)) ** 2, axis=0))
