"""The typed scenario model (:mod:`~granwaves.model.sections`) and the key table it is
built from (:mod:`~granwaves.model.schema`)."""

from __future__ import annotations

from granwaves.model.sections import ParticleSettings, RunParameters, ScenarioModel, Spec

__all__ = ["ParticleSettings", "RunParameters", "ScenarioModel", "Spec"]
