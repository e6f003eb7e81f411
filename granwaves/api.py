"""The Python API: scenarios, runs and sweeps as objects, for notebooks and scripts.

The command line is the same pipeline (scenario -> deck -> engine -> run directory ->
fields -> analysis); this module is its object face, in the manner of MDAnalysis'
``Universe`` or ASE's calculators::

    import granwaves as gw

    s = gw.load_scenario("workflows/tube.toml", {"run.steps": 20000})
    r = gw.run(s, "runs/api", progress=False)
    a = gw.analyze(r)
    print(r.status, a.verdict, [(b["direction"], b["speed"]) for b in a.branches])

Every bad argument raises :class:`~granwaves.errors.InputError` naming it (the CLI's
exit 2) and a run that fails after starting raises :class:`~granwaves.errors.RunFailed`
with the engine's message (exit 1). Heavy modules (numpy, LAMMPS, MDAnalysis,
matplotlib) are imported only when a call needs them. The analysis half lives in
:mod:`granwaves.api_analysis`.
"""

from __future__ import annotations

import copy
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from granwaves import scenario as _scenario
from granwaves.analysis.fieldsio import Run as RunBase
from granwaves.engines import ENGINES
from granwaves.engines.lammps_engine import check_ranks
from granwaves.errors import InputError
from granwaves.model import ScenarioModel
from granwaves.rundir import (
    FIELDS_FILE,
    MANIFEST_FILE,
    SPEC_FILE,
    atomic_write_text,
    run_lock,
)
from granwaves.runner import run_scenario
from granwaves.sweep.plan import load_plan, read_plan

if TYPE_CHECKING:  # pragma: no cover
    import pandas
    import xarray

    from granwaves.analysis.result import Analysis

PathLike = str | os.PathLike


def _path(value: Any, what: str) -> Path:
    """``value`` as a Path; anything else is an InputError naming ``what``."""
    if isinstance(value, (str, os.PathLike)) and str(value):
        return Path(value)
    raise InputError(f"{what} must be a path (str or os.PathLike), got {value!r}")


def _flat_overrides(overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    """Dotted keys ``{"run.steps": 20000}`` (or ``{"run": {"steps": 20000}}``), checked."""
    if overrides is None:
        return {}
    if not isinstance(overrides, Mapping):
        raise InputError(f"overrides must be a dict of dotted keys, got {overrides!r}")
    flat: dict[str, Any] = {}
    for key, value in overrides.items():
        if not isinstance(key, str):
            raise InputError(f"override key {key!r} must be a string such as 'run.steps'")
        if "." not in key and isinstance(value, Mapping):
            flat.update(_flat_overrides({f"{key}.{k}": v for k, v in value.items()}))
            continue
        if key.count(".") != 1:
            raise InputError(f"override {key!r}: a key is section.key, e.g. run.steps")
        flat[key] = value
    return flat


class Scenario:
    """A resolved, validated scenario (the TOML schema of :mod:`granwaves.scenario`).

    Read values with dotted keys (``s["run.steps"]``), derive variants with
    :meth:`with_overrides`, write them with :meth:`to_toml`. A Scenario is immutable:
    it remembers its file and its overrides, so a variant is resolved from scratch
    (``run.dt_from_contact`` is applied again to the new values).
    """

    def __init__(
        self,
        table: Mapping[str, Any] | None = None,
        overrides: Mapping[str, Any] | None = None,
        source: Path | None = None,
        origin: str = "overrides",
    ) -> None:
        self._table = copy.deepcopy(dict(table or {}))
        self._overrides = _flat_overrides(overrides)
        self._source = source
        spec = _scenario.default_spec()
        where = str(source) if source is not None else "the scenario"
        if not all(isinstance(t, Mapping) for t in self._table.values()):
            bad = next(k for k, t in self._table.items() if not isinstance(t, Mapping))
            raise InputError(f"[{bad}] in {where} must be a table")
        _scenario.merge(spec, self._table, where)
        for dotted, value in self._overrides.items():
            section, name = dotted.split(".")
            label = f"--set {dotted}" if origin == "--set" else f"{origin}[{dotted!r}]"
            _scenario.merge(spec, {section: {name: value}}, label)
        _scenario.finalize(spec)
        self._spec = spec

    @property
    def source(self) -> Path | None:
        """The scenario file this came from (None for defaults or a run's spec)."""
        return self._source

    @property
    def overrides(self) -> dict[str, Any]:
        """The dotted-key overrides applied on top of the file."""
        return dict(self._overrides)

    @property
    def spec(self) -> dict[str, dict[str, Any]]:
        """A copy of the resolved ``{section: {key: value}}`` dict (as ``spec.toml``)."""
        return copy.deepcopy(self._spec)

    @property
    def hash(self) -> str:
        """SHA-256 of the resolved scenario (the run id's hash)."""
        return _scenario.spec_hash(self._spec)

    def __getitem__(self, dotted: str) -> Any:
        try:
            return _scenario.value(self._spec, str(dotted))
        except (KeyError, ValueError):
            raise InputError(
                f"{dotted!r} is not a scenario key (section.key, e.g. run.steps)"
            ) from None

    def keys(self) -> list[str]:
        """Every dotted key, in schema order."""
        return [f"{s}.{k}" for s, table in self._spec.items() for k in table]

    def with_overrides(self, overrides: Mapping[str, Any]) -> Scenario:
        """A new Scenario: this one's file and overrides, then ``overrides`` (dotted keys)."""
        merged = {**self._overrides, **_flat_overrides(overrides)}
        return Scenario(self._table, merged, self._source)

    def to_toml(self) -> str:
        """The fully resolved scenario as TOML (what a run writes as ``spec.toml``)."""
        return _scenario.to_toml(self._spec)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scenario) and other._spec == self._spec

    def __hash__(self) -> int:
        return hash(self.hash)

    @property
    def model(self) -> ScenarioModel:
        """The typed model of the resolved scenario (:class:`granwaves.model.ScenarioModel`)."""
        return ScenarioModel.from_spec(self._spec)

    def __repr__(self) -> str:
        m = self.model
        g, run = m.geometry, m.run
        return (
            f"Scenario({g.kind}, N={m.particles.count}, L={g.length:g}, W={g.width:g}, "
            f"steps={run.steps}, dt={run.dt:g}, source={self._source})"
        )


def load_scenario(
    path: PathLike | None = None,
    overrides: Mapping[str, Any] | None = None,
    *,
    origin: str = "overrides",
) -> Scenario:
    """Read a scenario file (None: the defaults, the paper's tube) and apply ``overrides``.

    ``overrides`` maps dotted keys to values, as ``--set`` does on the command line:
    ``{"run.steps": 20000, "particles.count": 337}``. A relative ``particles.init_file``
    is taken relative to the file. Errors name the file or the key (InputError);
    ``origin`` is how errors name the overrides (the CLI says ``--set``).
    """
    if path is None:
        return Scenario({}, overrides, origin=origin)
    file = _path(path, "the scenario path")
    table = _scenario.read_toml(file)
    particles = table.get("particles")
    if isinstance(particles, dict) and isinstance(particles.get("init_file"), str):
        init = particles["init_file"]
        if init and not Path(init).is_absolute():
            particles["init_file"] = str((file.parent / init).resolve())
    return Scenario(table, overrides, file, origin)


def _as_scenario(value: Any) -> Scenario:
    if isinstance(value, Scenario):
        return value
    if isinstance(value, (str, os.PathLike)):
        return load_scenario(value)
    raise InputError(f"scenario must be a granwaves.Scenario or a path, got {value!r}")


class Run(RunBase):
    """A run directory (:class:`granwaves.analysis.fieldsio.Run`: manifest, status,
    spec, fields, trajectory, space-time pictures) with its scenario and its analysis.

    Made by :func:`run` or :func:`open_run`. The files are the run-directory contract
    (``manifest.json``, ``spec.toml``, ``fields.npz``, ``dump.lammpstrj``, ...);
    fields are read once, on first use.
    """

    @property
    def manifest(self) -> dict[str, Any]:
        """``manifest.json`` (status, engine, versions, seed, timings, LAMMPS
        coefficients); {} without one."""
        return super().manifest or {}

    @property
    def scenario(self) -> Scenario:
        """The run's resolved scenario (from ``spec.toml``)."""
        spec = self.spec
        if spec is None:
            raise InputError(f"{self.path}: no spec.toml")
        return Scenario(spec, source=self.path / SPEC_FILE)

    def fields_dataset(
        self, kernel: str = "gaussian", width: float | None = None, write: bool = False
    ) -> xarray.Dataset:
        """The binned and the kernel coarse-grained fields (``kernel`` "gaussian" or
        "lucy", standard deviation ``width`` cm, default two mean diameters) as one xarray
        Dataset (time x axial coordinate, units as attributes); ``write``: also
        ``fields.nc`` (issue 26, :func:`granwaves.coarse.coarse_grain_run`)."""
        # lazy: granwaves.coarse +487 ms at import (bench_imports.py)
        from granwaves.coarse import CGOptions, coarse_grain_run

        return coarse_grain_run(self, CGOptions(kernel, width), write=write)

    def analyze(self, **options: Any) -> Analysis:
        """``granwaves.analyze(self, **options)``."""
        # imported here: the analysis (scipy, ...) adds 0.24 s to `import granwaves.api`
        # lazy: granwaves.api_analysis +102 ms at import (bench_imports.py)
        from granwaves.api_analysis import analyze

        return analyze(self, **options)


def run(
    scenario: Scenario | PathLike,
    directory: PathLike,
    engine: str = "lammps",
    ranks: int = 1,
    progress: bool = True,
    *,
    plot: bool = True,
    overwrite: bool = False,
    oversubscribe: bool = False,
) -> Run:
    """Run ``scenario`` into ``directory`` with ``engine`` (``lammps`` | ``numpy``).

    ``ranks`` > 1 runs ``mpiexec -n ranks lmp -in deck.lmp`` on the same deck (at most
    the cores here unless ``oversubscribe``); ``progress`` shows a bar on a terminal
    and progress lines in a log; ``plot`` draws ``density.png`` / ``velocity.png``.
    The run takes the directory's lock (the one a sweep's point takes) and refuses a
    directory holding another scenario's run unless ``overwrite``. Bad input raises
    InputError before anything is written; an engine failure writes a ``failed``
    manifest and raises RunFailed. ``granwaves run`` is this call.
    """

    if isinstance(ranks, bool) or not isinstance(ranks, int):
        raise InputError(f"ranks must be a positive integer, got {ranks!r}")
    check_ranks(ranks, oversubscribe, flag="ranks")
    if engine not in ENGINES:
        raise InputError(f"unknown engine {engine!r}; choose one of: {', '.join(ENGINES)}")
    s = _as_scenario(scenario)
    out = _path(directory, "the run directory")
    if out.exists() and not out.is_dir():
        raise InputError(f"output {out} exists and is not a directory")
    created, had_lock = not out.exists(), (out / ".lock").exists()
    try:
        with run_lock(out) as mine:  # the lock a sweep's point takes on its run directory
            if not mine:
                raise InputError(f"output {out} is being written by another granwaves process")
            run_scenario(
                s.spec,
                out,
                engine,
                quiet=not progress,
                plot=bool(plot),
                ranks=ranks,
                overwrite=overwrite,
            )
    except InputError:
        if not had_lock:  # refused before any work: leave nothing behind
            _remove_lock(out, created)
        raise
    return Run(out)


def _remove_lock(out: Path, created: bool) -> None:
    """Remove the lock file this call made, and ``out`` itself if it made it empty."""
    (out / ".lock").unlink(missing_ok=True)
    if created:
        try:
            out.rmdir()
        except OSError:
            pass


def open_run(directory: PathLike) -> Run:
    """An existing run directory (it must hold ``manifest.json`` or ``fields.npz``)."""
    path = _path(directory, "the run directory")
    if not path.is_dir():
        raise InputError(f"run directory {path} does not exist or is not a directory")
    if not any((path / f).is_file() for f in (MANIFEST_FILE, FIELDS_FILE)):
        raise InputError(f"{path} is not a run directory: no manifest.json or fields.npz")
    return Run(path)


def _plan_file(plan: Mapping[str, Any], directory: Path) -> Path:
    """Write a sweep given as a dict to ``directory/sweep.toml`` (base made absolute)."""
    # lazy: tomli_w +0.6 ms at import (bench_imports.py)
    import tomli_w

    table = copy.deepcopy(dict(plan))
    if "base" in table:
        base = table["base"]
        if isinstance(base, Scenario):
            base = base.source
        table["base"] = str(_path(base, "the sweep's base").resolve())
    try:
        text = tomli_w.dumps(json.loads(json.dumps(table)))
    except (TypeError, ValueError) as exc:
        raise InputError(f"the sweep plan cannot be written as TOML: {exc}") from None
    return atomic_write_text(directory / "sweep.toml", text)


def run_sweep(
    plan_or_path: Mapping[str, Any] | PathLike,
    directory: PathLike,
    jobs: int = 1,
    executor: str = "local",
    *,
    engine: str = "lammps",
    plots: bool = False,
    wait: bool = True,
    sbatch_args: list[str] | None = None,
    progress: bool = False,
    overwrite: bool = False,
    array_limit: int | None = None,
) -> pandas.DataFrame:
    """Run a sweep (a sweep file, or the same as a dict) into ``directory``; the results.

    Returns the ``results.csv`` table (one row per run, its ``status`` and ``error``;
    a failed run does not stop the others). Finished runs are kept, so calling it
    again resumes. ``executor="slurm"`` submits one job array (``wait=False``: return
    at once; :func:`collect_sweep` later; ``array_limit``: at most that many tasks at
    once). ``progress=True`` shows a bar, on the SLURM path too (from the run manifests).
    A directory holding another sweep, a run or other files is refused unless
    ``overwrite``; a refused sweep given as a dict leaves no ``sweep.toml`` behind.
    """
    # lazy: pandas +203 ms at import (bench_imports.py)
    import pandas as pd

    # imported here: the sweep machinery (and its analysis) adds 0.24 s to `import granwaves.api`
    # lazy: granwaves.sweep.batch +126 ms at import (bench_imports.py)
    from granwaves.sweep.batch import run_points

    out = _path(directory, "the sweep directory")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InputError(f"jobs must be a positive integer, got {jobs!r}")
    if executor not in ("local", "slurm"):
        raise InputError(f"executor must be 'local' or 'slurm', got {executor!r}")
    if array_limit is not None and (
        isinstance(array_limit, bool) or not isinstance(array_limit, int) or array_limit < 1
    ):
        raise InputError(f"array_limit must be a positive integer, got {array_limit!r}")
    created: list[Path] = []
    if isinstance(plan_or_path, Mapping):
        created = [d for d in (out, *out.parents) if not d.exists()]
        had_plan = (out / "sweep.toml").exists()
        out.mkdir(parents=True, exist_ok=True)
        if not had_plan:
            created.insert(0, out / "sweep.toml")
        source = _plan_file(plan_or_path, out)
    else:
        source = _path(plan_or_path, "the sweep file")
    try:
        points = load_plan(source)
        rows = run_points(
            points,
            out,
            str(source),
            jobs=jobs,
            executor=executor,
            engine=engine,
            plots=plots,
            wait=wait,
            sbatch_args=list(sbatch_args or []),
            on_row=_run_bar(len(points), progress),
            overwrite=overwrite,
            array_limit=array_limit,
        )
    except InputError:
        _remove_created(created)  # a refused plan leaves nothing of its own
        raise
    return pd.DataFrame(rows)


def _remove_created(created: list[Path]) -> None:
    """Remove the sweep.toml and the empty folders a refused ``sweep(dict)`` made."""
    for path in created:
        try:
            path.unlink() if path.is_file() else path.rmdir()
        except OSError:
            return


def _run_bar(total: int, progress: bool):
    if not progress:
        return lambda row: None
    # lazy: tqdm.auto +43 ms at import (bench_imports.py)
    from tqdm.auto import tqdm

    bar = tqdm(total=total, unit="run")

    def update(row: dict) -> None:
        bar.update(1)
        if bar.n >= total:
            bar.close()

    return update


def collect_sweep(directory: PathLike) -> pandas.DataFrame:
    """Rebuild and return ``directory/results.csv`` from what the runs (or a cluster
    running plain ``lmp`` on a bundle) left; finished runs without an analysis get one."""
    # imported here: collecting (and its analysis) adds 0.13 s to `import granwaves.api`
    # lazy: granwaves.sweep.collect +115 ms, granwaves.sweep.table +2.4 ms at import
    #   (bench_imports.py)
    from granwaves.sweep.collect import collect_points
    from granwaves.sweep.table import write_table

    out = _path(directory, "the sweep directory")
    keys, points = read_plan(out)
    collect_points(out, points)  # damaged runs kept aside, one set of analysis options
    return write_table(out, keys, points)
