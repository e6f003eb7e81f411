"""One row per physical wave: the methods' waves merged into patterns, then across runs.

Why: the Fourier method clusters spectral peaks by *phase* velocity -omega/k, so one
pattern whose phase velocity differs between wavenumbers (dispersion, or a pattern that
changes shape as it moves) appears as several branches (:mod:`.branches`). Here:

1. **Dispersion** (:func:`dispersion`, periodic runs). The spectral peaks of every mode
   k_m = 2 pi m / L (the Fourier method's peaks, same threshold) are grouped into
   patterns, lines in the (k, omega) plane: a line through the origin (a rigid pattern:
   every harmonic at one phase velocity) or a line omega = omega_0 - c_g k through
   three or more modes (a dispersive pattern, group velocity c_g = -d omega / dk), at
   most one peak per mode, within two frequency bins. Strongest peaks first; a peak that
   fits no line is a pattern of its own (one mode).
2. **Per run** (:func:`_spectral_waves`). Each pattern that holds significant Fourier
   waves (a Fourier wave belongs to the pattern holding most of its peaks) is a wave;
   its Fourier branches (phase velocities at several k) merge into it.
3. **Per point** (:func:`build_waves`). The spectral waves are grouped across runs like
   the branches (:func:`.branches.group_waves`), the tracking populations
   (:mod:`.tracking`) likewise; a group of tracks joins the spectral wave whose phase
   or group velocity it matches (within max(8 cm/s, 30 %, 3 errors)) or is a wave of
   its own, the cross-correlation waves join the nearest wave. The wave's speed is the
   tracking speed where tracks exist (the paper's method: "the slopes of high density
   regions"), else the Fourier phase speed. In a periodic run the tracks are those of
   each direction's component (:mod:`.components`): where an up- and a down-going
   pattern cross, a region of the summed density is pulled by both and its speed falls
   between them (on synthetic pairs of patterns the summed tracking lies within 2
   errors of the truth in 37 % of 30 cases, each component's in 100 % and 93 %,
   tests/test_analysis_components.py).
4. **Waves and spectral patterns** (:func:`split_tracked`). A wave is what the paper
   measured: a pattern whose regions can be tracked. A spectral pattern without
   tracks in at least half of its runs is reported apart (``spectral_patterns``): a
   line in the (k, omega) plane, but no region moving at its speed.

Each physical wave reports its mean speed with the error between runs, every method's
mean beside it (``methods``), where two methods differ by more than three combined
errors the row says so, and the kinetic verdict of its tracked fronts against the
equilibrium J(n) (:mod:`.equilibrium`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from granwaves.analysis.equilibrium import Equilibrium, judge_front, judge_population
from granwaves.analysis.fieldsio import Fields
from granwaves.analysis.kinetic import UNDETERMINED
from granwaves.analysis.wave_methods import methods as wave_methods
from granwaves.stats import RunMean, mean_over_runs

#: two methods "disagree" beyond this many combined errors
DISAGREE_SIGMA = 3.0
#: a peak joins a pattern's line only if its SNR is at least this fraction of the
#: pattern's strongest peak's
MEMBER_SNR = 0.05
#: the line search runs over this many of the strongest peaks (it is cubic in their
#: number, and a stick-slip column's spectrum holds thousands of comparable peaks); the
#: weaker ones are patterns of one mode each
MAX_LINE_PEAKS = 80


@dataclass
class Pattern:
    """A line of spectral peaks in (k, omega): one pattern's dispersion."""

    k: list[float]  # rad/cm
    omega: list[float]  # rad/s
    snr: list[float]
    group_speed: float | None  # -d omega / dk (None: one mode, or rigid)
    rigid: bool

    @property
    def phase_speeds(self) -> list[float]:
        return [-w / k for k, w in zip(self.k, self.omega, strict=True)]

    @property
    def phase_speed(self) -> float:
        """Phase velocity at the pattern's strongest mode."""
        return self.phase_speeds[int(np.argmax(self.snr))]

    def speeds(self) -> list[float]:
        return self.phase_speeds + ([self.group_speed] if self.group_speed is not None else [])

    def to_json(self) -> dict:
        return {
            "k": self.k,
            "omega": self.omega,
            "snr": self.snr,
            "phase_speeds": self.phase_speeds,
            "phase_speed": self.phase_speed,
            "group_speed": self.group_speed,
            "rigid": self.rigid,
        }


def _peaks(fields: Fields, snr: float) -> tuple[list[tuple[int, float, float, float]], float]:
    # lazy: .spectral +11 ms, .wavecore +5.2 ms at import (bench_imports.py)
    from granwaves.analysis.spectral import _spectral_peaks, spectrum
    from granwaves.analysis.wavecore import density_fluctuations

    x, _ = density_fluctuations(fields)
    spec = spectrum(x, fields.dt, fields.dy, True, 4)
    peaks = [
        (m, float(spec.k[m]), om, p / spec.floor[m])
        for m in range(spec.k.size)
        for om, p in _spectral_peaks(spec, m, snr)
    ]
    return peaks, spec.d_omega


def dispersion(fields: Fields, snr: float = 12.0) -> list[Pattern]:
    """The patterns of a periodic run's spectral peaks (module docstring), strongest
    first; [] for an open run."""
    if not fields.periodic or fields.nt < 8 or fields.nb < 4:
        return []
    peaks, d_omega = _peaks(fields, snr)
    tol = 2.0 * d_omega
    ranked = sorted(peaks, key=lambda p: -p[3])
    free, rest = ranked[:MAX_LINE_PEAKS], ranked[MAX_LINE_PEAKS:]
    out: list[Pattern] = []
    while free:
        seed = free[0]
        lines = [(0.0, -seed[2] / seed[1], True)]  # (omega_0, c, rigid): omega = w0 - c k
        for q in free[1:]:
            if q[0] != seed[0]:
                c = -(q[2] - seed[2]) / (q[1] - seed[1])
                lines.append((seed[2] + c * seed[1], c, False))
        best, best_score = [seed], -1.0
        best_line = lines[0]
        for w0, c, rigid in lines:
            members = {}
            for p in free:
                if p[3] < MEMBER_SNR * seed[3]:
                    continue  # a noise peak does not join a strong pattern's line
                if abs(p[2] - (w0 - c * p[1])) <= tol and (
                    p[0] not in members or p[3] > members[p[0]][3]
                ):
                    members[p[0]] = p
            if seed[0] not in members or members[seed[0]] is not seed:
                continue
            if not rigid and len(members) < 3:
                continue
            score = sum(p[3] for p in members.values())
            if score > best_score:
                best, best_score, best_line = list(members.values()), score, (w0, c, rigid)
        best.sort(key=lambda p: p[1])
        rigid = best_line[2]
        group = None
        if len(best) >= 3 and not rigid:
            k = np.array([p[1] for p in best])
            w = np.array([p[2] for p in best])
            group = float(-np.polyfit(k, w, 1)[0])
        elif rigid and len(best) >= 2:
            group = -best[0][2] / best[0][1]  # a rigid pattern: group = phase velocity
        out.append(
            Pattern([p[1] for p in best], [p[2] for p in best], [p[3] for p in best], group, rigid)
        )
        used = {id(p) for p in best}
        free = [p for p in free if id(p) not in used]
    out += [Pattern([p[1]], [p[2]], [p[3]], None, False) for p in rest]
    return out


@dataclass
class RunWave:
    """One physical wave in one run: each method's speed and error."""

    speeds: dict[str, tuple[float, float | None]]  # method -> (speed, error)
    strength: float
    pattern: Pattern | None = None
    population: object | None = None  # tracking.Population
    merged_branches: list[float] = field(default_factory=list)  # Fourier phase speeds merged
    front: object | None = None  # equilibrium.FrontTest
    power_share: float | None = None  # of the component it was tracked in (.components)

    @property
    def speed(self) -> float:
        m = "tracking" if "tracking" in self.speeds else "fourier"
        m = m if m in self.speeds else next(iter(self.speeds))
        return self.speeds[m][0]

    @property
    def speed_err(self) -> float | None:
        m = "tracking" if "tracking" in self.speeds else "fourier"
        m = m if m in self.speeds else next(iter(self.speeds))
        return self.speeds[m][1]


def _finite(v) -> bool:
    return v is not None and math.isfinite(v)


def _owner(speed: float, patterns: list[Pattern]) -> Pattern | None:
    """The pattern holding most (by SNR) of the spectral peaks whose phase velocity is
    that of a Fourier wave (the peaks the Fourier method clustered into it)."""
    tol = max(3.0, 0.1 * abs(speed))
    best, best_score = None, 0.0
    for p in patterns:
        score = sum(q for c, q in zip(p.phase_speeds, p.snr, strict=True) if abs(c - speed) <= tol)
        if score > best_score:
            best, best_score = p, score
    return best


def _spectral_waves(run) -> list[RunWave]:
    """A run's waves from its omega(k) patterns: each pattern that holds significant
    Fourier waves is one wave, its Fourier branches merged (module docstring)."""
    res = run.waves
    out: list[RunWave] = []
    fourier = [w for w in (res.fourier if res else []) if _finite(w.speed)]
    owner = {id(w): _owner(w.full_record_speed, run.dispersion) for w in fourier}
    for pat in run.dispersion:
        ws = [w for w in fourier if owner[id(w)] is pat]
        if not ws:
            continue
        lead = max(ws, key=lambda w: w.strength)
        speeds = {"fourier": (float(lead.speed), lead.stderr)}
        if pat.group_speed is not None and not pat.rigid:
            speeds["fourier_group"] = (pat.group_speed, None)
        rw = RunWave(speeds, float(sum(w.strength for w in ws)), pat)
        rw.merged_branches = sorted(float(w.speed) for w in ws)
        out.append(rw)
    for w in fourier:  # a significant Fourier wave none of whose peaks is in a pattern
        if owner[id(w)] is None:
            out.append(RunWave({"fourier": (float(w.speed), w.stderr)}, float(w.strength)))
            out[-1].merged_branches = [float(w.speed)]
    return out


def tracked_in_half(methods: dict[str, RunMean], n_runs: int) -> bool:
    """A pattern is a wave when its regions were tracked in at least half of its runs
    (module docstring, step 4): the one rule for its evidence, speed and listing."""
    return "tracking" in methods and 2 * methods["tracking"].n_runs >= n_runs


@dataclass
class PhysicalWave:
    """One physical wave followed through the runs of a point."""

    direction: str
    speed: RunMean
    runs: list[str]
    n_runs_total: int
    methods: dict[str, RunMean]
    merged_branches: list[float]
    verdict: str
    reasons: list[str]
    disagreements: list[str]
    front: dict | None
    run_verdicts: list[str]
    modes: int = 0  # median number of modes of its omega(k) line over its runs
    # mean share of the density's fluctuation variance in the component its regions were
    # tracked in (periodic runs, :mod:`.components`); None: tracked in the density
    power_share: float | None = None

    @property
    def n_runs(self) -> int:
        return len(self.runs)

    @property
    def evidence(self) -> str:
        """What shows it is a wave of its own: its tracks, or its own omega(k) line."""
        if tracked_in_half(self.methods, self.n_runs):
            return "tracks"
        if self.modes >= 2:
            return f"omega(k) line of {self.modes} modes"
        return "one spectral peak"

    @property
    def speed_method(self) -> str:
        """The method the speed is from: tracking where tracks make it a wave."""
        if self.evidence == "tracks":
            return "tracking"
        return "fourier" if "fourier" in self.methods else next(iter(self.methods))

    def method(self, name: str) -> RunMean | None:
        return self.methods.get(name)

    def to_json(self) -> dict:
        return {
            "direction": self.direction,
            "speed": self.speed.mean,
            "speed_err": self.speed.err,
            "speed_method": self.speed_method,
            "n_runs": self.n_runs,
            "n_runs_total": self.n_runs_total,
            "runs": self.runs,
            "run_speeds": list(self.speed.values),
            "verdict": self.verdict,
            "reasons": self.reasons,
            "run_verdicts": self.run_verdicts,
            "methods": {k: v.mean for k, v in self.methods.items()},
            "method_errs": {k: v.err for k, v in self.methods.items()},
            "method_runs": {k: v.n_runs for k, v in self.methods.items()},
            "methods_agree": not self.disagreements,
            "disagreements": self.disagreements,
            "merged_branches": self.merged_branches,
            "front": self.front,
            "evidence": self.evidence,
            "power_share": self.power_share,
        }


def _disagreements(methods: dict[str, RunMean]) -> list[str]:
    out = []
    names = [m.name for m in wave_methods() if m.has_error and m.name in methods]
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            ma, mb = methods[a], methods[b]
            if ma.mean is None or mb.mean is None or not (ma.err and mb.err):
                continue  # a method without an error bar cannot be said to disagree
            ea, eb = ma.err, mb.err
            e = math.hypot(ea, eb)
            if abs(ma.mean - mb.mean) > DISAGREE_SIGMA * max(e, 1e-9):
                note = (
                    f"{a} {ma.mean:.3g} +- {ea:.2g} and {b} {mb.mean:.3g} +- {eb:.2g} cm/s "
                    f"differ by {abs(ma.mean - mb.mean) / max(e, 1e-9):.1f} errors"
                )
                g = methods.get("fourier_group")
                if a == "tracking" and b == "fourier" and g is not None and g.mean is not None:
                    if abs(ma.mean - g.mean) < abs(ma.mean - mb.mean):
                        note += f"; tracking is nearer the group velocity {g.mean:.3g}"
                out.append(note)
    return out


def _tracked_populations(run) -> list[tuple[object, float | None]]:
    """A run's tracked populations with the power share of the component they were
    tracked in: each direction's component in a periodic run (:mod:`.components`; a
    population against its component's direction is noise of the filter and dropped),
    else the density itself (share None)."""
    # lazy: .components +14 ms, .tracking +6.7 ms at import (bench_imports.py)
    from granwaves.analysis.components import DIRECTIONS
    from granwaves.analysis.tracking import populations

    if run.components:
        return [
            (pop, c.power_share)
            for d, c in run.components.items()
            for pop in populations(c.tracking)
            if pop.speed * DIRECTIONS[d] > 0
        ]
    return [(pop, None) for pop in populations(run.tracking)] if run.tracking else []


def _per_run_parts(run, eq: Equilibrium | None):
    """A run's spectral waves (one per omega(k) pattern), tracked populations and the
    waves of each joining method (xcorr, ...: .wave_methods), each as RunWave objects
    (a tracked one carries its kinetic front test)."""
    res = run.waves
    spectral = [rw for rw in _spectral_waves(run) if rw.speeds]
    flow = (run.mean_flow.mean, run.mean_flow.err)
    tracked = []
    for pop, share in _tracked_populations(run):
        rw = RunWave({"tracking": (pop.speed, pop.speed_err)}, pop.weight_fraction, None, pop)
        rw.front = judge_population(pop, flow, eq)
        rw.power_share = share
        tracked.append(rw)
    joined = {
        m.name: [
            RunWave({m.name: (float(w.speed), w.stderr)}, float(w.strength))
            for w in (res.measured.get(m.name, []) if res else [])
            if _finite(w.speed)
        ]
        for m in wave_methods()
        if m.per_run and m.joins
    }
    return spectral, tracked, joined


def _group_speed(group: list) -> float:
    return float(np.mean([rw.speed for _, rw in group]))


def _near(c: float, cands: list[float], err: float) -> float | None:
    best = None
    for v in cands:
        tol = max(8.0, 0.3 * max(abs(v), abs(c)), 3.0 * err)
        if abs(v - c) <= tol and (best is None or abs(v - c) < best):
            best = abs(v - c)
    return best


def _attach(groups: list[list], extra: list[list]) -> list[list]:
    """Attach each group of ``extra`` (tracked or xcorr waves grouped across runs) to the
    nearest group whose speeds it matches, or keep it as a group of its own."""
    out = [list(g) for g in groups]
    taken: set[int] = set()
    for g in sorted(extra, key=lambda g: -len(g)):
        c = _group_speed(g)
        errs = [rw.speed_err or 0.0 for _, rw in g]
        err = float(np.std([rw.speed for _, rw in g]) / max(1, len(g)) ** 0.5) + min(errs)
        best, best_d = None, None
        for j, h in enumerate(out):
            if j in taken:
                continue
            cands = [v for _, rw in h for v, _ in rw.speeds.values()]
            cands += [
                rw.pattern.group_speed
                for _, rw in h
                if rw.pattern is not None and rw.pattern.group_speed is not None
            ]
            d = _near(c, cands, err)
            if d is not None and (best_d is None or d < best_d):
                best, best_d = j, d
        if best is None:
            out.append(list(g))
            taken.add(len(out) - 1)
        else:
            out[best] += g
            taken.add(best)
    return out


def build_waves(runs: list, eq: Equilibrium | None) -> list[PhysicalWave]:
    """Physical waves of the valid runs (RunAnalysis) of a point, most runs first.

    The runs' spectral waves are grouped across runs by their Fourier speed, the
    tracked populations likewise by theirs; each group of tracks joins the spectral
    wave whose phase or group velocity it matches (or stands alone: a tracked wave of
    its own), and the cross-correlation waves (and any joining method's) join the
    nearest wave."""
    # lazy: granwaves.analysis.branches +2.8 ms at import (bench_imports.py)
    from granwaves.analysis.branches import group_waves

    valid = [r for r in runs if r.valid]
    parts = [_per_run_parts(r, eq) for r in valid]
    spectral = group_waves([(i, rw) for i, p in enumerate(parts) for rw in p[0]])
    tracked = group_waves([(i, rw) for i, p in enumerate(parts) for rw in p[1]])
    combined = _attach(spectral, tracked)
    n_primary = len(combined)
    for name in parts[0][2] if parts else ():  # an xcorr-only wave is not a wave
        joined = group_waves([(i, rw) for i, p in enumerate(parts) for rw in p[2][name]])
        combined = _attach(combined, joined)[:n_primary]
    point_flow = mean_over_runs([r.mean_flow.mean for r in valid], [r.mean_flow.err for r in valid])
    out = []
    for members in combined:
        rws = [rw for _, rw in members]
        methods = {}
        for m in [method.name for method in wave_methods()]:
            got = [rw.speeds[m] for rw in rws if m in rw.speeds]
            if got:
                methods[m] = mean_over_runs([v for v, _ in got], [e for _, e in got])
        run_ids = sorted({i for i, _ in members})
        speed = (
            methods["tracking"]
            if tracked_in_half(methods, len(run_ids))
            else methods.get("fourier") or next(iter(methods.values()))
        )
        fronts = [rw.front for rw in rws if rw.front is not None]
        reasons, front_json = [], None
        verdict = UNDETERMINED
        if fronts:
            growth = mean_over_runs([f.growth[0] for f in fronts], [f.growth[1] for f in fronts])
            tr = methods["tracking"]
            test = judge_front(
                tr.mean,
                tr.err if tr.err is not None else math.nan,
                float(np.mean([f.n_inside for f in fronts])),
                float(np.mean([f.n_outside for f in fronts])),
                growth.mean if growth.mean is not None else math.nan,
                growth.err if growth.err is not None else math.nan,
                float(np.mean([f.horizon_s for f in fronts])),
                (point_flow.mean, point_flow.err),
                eq,
            )
            verdict, reasons, front_json = test.verdict, test.reasons, test.to_json()
        else:
            reasons = ["no tracked front: the kinetic test needs tracks"]
        patterns = [len(rw.pattern.k) for rw in rws if rw.pattern is not None]
        shares = [rw.power_share for rw in rws if rw.power_share is not None]
        out.append(
            PhysicalWave(
                direction="up" if (speed.mean or 0.0) > 0 else "down",
                speed=speed,
                runs=[valid[i].label for i in run_ids],
                n_runs_total=len(valid),
                methods=methods,
                merged_branches=sorted(c for rw in rws for c in rw.merged_branches),
                verdict=verdict,
                reasons=reasons,
                disagreements=_disagreements(methods),
                front=front_json,
                run_verdicts=[f.verdict for f in fronts],
                modes=int(np.median(patterns)) if patterns else 0,
                power_share=float(np.mean(shares)) if shares else None,
            )
        )
    out.sort(key=lambda w: (-w.n_runs, "tracking" not in w.methods, -w.modes))
    return out


def split_tracked(waves: list[PhysicalWave]) -> tuple[list[PhysicalWave], list[PhysicalWave]]:
    """(waves, spectral patterns): a wave has tracks in at least half of its runs
    (module docstring, step 4)."""
    tracked = [w for w in waves if w.evidence == "tracks"]
    return tracked, [w for w in waves if w.evidence != "tracks"]
