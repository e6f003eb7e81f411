"""The observables of one scenario point, from the runs (seeds) that share it.

:func:`evaluate_point` is the one place that turns run directories into calibration
observables; it reads what ``granwaves analyze`` wrote (``analysis.json``, the same
analysis as the ``analyze`` command and the sweep) and combines the runs:

* **wave branches**: in each run, the strongest resolved (not aliased) wave of each
  direction; a branch is the set of runs that show a wave in that direction, reported
  with the mean speed over those runs and the standard error *between* runs (the
  scatter between seeds is the error that counts), scaled by a Student-t factor
  (:func:`t_scale`) so that it covers 68 % with few seeds. With one run, the run's own block
  error stands in and the branch says ``"between_runs": False``.
* **mean flow velocity**: each run's count-weighted mean vy (transient skipped), mean
  and between-run standard error.
* **regime fractions**: the fraction of the runs in each regime of
  :func:`granwaves.analysis.regimes.flow_regime`, with a binomial error.
* **growth rates**: the density-contrast growth rate of each branch (and of each run's
  dominant wave), mean and between-run error.

Failed and invalid runs are counted together (``n_failed``) and excluded.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from granwaves.calibrate.targets import REGIMES, Target
from granwaves.rundir import read_json_object, read_manifest

#: the probability content of +- 1 sigma of a Gaussian
ONE_SIGMA = 0.682689492


def t_scale(n: int) -> float:
    """Student-t factor that makes std/sqrt(n) from n runs a 68 % interval (1.32 for
    n = 3, 1.20 for 4, 1.09 for 8; 1 for many runs): a standard error estimated from a
    few seeds is itself uncertain, and used as a Gaussian sigma it under-covers."""
    # lazy: scipy +863 ms at import (bench_imports.py)
    from scipy import stats

    return float(stats.t.ppf(0.5 + ONE_SIGMA / 2, n - 1) / stats.norm.ppf(0.5 + ONE_SIGMA / 2))


def mean_and_error(values: list[float], errors: list[float] | None = None) -> dict[str, Any]:
    """Mean over runs with its between-run error: std / sqrt(n) (ddof = 1, ``sem``)
    times :func:`t_scale` (``error``).

    With one run the run's own error (``errors[0]``) stands in, flagged
    ``between_runs = False``; with none the error is None.
    """
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if x.size == 0:
        return {"value": None, "error": None, "n_runs": 0, "between_runs": False}
    if x.size == 1:
        own = errors[0] if errors else None
        ok = own is not None and math.isfinite(own)
        return {
            "value": float(x[0]),
            "error": float(own) if ok else None,
            "n_runs": 1,
            "between_runs": False,
        }
    sem = float(x.std(ddof=1) / math.sqrt(x.size))
    return {
        "value": float(x.mean()),
        "error": sem * t_scale(x.size),
        "sem": sem,
        "n_runs": int(x.size),
        "between_runs": True,
    }


def _run_waves(run: dict) -> dict[str, dict[str, Any]]:
    """direction -> the strongest resolved wave of one run (waves are listed strongest first)."""
    waves = ((run.get("waves") or {}).get("waves")) or []
    chars = {c.get("speed"): c for c in run.get("character") or []}
    out: dict[str, dict[str, Any]] = {}
    for w in waves:
        d, s = w.get("direction"), w.get("speed")
        if s is None or w.get("aliased") or d not in ("up", "down") or d in out:
            continue
        c = chars.get(s, {})
        out[d] = {
            "speed": float(s),
            "stderr": w.get("stderr"),
            "verdict": c.get("verdict"),
            "growth_rate": c.get("growth_rate"),
            "growth_rate_err": c.get("growth_rate_stderr"),
        }
    return out


def branches(runs: list[dict]) -> list[dict[str, Any]]:
    """Wave branches across runs: one per direction seen, mean and between-run error."""
    per_run = [_run_waves(r) for r in runs]
    out = []
    for d in ("up", "down"):
        members = [w[d] for w in per_run if d in w]
        if not members:
            continue
        speed = mean_and_error([m["speed"] for m in members], [m["stderr"] for m in members])
        growth = mean_and_error(
            [m["growth_rate"] for m in members], [m["growth_rate_err"] for m in members]
        )
        verdicts = Counter(m["verdict"] for m in members if m["verdict"])
        out.append(
            {
                "direction": d,
                "speed": speed["value"],
                "speed_err": speed["error"],
                "n_runs": speed["n_runs"],
                "between_runs": speed["between_runs"],
                "verdict": verdicts.most_common(1)[0][0] if verdicts else None,
                "growth_rate": growth["value"],
                "growth_rate_err": growth["error"],
            }
        )
    return out


def regime_fractions(runs: list[dict]) -> dict[str, dict[str, Any]]:
    """Fraction of the runs in each regime; error sqrt(p(1-p)/n) at p = (k+1/2)/(n+1).

    The shifted p (Jeffreys-like) keeps the error of an all-or-nothing outcome from
    vanishing: 0 of 4 runs is a fraction 0 +- 0.16, not 0 +- 0.
    """
    labels = [((r.get("regime") or {}).get("regime") or "") for r in runs]
    n = len(labels)
    out = {}
    for name, prefix in REGIMES.items():
        k = sum(1 for lab in labels if lab.startswith(prefix))
        p_shift = (k + 0.5) / (n + 1)
        out[name] = {
            "value": k / n if n else None,
            "error": math.sqrt(p_shift * (1 - p_shift) / n) if n else None,
            "n_runs": n,
            "between_runs": n > 1,
        }
    return out


def evaluate_point(run_dirs: list[str | Path]) -> dict[str, Any]:
    """Run directories of one scenario point (its seeds) -> its observables.

    This is the calibration's only link to the analysis: the per-point analysis of
    :func:`granwaves.analysis.pipeline.analyze_point` (wave branches across runs,
    between-run errors, validity, regimes), the same as ``granwaves analyze DIR...``.
    """
    # lazy: granwaves.analysis.pipeline +90 ms at import (bench_imports.py)
    from granwaves.analysis.pipeline import analyze_point

    started = [Path(d) for d in run_dirs if _started(d)]
    if not started:
        return _nothing(len(run_dirs))
    obs = from_point_analysis(analyze_point(started), len(started))
    obs["n_pending"] = len(run_dirs) - len(started)
    return obs


def _nothing(n_pending: int) -> dict[str, Any]:
    """The observables of a point none of whose runs has finished."""
    empty = {"value": None, "error": None, "n_runs": 0, "between_runs": False}
    return {
        "n_runs": 0,
        "n_failed": 0,
        "n_pending": n_pending,
        "failed": [],
        "branches": [],
        "mean_vy": empty,
        "growth_rate": empty,
        "regime_fractions": {k: dict(empty) for k in REGIMES},
    }


def _started(d: str | Path) -> bool:
    return ((read_manifest(d) or {}).get("status")) in ("ok", "failed")


def _run_mean(m: Any) -> dict[str, Any]:
    """A pipeline RunMean -> this module's mean/error dict (error t-scaled)."""
    n = m.n_runs if m is not None else 0
    if m is None or m.mean is None:
        return {"value": None, "error": None, "n_runs": 0, "between_runs": False}
    err = m.err * t_scale(n) if (m.err is not None and m.between_runs and n > 1) else m.err
    return {"value": m.mean, "error": err, "n_runs": n, "between_runs": bool(m.between_runs)}


def from_point_analysis(analysis: Any, n_dirs: int) -> dict[str, Any]:
    """Observables from :func:`granwaves.analysis.pipeline.analyze_point`'s result.

    Invalid runs (speeds that make the contact model meaningless) and failed runs are
    excluded from every observable, regime fractions included, and counted.
    """
    valid = analysis.valid_runs
    out_branches = []
    for b in analysis.branches:
        if b.weak_only:
            continue
        sp, gr = _run_mean(b.speed), _run_mean(b.growth)
        out_branches.append(
            {
                "direction": b.direction,
                "speed": sp["value"],
                "speed_err": sp["error"],
                "n_runs": sp["n_runs"],
                "between_runs": sp["between_runs"],
                "verdict": b.verdict,
                "growth_rate": gr["value"],
                "growth_rate_err": gr["error"],
            }
        )
    runs_like = [{"regime": r.regime} for r in valid]
    return {
        "n_runs": len(valid),
        "n_failed": n_dirs - len(valid),
        "failed": [],
        "branches": out_branches,
        "mean_vy": _run_mean(analysis.mean_flow),
        "growth_rate": _run_mean(analysis.growth_rates()),
        "regime_fractions": regime_fractions(runs_like),
    }


def evaluate_point_from_files(run_dirs: list[str | Path]) -> dict[str, Any]:
    """Observables from each run's written ``analysis.json`` alone (one dominant wave per
    run and direction, pooled here): a cheap evaluator for the chi2 machinery's tests on
    synthetic files. Calibrations use :func:`evaluate_point`, whose branches are the
    analysis' own."""
    runs, failed = [], []
    for d in run_dirs:
        d = Path(d)
        manifest = read_manifest(d) or {}
        analysis = read_json_object(d / "analysis.json")[0]
        if manifest.get("status") != "ok" or not analysis or len(analysis.get("runs", [])) != 1:
            failed.append({"run": d.name, "status": manifest.get("status", "pending")})
            continue
        runs.append(analysis["runs"][0])
    mean_vy = mean_and_error([r.get("mean_vy") for r in runs])
    growth = mean_and_error(
        [r.get("contrast_growth_rate") for r in runs],
        [r.get("contrast_growth_rate_err") for r in runs],
    )
    return {
        "n_runs": len(runs),
        "n_failed": sum(1 for f in failed if f["status"] != "pending"),
        "n_pending": sum(1 for f in failed if f["status"] == "pending"),
        "failed": failed,
        "branches": branches(runs),
        "mean_vy": mean_vy,
        "growth_rate": growth,
        "regime_fractions": regime_fractions(runs),
    }


def choose_branch(target: Target, found: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The branch a wave target refers to: its direction (and verdict, when it names one);
    among several, the one seen in most runs (``branch = "most_runs"``, ties to the
    nearer speed) or the nearest in speed (``branch = "nearest"``)."""
    cands = [b for b in found if b["direction"] == target.direction and b["speed"] is not None]
    if target.verdict:
        cands = [b for b in cands if b.get("verdict") == target.verdict]
    if not cands:
        return None

    def distance(b: dict) -> float:
        return abs(b["speed"] - target.value)

    if target.branch == "nearest":
        return min(cands, key=distance)
    return min(cands, key=lambda b: (-b["n_runs"], distance(b)))


def observe(target: Target, obs: dict[str, Any]) -> dict[str, Any]:
    """The target's observable at one point: ``value``, ``error`` (None: unknown),
    ``n_runs`` and ``status`` ("ok", or why it is missing)."""
    if obs["n_runs"] == 0:
        return {
            "value": None,
            "error": None,
            "n_runs": 0,
            "status": "no valid run",
        }  # failed/invalid
    if target.observable == "mean_vy":
        m = obs["mean_vy"]
    elif target.observable == "regime_fraction":
        m = obs["regime_fractions"][target.regime]
    elif target.observable == "growth_rate" and target.direction is None:
        m = obs["growth_rate"]
    else:
        b = choose_branch(target, obs["branches"])
        if b is None:
            what = f"{target.direction} branch" + (
                f" with verdict {target.verdict}" if target.verdict else ""
            )
            return {"value": None, "error": None, "n_runs": 0, "status": f"no {what}"}
        if target.observable == "wave_speed":
            m = {"value": b["speed"], "error": b["speed_err"], "n_runs": b["n_runs"]}
        else:
            m = {"value": b["growth_rate"], "error": b["growth_rate_err"], "n_runs": b["n_runs"]}
        m["verdict"] = b.get("verdict")
    if m["value"] is None:
        return {"value": None, "error": None, "n_runs": 0, "status": "not measured"}
    return {
        "value": m["value"],
        "error": m["error"],
        "n_runs": m["n_runs"],
        "status": "ok",
        **({"verdict": m["verdict"]} if "verdict" in m else {}),
    }
