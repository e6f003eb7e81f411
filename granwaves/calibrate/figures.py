"""Pictures of a calibration: chi2 maps over two parameters, profiles over one, and the
measured observables against the targets at the best point."""

from __future__ import annotations

import itertools
import math
import re
from pathlib import Path
from typing import Any

import numpy as np


def _axis_values(vals: list[Any]) -> tuple[list[Any], bool]:
    uniq = sorted(set(vals), key=lambda v: (str(type(v)), v))
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in uniq)
    return uniq, numeric


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9.]+", "_", name)


def chi2_maps(rows: list[dict], summary: dict, out: Path) -> list[Path]:
    """``chi2_map_<a>__<b>.png`` for each pair of free parameters (minimum over the
    others), ``chi2_profile_<a>.png`` for each free parameter; best point and region."""
    # lazy: matplotlib +105 ms at import (bench_imports.py)
    import matplotlib

    matplotlib.use("Agg")
    # lazy: matplotlib.pyplot +434 ms at import (bench_imports.py)
    import matplotlib.pyplot as plt

    free = summary["free_parameters"]
    region = summary["region"]
    chi2 = np.array([r["chi2"] for r in rows], dtype=float)
    drawn: list[Path] = []
    cut = region["chi2_min"] + region["delta"] if region.get("chi2_min") is not None else None
    for a, b in itertools.combinations(free, 2):
        ua, na = _axis_values([r[a] for r in rows])
        ub, nb = _axis_values([r[b] for r in rows])
        grid = np.full((len(ub), len(ua)), np.nan)
        for r, c in zip(rows, chi2, strict=True):
            if not math.isfinite(c):
                continue
            i, j = ub.index(r[b]), ua.index(r[a])
            grid[i, j] = c if math.isnan(grid[i, j]) else min(grid[i, j], c)
        fig, ax = plt.subplots(figsize=(5.5, 4.5))
        im = ax.imshow(
            np.log10(grid - np.nanmin(grid) + 1.0) if np.isfinite(grid).any() else grid,
            origin="lower",
            aspect="auto",
            cmap="viridis_r",
        )
        fig.colorbar(im, ax=ax, label="log10(chi2 - chi2_min + 1)")
        for i, j in itertools.product(range(len(ub)), range(len(ua))):
            if np.isfinite(grid[i, j]):
                inside = cut is not None and grid[i, j] <= cut
                ax.text(
                    j,
                    i,
                    f"{grid[i, j]:.3g}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="black",
                    fontweight="bold" if inside else "normal",
                )
        best = summary.get("best")
        if best:
            ax.plot(ua.index(best[a]), ub.index(best[b]), "r*", ms=16, mfc="none")
        ax.set_xticks(range(len(ua)), [f"{v:g}" if na else str(v) for v in ua])
        ax.set_yticks(range(len(ub)), [f"{v:g}" if nb else str(v) for v in ub])
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        ax.set_title(
            f"total chi2 (min over other parameters); bold: best region "
            f"(delta {region['delta']:.2f})",
            fontsize=8,
        )
        fig.tight_layout()
        path = out / f"chi2_map_{_safe(a)}__{_safe(b)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        drawn.append(path)
    for a in free:
        iv = summary["intervals"][a]
        if iv.get("categorical") or "profile" not in iv:
            continue
        fig, ax = plt.subplots(figsize=(5, 3.5))
        xs, ys = iv["profile"]["values"], iv["profile"]["chi2"]
        ax.plot(xs, ys, "o-")
        ax.axhline(iv["cut"], color="grey", ls="--", label="profile min + delta(1)")
        ax.axvspan(iv["low"], iv["high"], color="C1", alpha=0.2, label="interval")
        ax.axvline(iv["best"], color="C3", label=f"best {iv['best']:.3g}")
        if iv.get("log_axis"):
            ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=10)
        ax.set_xlabel(a)
        ax.set_ylabel("chi2 (min over other parameters)")
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = out / f"chi2_profile_{_safe(a)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        drawn.append(path)
    return drawn


def measured_vs_target(summary: dict, out: Path) -> Path | None:
    """``best_vs_targets.png``: each target's value +- error beside the measured value +-
    its between-run error at the best point (missing observables marked)."""
    rows = summary.get("targets_at_best") or []
    if not rows:
        return None
    # lazy: matplotlib +105 ms at import (bench_imports.py)
    import matplotlib

    matplotlib.use("Agg")
    # lazy: matplotlib.pyplot +434 ms at import (bench_imports.py)
    import matplotlib.pyplot as plt

    fig, (ax, axp) = plt.subplots(
        1,
        2,
        figsize=(10, 0.35 * len(rows) + 1.8),
        sharey=True,
        gridspec_kw={"width_ratios": [3, 2]},
    )
    y = np.arange(len(rows))[::-1]
    for yi, r in zip(y, rows, strict=True):
        ax.errorbar(r["target"], yi + 0.12, xerr=r["target_err"], fmt="ks", ms=4, capsize=3)
        if r["measured"] is not None:
            ax.errorbar(
                r["measured"],
                yi - 0.12,
                xerr=r["measured_err"] or 0.0,
                fmt="o",
                color="C3",
                ms=4,
                capsize=3,
            )
            err = math.hypot(r["target_err"], r["measured_err"] or 0.0)
            axp.barh(yi, (r["measured"] - r["target"]) / err, color="C0")
        else:
            ax.text(r["target"], yi - 0.3, "not found", fontsize=7, color="C3")
            axp.barh(yi, 0, color="C0")
    ax.set_yticks(y, [r["name"] for r in rows], fontsize=7)
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlabel("value (cm/s, 1/s, or a fraction): black target, red measured")
    axp.axvline(0, color="k", lw=0.8)
    for s in (-1, 1):
        axp.axvline(s, color="grey", ls=":")
    axp.set_xlabel("pull (measured - target) / sigma")
    best = summary.get("best") or {}
    fig.suptitle("best point: " + ", ".join(f"{k} = {v}" for k, v in best.items()), fontsize=8)
    fig.tight_layout()
    path = out / "best_vs_targets.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
