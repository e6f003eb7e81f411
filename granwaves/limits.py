"""Bounds the engines impose on a scenario, checked before anything runs (exit 2 naming
the key) rather than met as a traceback, a LAMMPS error or a 100 GiB allocation.

* ``particles.seed``: the seed of numpy's generator (``np.random.default_rng``: radii,
  positions, velocities); it must be a non-negative integer, and is kept below 2^63
  (a TOML integer) — LAMMPS itself receives no seed from granwaves.
* ``run.steps``: LAMMPS's ``run N`` takes N up to 2^31 - 1 (``MAXSMALLINT``; larger is
  "Invalid run command N value"), and ``lmp -in deck.lmp`` runs the deck in one ``run``.
* the fields: ``geometry.length / run.bin_height`` bins (at most :data:`MAX_BINS`) and
  ``run.steps / run.sample_every + 1`` samples; each array of the fields holds samples
  x bins numbers, at most :data:`MAX_FIELD_CELLS` (8 bytes each: 2 GB an array).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from granwaves.errors import InputError

if TYPE_CHECKING:
    from granwaves.model import ScenarioModel

#: numpy's seeds are non-negative; TOML integers are 64-bit
SEED_MAX = 2**63 - 1
#: LAMMPS ``run N``: N <= MAXSMALLINT
STEPS_MAX = 2**31 - 1
#: bins along the flow axis (the paper's tube has 15; 1e5 is a 0.15 um bin there)
MAX_BINS = 100_000
#: samples x bins of one field array
MAX_FIELD_CELLS = 250_000_000


def n_bins(model: ScenarioModel) -> int:
    return max(1, math.ceil(model.geometry.length / model.run.bin_height - 1e-9))


def check_spec_bounds(model: ScenarioModel) -> None:
    """InputError naming the key when a value is outside what the engines can do."""
    seed = model.particles.seed
    if not 0 <= seed <= SEED_MAX:
        raise InputError(
            f"particles.seed must be an integer in [0, 2^63 - 1] (numpy's generator takes "
            f"non-negative seeds), got {seed}"
        )
    run, length = model.run, model.geometry.length
    steps = run.steps
    if steps > STEPS_MAX:
        raise InputError(
            f"run.steps={steps} is more than LAMMPS's run command takes (at most "
            f"2^31 - 1 = {STEPS_MAX}); run fewer steps or a larger run.dt"
        )
    bins = length / run.bin_height
    if bins > MAX_BINS:
        raise InputError(
            f"run.bin_height={run.bin_height:g} gives {bins:.3g} bins over "
            f"geometry.length={length:g}; at most {MAX_BINS} bins"
        )
    samples = run.samples
    if samples * n_bins(model) > MAX_FIELD_CELLS:
        raise InputError(
            f"the fields would hold {samples} samples x {n_bins(model)} bins = "
            f"{samples * n_bins(model):.3g} numbers an array (at most {MAX_FIELD_CELLS:.3g}, "
            "2 GB); raise run.sample_every or run.bin_height, or lower run.steps"
        )
