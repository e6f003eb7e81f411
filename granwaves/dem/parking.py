"""The open bottom's parking rule in the reference DEM (``fix park`` of walls_hopper.lmp)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from granwaves.dem.integrators import Gear5

if TYPE_CHECKING:  # the rule is the deck model's; the DEM does not import the deck
    from granwaves.deck.model import Parking


def parking_hook(dem, rule: Parking) -> Callable:
    """End of every step: ``fix park all set 1 0 region gone vx 0 vy 0 x slot_x y slot_y``:
    a disc with y <= 0 or y >= y_out is put at rest on its slot (one per atom id)."""
    slot = (dem.ids - 1).astype(float)  # variable slot atom id-1
    cols = float(rule.cols)
    slot_x = rule.x0 + (slot - cols * np.floor(slot / cols)) * rule.pitch
    slot_y = rule.y0 + np.floor(slot / cols) * rule.pitch

    def park(d) -> None:
        y = d.positions[:, 1]
        gone = (y <= 0.0) | (y >= rule.y_out)  # regions below / out_zone (inclusive)
        if not gone.any():
            return
        idx = np.flatnonzero(gone)
        if isinstance(d.integrator, Gear5):
            r = d.integrator.r
            r[:, idx] = 0.0  # at rest on its slot: every scaled derivative 0
            r[0, idx, 0], r[0, idx, 1] = slot_x[idx], slot_y[idx]
            d.state.x = r[0].copy()
            d.state.v[idx] = 0.0
        else:
            d.state.x[idx, 0] = slot_x[idx]
            d.state.x[idx, 1] = slot_y[idx]
            d.state.v[idx] = 0.0

    return park


def run_sampled(
    dem, steps: int, sample: Callable, every: int, park: Callable | None, setup: bool = True
) -> None:
    """``dem.run`` with ``sample(dem)`` every ``every`` steps and, for an open bottom,
    ``park(dem)`` at the end of every step first (``fix park`` is defined before the
    bins, the outflow log and the dump in walls_hopper.lmp). ``setup = False`` continues the
    previous run (``run N pre no``)."""
    if park is None:
        dem.run(steps, sample, every, setup=setup)
        return

    def end_of_step(d) -> None:
        park(d)
        if d.step % every == 0:
            sample(d)

    dem.run(steps, end_of_step, 1, setup=setup)
