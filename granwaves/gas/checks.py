"""The ``[gas]`` section's own rules (called by :func:`granwaves.scenario.validate`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from granwaves.errors import InputError
from granwaves.gas.drag import DRAG_LAWS

if TYPE_CHECKING:
    from granwaves.model import ScenarioModel


def check_gas(model: ScenarioModel) -> None:
    """InputError naming the ``gas.`` key a scenario gets wrong (checked even when off)."""
    gas = model.gas
    for key in ("viscosity", "density", "cell_height"):
        if getattr(gas, key) < 0:
            raise InputError(f"gas.{key} must not be negative, got {getattr(gas, key)}")
    if gas.coupling_interval < 1:
        raise InputError(f"gas.coupling_interval must be at least 1, got {gas.coupling_interval}")
    if not gas.enabled:
        return
    dim = model.geometry.dimension
    law = gas.drag_law(dim)
    if DRAG_LAWS[law][1] != dim:
        fits = ", ".join(name for name, (_, d) in DRAG_LAWS.items() if d == dim)
        raise InputError(
            f"gas.drag = {law!r} is a law for {DRAG_LAWS[law][1]}-d grains, the geometry is "
            f"{dim}-d: use one of {fits} (or auto)"
        )
    if dim == 2 and model.particles.mass != "disc":
        raise InputError(
            "gas.enabled = true in 2-d needs particles.mass = 'disc' (each disc is a cylinder "
            "of unit length: its volume pi r^2, its mass density particles.density)"
        )
    if model.run.integrator != "verlet":
        raise InputError(
            f"gas.enabled = true needs run.integrator = 'verlet', not "
            f"{model.run.integrator!r} (the gas force is evaluated at the integrated positions)"
        )
    g = model.geometry
    widths = np.asarray(g.width_at(np.linspace(0.0, g.length, 9)), dtype=float)
    if np.ptp(widths) > 1e-9 * widths.max():
        raise InputError(
            f"gas.enabled = true needs a constant cross-section (geometry.kind = 'tube' with "
            f"geometry.half_angle_deg = 0): the 1-D column's volume flux is uniform per unit "
            f"area, which a narrowing {g.kind!r} breaks (widths {widths.min():.3g} to "
            f"{widths.max():.3g} cm)"
        )
    height = gas.cell_height or model.run.bin_height
    if height > model.geometry.length:
        raise InputError(
            f"gas.cell_height={height} is larger than geometry.length={model.geometry.length}"
        )
