"""The registry of wave-speed methods: every output that shows a method loops over it.

Each :class:`WaveMethod` declares its name (the key in ``analysis.json``), its labels,
what it needs, how it measures, the columns it gives and how it shows. The outputs
loop over :func:`methods` / :func:`per_run_methods` / :func:`column_methods`:

* :func:`granwaves.analysis.waves.measure_waves`: each run's waves by every per-run
  method, paired by speed (the lead method first), in ``analysis.json`` and the output of
  ``granwaves waves`` (its text lists every per-run method per wave);
* the wave tests (:class:`~granwaves.analysis.result.WaveTest`), ``wave_speeds.csv`` /
  ``.md`` and the sweep table (``results.csv``): ``<name>_speed`` and
  ``<name>_speed_err`` of the dominant wave for each column method;
* ``waves.png``: each per-run method's block speeds with its marker;
* :mod:`~granwaves.analysis.physical_waves`: a per-run method that ``joins`` gives
  waves that join the nearest physical wave (never a wave of their own); its mean over
  the runs is in the wave's ``methods`` and, with ``has_error``, in its disagreement
  test;
* the report's wave rows (:mod:`granwaves.report.wave_rows`): one column per method.

The built-in methods: ``tracking`` (dense/dilute regions followed, the paper's "slopes
of high density regions", :mod:`.tracking`), ``fourier`` (2-D power-spectrum phase
velocities, :mod:`.spectral`), ``fourier_group`` (group velocity of an omega(k) line,
:mod:`.physical_waves`) and ``xcorr`` (space-time correlation ridges, :mod:`.xcorr`).
``xcorr`` and ``fourier`` are measured together by :func:`.waves.measure_waves` (each
confirms the other's candidates); ``tracking`` and ``fourier_group`` are measured per
physical wave. A new method measures alone, from :class:`MethodInput` (its ``measure``).

A new method is its own module, which defines a ``WaveMethod`` with a ``measure``
function, plus one line: its ``"module:NAME"`` in :data:`PLUGINS` (imported when the
registry is first asked; tests call :func:`register`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from granwaves.analysis.wavecore import Wave, WaveOptions
    from granwaves.fields import Fields


@dataclass(frozen=True)
class MethodInput:
    """What a per-run method measures from: the run's density fluctuations (samples x
    bins, detrended as for xcorr and fourier), their sampling, time blocks, the
    pattern's lifetime ``tau`` (samples; blocks should be >= 2 tau) and the options."""

    fields: Fields
    fluctuations: Any  # np.ndarray (nt, nb)
    dt: float
    dy: float
    periodic: bool
    blocks: list  # list[np.ndarray]: consecutive time blocks of ``fluctuations``
    tau: float
    options: WaveOptions


@dataclass(frozen=True)
class WaveMethod:
    """One wave-speed method and how every output shows it."""

    name: str  # key in analysis.json, column prefix (``<name>_speed``)
    label: str  # column of the report's wave rows
    needs: str  # what it measures from (documentation: "density fluctuations", "tracks")
    #: per-run waves from :class:`MethodInput`; None: built in (measured by
    #: :func:`.waves.measure_waves` or per physical wave)
    measure: Callable[[MethodInput], list[Wave]] | None = None
    per_run: bool = True  # it gives each run's waves (analysis.json, waves command, waves.png)
    lead: bool = False  # its waves lead the pairing of a run's waves (one method: xcorr)
    column: bool = True  # ``<name>_speed`` / ``_err`` columns of the wave tests and tables
    column_label: str = ""  # the per-run table's column (default: ``label``)
    joins: bool = True  # physical waves: its per-run waves join the nearest wave
    has_error: bool = True  # its speeds carry errors: it takes part in the disagreements
    marker: str = "^"  # waves.png: the marker of its block speeds

    @property
    def table_label(self) -> str:
        return self.column_label or self.label

    def columns(self) -> tuple[str, str]:
        """The names of its speed and error columns."""
        return f"{self.name}_speed", f"{self.name}_speed_err"


#: the built-in methods, in the order the report's wave rows show them
BUILT_IN: tuple[WaveMethod, ...] = (
    WaveMethod(
        "tracking",
        "tracking",
        "dense and dilute regions tracked (analysis.tracking)",
        per_run=False,
        column=False,
        joins=False,
    ),
    WaveMethod(
        "fourier",
        "Fourier (phase)",
        "density fluctuations: 2-D power spectrum",
        column_label="Fourier",
        joins=False,
        marker="s",
    ),
    WaveMethod(
        "fourier_group",
        "Fourier (group)",
        "a physical wave's omega(k) line",
        per_run=False,
        column=False,
        joins=False,
        has_error=False,
    ),
    WaveMethod(
        "xcorr",
        "xcorr",
        "density fluctuations: space-time correlation",
        lead=True,
        column=False,
        marker="o",
    ),
)

#: ``"module:NAME"`` of each further method (the one line a new method adds)
PLUGINS: tuple[str, ...] = ()

_registered: list[WaveMethod] = []
_loaded: dict[str, WaveMethod] = {}  # "module:NAME" -> the method, imported once


def _load_plugins() -> list[WaveMethod]:
    for ref in PLUGINS:
        if ref not in _loaded:
            module, _, attr = ref.partition(":")
            _loaded[ref] = getattr(importlib.import_module(module), attr)
    return [_loaded[ref] for ref in PLUGINS]


def methods() -> list[WaveMethod]:
    """Every method: the built-in ones, then the plugins, then those registered."""
    return [*BUILT_IN, *_load_plugins(), *_registered]


def per_run_methods() -> list[WaveMethod]:
    """The methods that measure each run's waves, the lead first (xcorr, fourier, ...)."""
    every = [m for m in methods() if m.per_run]
    return [m for m in every if m.lead] + [m for m in every if not m.lead]


def column_methods() -> list[WaveMethod]:
    """The methods with speed columns in the wave tests and tables (fourier, ...)."""
    return [m for m in per_run_methods() if m.column]


def method_columns(speeds: dict[str, tuple[float | None, float | None]] | None) -> dict:
    """``<method>_speed`` and ``<method>_speed_err`` of each column method from a wave
    test's ``method_speeds`` (None: no dominant wave, every column empty)."""
    out: dict[str, float | None] = {}
    for m in column_methods():
        speed, err = (speeds or {}).get(m.name, (None, None))
        out.update(zip(m.columns(), (speed, err), strict=True))
    return out


def register(method: WaveMethod) -> WaveMethod:
    """Add a method (tests; a module of the package goes into :data:`PLUGINS`)."""
    if any(m.name == method.name for m in methods()):
        raise ValueError(f"a wave method named {method.name!r} exists already")
    if method.per_run and method.measure is None:
        raise ValueError(f"wave method {method.name!r}: a per-run method needs measure")
    _registered.append(method)
    return method


def unregister(name: str) -> None:
    """Remove a method added by :func:`register`."""
    _registered[:] = [m for m in _registered if m.name != name]


@contextmanager
def registered(method: WaveMethod) -> Iterator[WaveMethod]:
    """``with registered(m):`` the method is in the registry, and afterwards not."""
    register(method)
    try:
        yield method
    finally:
        unregister(method.name)
