"""The deck: one model of the simulation (:mod:`~granwaves.deck.model`), rendered to
``deck.lmp`` + ``particles.data`` (:mod:`~granwaves.deck.render`) and run by either
engine. :mod:`~granwaves.deck.reader` reads a rendered deck back: a test oracle only."""

from __future__ import annotations

from granwaves.deck.model import (
    NEIGHBOR_EVERY,
    NEIGHBOR_SKIN_RADII,
    PARK_PITCH_DIAMETERS,
    PARK_TOP_ROWS,
    SORT_EVERY,
    THERMO_EVERY_MAX,
    Bins,
    Box,
    Contacts,
    DeckModel,
    Dump,
    Parking,
    Particles,
    RunSettings,
    Walls,
    build_model,
    contact_mapping,
    lammps_equal,
)
from granwaves.deck.render import Deck, build_deck, data_file_text, render

__all__ = [
    "NEIGHBOR_EVERY",
    "NEIGHBOR_SKIN_RADII",
    "PARK_PITCH_DIAMETERS",
    "PARK_TOP_ROWS",
    "SORT_EVERY",
    "THERMO_EVERY_MAX",
    "Bins",
    "Box",
    "Contacts",
    "Deck",
    "DeckModel",
    "Dump",
    "Parking",
    "Particles",
    "RunSettings",
    "Walls",
    "build_deck",
    "build_model",
    "contact_mapping",
    "data_file_text",
    "lammps_equal",
    "render",
]
