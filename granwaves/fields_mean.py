"""The one scalar of a run's flow that its manifest records: the mean vertical velocity.

Written at a run's end (runner, bundle collection) and read back by the sweep's table
(:func:`granwaves.sweep.results.mean_vy`), so that table needs no ``fields.npz``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from granwaves.fields import Fields


def fields_mean_vy(f: Fields) -> float | None:
    """Count-weighted mean vertical velocity over the second half of the samples (cm/s);
    None when those samples hold no particle."""
    half = f.count[len(f.count) // 2 :]
    vy = np.nan_to_num(f.vy[len(f.vy) // 2 :])
    total = half.sum()
    return float((vy * half).sum() / total) if total else None
