"""The Python API (granwaves.api, granwaves.api_analysis) on real short LAMMPS runs."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest
from conftest import granwaves

import granwaves as gw
from granwaves import scenario as scenario_module
from granwaves.stats import mean_over_runs

TUBE = Path(__file__).resolve().parent.parent / "workflows" / "tube.toml"


@pytest.fixture(scope="module")
def api_run(tmp_path_factory) -> gw.Run:
    """The issue's example: the paper's tube, 20 000 steps, through the API."""
    s = gw.load_scenario(TUBE, {"run.steps": 20000})
    return gw.run(s, tmp_path_factory.mktemp("api") / "tube", progress=False)


def test_the_issue_example_prints_a_branch_speed(api_run, capsys):
    a = gw.analyze(api_run)
    print(api_run.status, a.verdict, [(b["direction"], b["speed"]) for b in a.branches])
    out = capsys.readouterr().out
    assert out.startswith("ok ")
    run = a.runs[0]
    assert a.branches, run.wave_status
    # one run: the leading branch is the run's dominant wave, with the run's own error
    dom, wave = a.leading_branch, run.dominant
    assert (dom["direction"], dom["n_runs"]) == (wave.direction, 1)
    assert dom["speed"] == pytest.approx(wave.speed)
    assert dom["speed_err_is_between_runs"] is False
    assert dom["direction"] == ("up" if dom["speed"] > 0 else "down")
    # slower than one bin per sample (the aliasing guard), as a measured speed must be
    assert abs(dom["speed"]) < run.fields.dy / run.fields.dt
    assert a.verdict == dom["verdict"] == dom.verdict


def test_run_fields_conserve_particles_and_match_the_trajectory(api_run):
    assert api_run.status == "ok"
    m = api_run.manifest
    assert m["steps"] == 20000 and m["versions"]["granwaves"] == version("granwaves")
    f = api_run.fields
    assert f.count.shape == (m["samples"], 15)
    assert (f.count.sum(axis=1) == 225).all()  # a periodic tube keeps every disc
    u = api_run.trajectory()
    assert u.atoms.n_atoms == 225
    # the dump, read by MDAnalysis, binned by hand: the in-run bins of the last sample
    u.trajectory[-1]
    y = u.atoms.positions[:, 1].astype(float)
    hand = np.bincount(np.clip(np.floor(y).astype(int), 0, 14), minlength=15)
    assert np.abs(hand - f.count[-1]).sum() <= 2  # float32 positions at bin edges


def test_plots_draw_on_the_given_axes(api_run):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx, cx, dx) = plt.subplots(1, 4)
    assert api_run.plot_density(ax) is ax and ax.images
    assert api_run.plot_velocity(bx, v_limit=30) is bx and bx.images
    assert bx.images[0].get_clim() == (-30, 30)
    # empty bins in the one colour of the run's own velocity.png (grey would read v = v_cm)
    from granwaves.plot import MISSING_RGB

    assert bx.images[0].cmap.get_bad()[:3] == pytest.approx([c / 255 for c in MISSING_RGB])
    a = gw.analyze(api_run, blocks=4, bootstrap=50)
    assert a.plot_flux_density(cx) is cx and cx.lines
    assert a.plot_waves(dx) is dx and dx.collections
    plt.close(fig)
    assert a.plot_flux_density().figure is not fig  # ax=None: a new figure


def test_analysis_to_json_and_write(api_run, tmp_path):
    a = gw.analyze(api_run, bootstrap=50)
    data = json.loads(json.dumps(a.to_json()))
    assert data["branches"] == json.loads(json.dumps([b.to_json() for b in a.branches]))
    assert data["runs"][0]["wave_speed"] == pytest.approx(a.runs[0].dominant.speed)
    curve = a.runs[0].curve
    assert curve is not None and curve.n.size == curve.j.size == curve.err.size
    written = a.write(tmp_path / "out", figures=False)
    assert (tmp_path / "out" / "analysis.json").is_file()
    assert written["runs"][0]["wave_speed"] == data["runs"][0]["wave_speed"]


def test_one_run_type(api_run):
    """The API's Run is the analysis' Run (issue 22): what gw.run returns, load_run
    returns and gw.analyze takes are one class, a path-like run directory."""
    from granwaves.analysis.fieldsio import Run, load_run

    loaded = load_run(api_run.path)
    assert isinstance(api_run, Run) and type(loaded) is Run
    assert Path(api_run) == api_run.path == loaded.path
    assert loaded.fields_origin == "fields.npz" and loaded.spec == api_run.scenario.spec
    assert np.array_equal(loaded.fields.count, api_run.fields.count)
    assert gw.analyze(loaded, bootstrap=50).to_json()["runs"][0]["run"] == str(api_run.path)


def test_open_run_reads_what_the_cli_wrote(short_tube_run):
    r = gw.open_run(short_tube_run)
    assert r.status == "ok" and r.scenario["run.steps"] == 4000
    assert r.fields.nt == r.manifest["samples"]


def test_replicas_pool_into_one_branch_with_the_scatter_between_seeds(api_run, tmp_path):
    s = api_run.scenario.with_overrides({"particles.seed": 2})
    r2 = gw.run(s, tmp_path / "seed2", progress=False, plot=False)
    a = gw.analyze([api_run, r2])
    assert len(a.runs) == 2 and a.branches
    for b in a.branches:
        speeds = b["run_speeds"]
        assert b["n_runs"] == len(speeds) <= 2
        if len(speeds) == 2:
            assert b["speed"] == pytest.approx(np.mean(speeds))
            assert b["speed_err"] == pytest.approx(np.std(speeds, ddof=1) / math.sqrt(2))
            assert b["speed_err_is_between_runs"] is True


def test_between_seed_error_bar_covers_the_truth_on_synthetic_speeds():
    # 8 replicas of a wave of known speed 10 with seed scatter 3: the mean +- 1 standard
    # error between runs covers 10 in P(|t_7| < 1) = 0.649 of the experiments
    rng = np.random.default_rng(5)
    hits, trials = 0, 2000
    for _ in range(trials):
        m = mean_over_runs(rng.normal(10.0, 3.0, 8), [0.01] * 8)
        hits += abs(m.mean - 10.0) <= m.err
    assert abs(hits / trials - 0.649) < 0.035  # 3.3 binomial sigmas


def test_overrides_are_the_same_as_set(tmp_path):
    s = gw.load_scenario(TUBE, {"particles.count": 337, "run.steps": 5000})
    assert s.spec == scenario_module.load(TUBE, ["particles.count=337", "run.steps=5000"])
    assert s["particles.count"] == 337 and s.overrides == {
        "particles.count": 337,
        "run.steps": 5000,
    }
    assert gw.load_scenario(TUBE, {"particles": {"count": 337}})["particles.count"] == 337
    chained = gw.load_scenario(TUBE).with_overrides({"particles.count": 337})
    assert chained.with_overrides({"run.steps": 5000}) == s
    path = tmp_path / "s.toml"
    path.write_text(s.to_toml())
    assert gw.load_scenario(path) == s
    assert gw.load_scenario() == gw.load_scenario(TUBE)  # the file holds the defaults
    assert set(s.keys()) == {f"{a}.{b}" for a, t in scenario_module.DEFAULTS.items() for b in t}


def test_with_overrides_resolves_dt_from_contact_again():
    s = gw.load_scenario(None, {"run.dt_from_contact": True})
    stiff = s.with_overrides({"contact.gamma_n": 3000.0})
    direct = scenario_module.load(None, ["run.dt_from_contact=true", "contact.gamma_n=3000.0"])
    assert stiff["run.dt"] == direct["run"]["dt"] < s["run.dt"]


@pytest.mark.parametrize(
    "call, named",
    [
        (lambda: gw.load_scenario(TUBE, {"run.stepz": 1}), "run.stepz"),
        (lambda: gw.load_scenario(TUBE, {"run.steps": "many"}), "run.steps"),
        (lambda: gw.load_scenario(TUBE, {"steps": 1}), "steps"),
        (lambda: gw.load_scenario(TUBE, ["run.steps=1"]), "overrides"),
        (lambda: gw.load_scenario("no/such.toml"), "no/such.toml"),
        (lambda: gw.load_scenario(42), "scenario path"),
        (lambda: gw.load_scenario()["run.nope"], "run.nope"),
        (lambda: gw.run(gw.load_scenario(), "/tmp/x", engine="gromacs"), "gromacs"),
        (lambda: gw.run(gw.load_scenario(), "/tmp/x", ranks=0), "ranks"),
        (lambda: gw.run(3, "/tmp/x"), "scenario"),
        (lambda: gw.open_run("/no/such/run"), "/no/such/run"),
        (lambda: gw.analyze("/no/such/run"), "/no/such/run"),
        (lambda: gw.analyze([]), "at least one run"),
        (lambda: gw.run_sweep(TUBE, "/tmp/x", jobs=0), "jobs"),
        (lambda: gw.run_sweep(TUBE, "/tmp/x", executor="pbs"), "executor"),
    ],
)
def test_bad_input_is_an_input_error_naming_it(call, named):
    with pytest.raises(gw.InputError, match=named.replace(".", r"\.")):
        call()


def test_bad_analysis_options_are_input_errors(api_run):
    for opts, named in (({"blocks": 2}, "blocks"), ({"r": -1}, "r"), ({"colour": 1}, "colour")):
        with pytest.raises(gw.InputError, match=named):
            gw.analyze(api_run, **opts)
    with pytest.raises(gw.InputError, match="run must be an index"):
        gw.analyze(api_run).plot_waves(run=3)


def test_an_engine_failure_is_run_failed_and_recorded(tmp_path):
    start = tmp_path / "start.csv"
    start.write_text("x,y,vx,vy,radius\n0.5,5.0,3000.0,0.0,0.1\n0.5,10.0,-3000.0,0.0,0.1\n")
    s = gw.load_scenario(
        TUBE,
        {
            "particles.init": "file",
            "particles.init_file": str(start),
            "wall.kn": 1.0,
            "run.steps": 2000,
        },
    )
    with pytest.raises(gw.RunFailed, match="Lost atoms"):
        gw.run(s, tmp_path / "lost", progress=False)
    r = gw.open_run(tmp_path / "lost")
    assert r.status == "failed" and "Lost atoms" in r.manifest["error"]
    with pytest.raises(gw.RunFailed, match="Lost atoms"):
        r.fields  # noqa: B018


def test_sweep_from_a_dict_and_from_its_file(tmp_path):
    plan = {
        "base": str(TUBE),
        "set": {"run.steps": 2000, "run.dump": False},
        "grid": {"particles.seed": [1, 2]},
    }
    table = gw.run_sweep(plan, tmp_path / "sw")
    assert list(table["status"]) == ["ok", "ok"]
    assert list(table["particles.seed"]) == [1, 2]
    again = gw.run_sweep(tmp_path / "sw" / "sweep.toml", tmp_path / "sw")  # resumes: no rerun
    assert list(again["run_id"]) == list(table["run_id"])
    assert list(again["wall_s"]) == list(table["wall_s"])
    assert gw.collect_sweep(tmp_path / "sw")["run_id"].tolist() == table["run_id"].tolist()


def test_version_comes_from_the_package_metadata():
    assert gw.__version__ == version("granwaves")
    proc = granwaves("--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"granwaves {version('granwaves')}"


def test_import_is_cheap_and_every_public_name_resolves():
    code = (
        "import sys, granwaves; "
        "print(sorted(m for m in ('numpy', 'matplotlib', 'lammps', 'MDAnalysis', 'pandas') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    for name in gw.__all__:
        assert getattr(gw, name) is not None, name
