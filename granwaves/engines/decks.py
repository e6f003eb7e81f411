"""The deck the LAMMPS and numpy engines run (and the LIGGGHTS engine maps onto),
rendered once per run from the typed model, and the manifest's record of it.

:class:`DeckCache` renders :func:`granwaves.deck.build_deck` for a (scenario, packing)
and keeps it for the next question about the same objects (the manifest's record
before the run, the run itself, the overlap record after it).
"""

from __future__ import annotations

from granwaves.deck import Deck, build_deck
from granwaves.model import ScenarioModel
from granwaves.packing import Packing


def deck_facts(deck: Deck, scenario: ScenarioModel) -> dict:
    """The manifest's record of a deck (the LAMMPS-evaluated coefficients, the radius
    classes' force errors, the mass convention), for every engine that runs this deck's
    model or maps onto it."""
    law = deck.model.material  # contact.model = "hertz_mindlin" (granwaves.material_law)
    p = scenario.particles
    material = (
        {}
        if law is None
        else {"material_law": law.facts(p.mean_mass, p.radius_mean, scenario.impact_speed)}
    )
    return {
        **material,
        "lammps_coefficients": {"pair": deck.pair.as_dict(), "wall": deck.wall.as_dict()},
        "contact_classes": deck.contact_classes,  # run.radius_classes: largest force errors
        "particle_mass": {  # particles.mass: the convention and a mean particle's mass (g)
            "convention": deck.model.particles.mass_convention,
            "mean_particle": scenario.particles.mean_mass,
        },
    }


class DeckCache:
    """The deck of the last (scenario, packing) asked for (the same objects): an engine
    renders a run's deck once, for its manifest record before the run and for the run."""

    def __init__(self) -> None:
        self._inputs: tuple[ScenarioModel, Packing] | None = None
        self._deck: Deck | None = None

    def __call__(self, scenario: ScenarioModel, packing: Packing) -> Deck:
        inputs = self._inputs
        if (
            self._deck is None
            or inputs is None
            or inputs[0] is not scenario
            or inputs[1] is not packing
        ):
            self._deck, self._inputs = build_deck(scenario, packing), (scenario, packing)
        return self._deck
