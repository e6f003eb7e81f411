"""The gas coupling in the engines (issue 27): LAMMPS's fix external callback against the
numpy engine number for number, the gas off and the viscosity -> 0 give the gas-free run,
LIGGGHTS and bad [gas] values refused with exit code 2 naming the key."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import granwaves

from granwaves import scenario
from granwaves.dumpbins import read_dump
from granwaves.runner import run_scenario

#: a short tube, few discs: a dense start that falls, the gas made viscous enough to matter
SMALL = ["particles.count=60", "run.steps=600", "run.sample_every=200", "geometry.length=6.0"]


def _run(tmp_path, name: str, engine: str, sets: list[str]) -> dict[str, np.ndarray]:
    spec = scenario.load(None, SMALL + sets)
    manifest = run_scenario(spec, tmp_path / name, engine, quiet=True, plot=False)
    assert manifest["status"] == "ok"
    dump = read_dump(tmp_path / name / "dump.lammpstrj")
    dump["manifest"] = manifest
    return dump


def _gap(a: dict, b: dict) -> float:
    return float(max(np.max(np.abs(a[c][-1] - b[c][-1])) for c in ("x", "y", "vx", "vy")))


def test_lammps_callback_matches_the_numpy_engine(tmp_path):
    """The same scenario with a viscous gas (mu = 0.05: forces of order the weight) on
    both engines: the dumps agree to 1e-8 while the gas moved the discs by > 1e-2 from the
    gas-free run; both evaluated the gas at the same steps (every 10 and at the set-up)."""
    gas = ["gas.enabled=true", "gas.viscosity=0.05", "gas.coupling_interval=10"]
    lmp = _run(tmp_path, "lmp", "lammps", gas)
    num = _run(tmp_path, "num", "numpy", gas)
    off = _run(tmp_path, "off", "numpy", [])
    assert _gap(lmp, off) > 1e-2
    assert _gap(lmp, num) < 1e-8
    lg, ng = lmp["manifest"]["gas"], num["manifest"]["gas"]
    assert lg["evaluations"] == 600 // 10 + 1
    assert ng["mean_flux"] == pytest.approx(lg["mean_flux"], rel=1e-9, abs=1e-9)
    assert ng["mean_axial_force"] == pytest.approx(lg["mean_axial_force"], rel=1e-9, abs=1e-9)
    assert 0.0 < lg["max_held_stiffness"] < 0.5  # c N dt / m: the held drag is stable


def test_gas_off_and_zero_viscosity_are_the_gas_free_run(tmp_path):
    """gas.enabled = false is the run without [gas] (same spec hash, same deck); mu = rho
    = 0 adds exact zeros (bit for bit); mu -> 0 (rho = 0) converges to it linearly (over
    100 steps, before collisions amplify the difference: 0.23, 0.023, 0.0023 cm/s)."""
    base = scenario.load(None, SMALL)
    off = scenario.load(None, [*SMALL, "gas.enabled=false", "gas.viscosity=0.3"])
    assert scenario.spec_hash(base) != scenario.spec_hash(off)  # a key changed: new id
    assert scenario.spec_hash(base) == scenario.spec_hash(scenario.load(None, SMALL))
    free = _run(tmp_path, "free", "numpy", [])
    zero = _run(
        tmp_path, "zero", "numpy", ["gas.enabled=true", "gas.viscosity=0.0", "gas.density=0.0"]
    )
    for c in ("x", "y", "vx", "vy"):
        assert np.array_equal(free[c], zero[c])
    short = ["run.steps=100", "run.sample_every=100"]
    free = _run(tmp_path, "free100", "numpy", short)
    gaps = [
        _gap(
            free,
            _run(
                tmp_path,
                f"mu{k}",
                "numpy",
                [*short, "gas.enabled=true", f"gas.viscosity={mu}", "gas.density=0.0"],
            ),
        )
        for k, mu in enumerate((1e-3, 1e-4, 1e-5))
    ]
    assert gaps[2] > 0.0
    assert gaps[0] / gaps[1] == pytest.approx(10.0, rel=0.05)
    assert gaps[1] / gaps[2] == pytest.approx(10.0, rel=0.05)
    assert (tmp_path / "free" / "deck.lmp").read_text() == (
        tmp_path / "zero" / "deck.lmp"
    ).read_text()


def test_liggghts_refuses_the_gas_naming_the_key(tube_spec_file, tmp_path):
    proc = granwaves(
        "run",
        tube_spec_file,
        "--engine",
        "liggghts",
        "-o",
        tmp_path / "g",
        "--set",
        "gas.enabled=true",
    )
    assert proc.returncode == 2 and "gas.enabled" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "g").exists()


@pytest.mark.parametrize(
    "assignment, key",
    [
        ('gas.drag="ergun"', "gas.drag"),
        ("gas.coupling_interval=0", "gas.coupling_interval"),
        ("gas.viscosity=-1.0", "gas.viscosity"),
        ('gas.drag="stokes"', "gas.drag"),
        ('gas.bottom="closed"', "gas.bottom"),
    ],
)
def test_bad_gas_values_exit_2_naming_the_key(tube_spec_file, tmp_path, assignment, key):
    proc = granwaves(
        "run",
        tube_spec_file,
        "-o",
        tmp_path / "b",
        "--set",
        "gas.enabled=true",
        "--set",
        assignment,
    )
    assert proc.returncode == 2 and key in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr


def test_spec_toml_records_the_gas(tmp_path):
    """The resolved spec.toml holds [gas]; a spec.toml without it reads at the defaults."""
    spec = scenario.load(None, ["gas.enabled=true"])
    text = scenario.to_toml(spec)
    assert "[gas]" in text and "enabled = true" in text
    path = tmp_path / "old.toml"
    path.write_text(text.split("[gas]")[0])
    assert scenario.load(path)["gas"] == scenario.default_spec()["gas"]
    assert json.dumps(scenario.load(path)["gas"]) == json.dumps(scenario.DEFAULTS["gas"])


def test_deck_bundle_refuses_the_gas(tube_spec_file, tmp_path):
    """plain lmp has no Python callback: a bundle of a gas run would run without the gas."""
    proc = granwaves("deck", tube_spec_file, "-o", tmp_path / "d", "--set", "gas.enabled=true")
    assert proc.returncode == 2 and "gas.enabled" in proc.stderr


def test_a_narrowing_hopper_refuses_the_gas(repo_root, tmp_path):
    """The 1-D column keeps the volume flux per unit area uniform: only a constant
    cross-section fits it (exit 2, the key named)."""
    proc = granwaves(
        "run", repo_root / "workflows" / "hopper.toml", "-o", tmp_path / "h",
        "--set", "gas.enabled=true", "--set", 'particles.mass="disc"',
    )  # fmt: skip
    assert proc.returncode == 2 and "gas.enabled" in proc.stderr, proc.stderr
    assert "constant cross-section" in proc.stderr and "Traceback" not in proc.stderr
