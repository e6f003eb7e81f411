"""The options of one analysis (:class:`AnalysisOptions`), shared by the pipeline, its
provenance record and the commands that build them from flags."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from granwaves.analysis import DEFAULT_SKIP
from granwaves.analysis.character import CharacterOptions
from granwaves.analysis.flux import FluxOptions
from granwaves.analysis.tracking import TrackingOptions
from granwaves.analysis.wavecore import WaveOptions

#: steady-state thresholds r of the sensitivity scan (the paper: "0.1 to infinity")
R_SCAN = (0.5, 1.0, 2.0, math.inf)


@dataclass(frozen=True)
class AnalysisOptions:
    skip: float = DEFAULT_SKIP
    waves: WaveOptions = field(default_factory=WaveOptions)
    flux: FluxOptions = field(default_factory=FluxOptions)
    character: CharacterOptions = field(default_factory=CharacterOptions)
    r_scan: tuple[float, ...] = R_SCAN
    tracking: TrackingOptions = field(default_factory=TrackingOptions)
