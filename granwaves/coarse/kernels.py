"""Coarse-graining kernels along the flow axis (Weinhart et al., Granular Matter 14, 289
(2012); Goldhirsch, Granular Matter 12, 239 (2010)).

A kernel phi(s) of the axial distance s = y - y_i, normalised so that its integral over
the line is 1, with compact support |s| < ``cutoff``. Both kernels are specified by the
same ``width`` w, their standard deviation (MercuryCG's convention), so that a Gaussian
and a Lucy field of one width smooth alike:

* :class:`Gaussian`: exp(-s^2 / 2 w^2) - exp(-9 / 2), cut at 3 w and normalised: shifted
  so that it reaches 0 continuously at the cutoff (a plain cut Gaussian jumps by 1.1 %
  of its peak there, and a disc crossing a grid point's cutoff would then change the
  density by a step that no momentum flux carries: the continuity equation would fail);
  its standard deviation is 0.9866 w (width = the Gaussian's parameter w);
* :class:`Lucy`: the 1-D Lucy polynomial (5 / 4 c)(1 + 3 |s|/c)(1 - |s|/c)^3 with
  c = w sqrt(21 / 2) (its variance is 2 c^2 / 21), smooth (C^2) at the cutoff.

Each gives ``value`` and ``derivative`` (d phi / ds, for the exact spatial derivative of
a coarse-grained field, used in the continuity check) on arrays.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from granwaves.errors import InputError

#: the Gaussian's cutoff in standard deviations (Weinhart et al. 2012: 3 w)
GAUSSIAN_CUTOFF_SIGMAS = 3.0
#: the Lucy kernel's cutoff over its standard deviation: sqrt(21 / 2)
LUCY_CUTOFF_SIGMAS = math.sqrt(21.0 / 2.0)


@dataclass(frozen=True)
class Kernel(ABC):
    """A normalised 1-D kernel of standard deviation ``width`` (cm)."""

    width: float

    #: ``--cg-kernel`` name
    name = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.width) and self.width > 0):
            raise InputError(f"the coarse-graining width must be positive, got {self.width}")

    @property
    @abstractmethod
    def cutoff(self) -> float:
        """phi(s) = 0 for |s| >= cutoff (cm)."""

    @abstractmethod
    def value(self, s: np.ndarray) -> np.ndarray:
        """phi(s) (1/cm)."""

    @abstractmethod
    def derivative(self, s: np.ndarray) -> np.ndarray:
        """d phi / ds (1/cm^2)."""

    def value_and_derivative(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(phi(s), d phi / ds): what a stencil needs, in one pass where that is cheaper."""
        return self.value(s), self.derivative(s)


@dataclass(frozen=True)
class Gaussian(Kernel):
    """exp(-s^2 / 2 w^2) - exp(-9/2) for |s| < 3 w (continuous at the cut), normalised."""

    name = "gaussian"

    @property
    def cutoff(self) -> float:
        return GAUSSIAN_CUTOFF_SIGMAS * self.width

    @property
    def floor(self) -> float:
        """exp(-cutoff^2 / 2 w^2): the shift that makes phi vanish at the cutoff."""
        return math.exp(-0.5 * GAUSSIAN_CUTOFF_SIGMAS**2)

    @property
    def _norm(self) -> float:
        cut = GAUSSIAN_CUTOFF_SIGMAS / math.sqrt(2.0)
        area = math.sqrt(2.0 * math.pi) * self.width * math.erf(cut)
        return 1.0 / (area - 2.0 * self.cutoff * self.floor)

    def value(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        phi = self._norm * (np.exp(-0.5 * (s / self.width) ** 2) - self.floor)
        return np.where(np.abs(s) < self.cutoff, phi, 0.0)

    def derivative(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        gauss = self._norm * np.exp(-0.5 * (s / self.width) ** 2)
        return np.where(np.abs(s) < self.cutoff, -s / self.width**2 * gauss, 0.0)

    def value_and_derivative(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """phi and d phi / ds from one exponential, in place (the stencil's cost)."""
        s = np.asarray(s, dtype=float)
        e = np.multiply(s, 1.0 / self.width)
        np.multiply(e, e, out=e)
        np.multiply(e, -0.5, out=e)
        np.exp(e, out=e)
        outside = np.abs(s) >= self.cutoff
        phi = np.subtract(e, self.floor)
        np.multiply(phi, self._norm, out=phi)
        phi[outside] = 0.0
        dphi = np.multiply(e, -self._norm / self.width**2, out=e)
        np.multiply(dphi, s, out=dphi)
        dphi[outside] = 0.0
        return phi, dphi


@dataclass(frozen=True)
class Lucy(Kernel):
    """The 1-D Lucy kernel (5 / 4c)(1 + 3u)(1 - u)^3, u = |s| / c, c = w sqrt(21/2)."""

    name = "lucy"

    @property
    def cutoff(self) -> float:
        return LUCY_CUTOFF_SIGMAS * self.width

    def value(self, s: np.ndarray) -> np.ndarray:
        c = self.cutoff
        u = np.minimum(np.abs(np.asarray(s, dtype=float)) / c, 1.0)
        return 5.0 / (4.0 * c) * (1.0 + 3.0 * u) * (1.0 - u) ** 3

    def derivative(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        c = self.cutoff
        u = np.minimum(np.abs(s) / c, 1.0)
        return -np.sign(s) * 15.0 / c**2 * u * (1.0 - u) ** 2

    def value_and_derivative(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """phi and d phi / ds from one (1 - u) power."""
        s = np.asarray(s, dtype=float)
        c = self.cutoff
        u = np.minimum(np.abs(s) / c, 1.0)
        one_minus = 1.0 - u
        square = one_minus * one_minus
        phi = (5.0 / (4.0 * c)) * (1.0 + 3.0 * u) * square * one_minus
        return phi, (-15.0 / c**2) * np.sign(s) * u * square


#: ``--cg-kernel`` -> kernel class
KERNELS: dict[str, type[Kernel]] = {"gaussian": Gaussian, "lucy": Lucy}


def make_kernel(name: str, width: float) -> Kernel:
    """The kernel ``name`` ("gaussian" | "lucy") of standard deviation ``width``."""
    if name not in KERNELS:
        raise InputError(f"--cg-kernel must be one of {', '.join(KERNELS)}, got {name!r}")
    return KERNELS[name](float(width))
