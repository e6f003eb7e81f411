"""``granwaves report``: the quick path, its pieces, and bad input."""

from __future__ import annotations

import json

import pytest
from conftest import granwaves

from granwaves.report.common import agree, mean_of_runs
from granwaves.report.markdown import table
from granwaves.report.runs import QUICK_MAX_STEPS, QUICK_SAMPLES, shorten, thin
from granwaves.sweep.plan import load_plan


def test_quick_theory_section_agrees_with_the_paper(tmp_path):
    out = tmp_path / "rep"
    proc = granwaves("report", "--quick", "--only", "fig_dvsk", "-o", out)
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "report.json").read_text())
    (section,) = data["sections"]
    assert section["verdict"] == "agrees"
    assert len(section["figures"]) == 2
    for f in section["figures"]:
        assert (out / f).read_bytes()[:4] == b"\x89PNG"
    md = (out / "report.md").read_text()
    assert "Fig. dvsk" in md and "**agrees**" in md and "granwaves theory continuum" in md


def test_unknown_study_is_exit_2(tmp_path):
    proc = granwaves("report", "--only", "fig_nope", "-o", tmp_path / "r")
    assert proc.returncode == 2 and "fig_nope" in proc.stderr and "Traceback" not in proc.stderr


def test_quick_mode_thins_seeds_and_shortens(tube_spec_file, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        f'base = "{tube_spec_file}"\n[grid]\n"particles.count" = [150, 225]\n'
        '"particles.seed" = [1, 2, 3]\n'
    )
    points = load_plan(f)
    kept = thin(points)
    assert len(points) == 6 and len(kept) == 2
    assert {p.spec["particles"]["seed"] for p in kept} == {1}
    short = shorten(kept[0], 1.0)
    run = short.spec["run"]
    assert run["steps"] * run["dt"] == pytest.approx(1.0, rel=0.01)
    assert run["steps"] // run["sample_every"] >= QUICK_SAMPLES
    assert short.run_id != kept[0].run_id  # a different scenario has a different id
    tiny_dt = load_plan(f)[0]
    tiny_dt.spec["run"]["dt"] = 1e-7
    assert shorten(tiny_dt, 1.0).spec["run"]["steps"] <= QUICK_MAX_STEPS


def test_agreement_rule_and_replica_means():
    assert agree(10.0, 1.0, 12.0, 1.0)[0]  # 1.4 sigma
    assert not agree(10.0, 1.0, 14.0, 1.0)[0]  # 2.8 sigma
    assert not agree(None, None, 1.0, 1.0)[0]
    m = mean_of_runs([(1.0, 0.1), (3.0, 0.1)])
    assert m.mean == 2.0 and m.err == pytest.approx(1.0)  # the error between runs


def test_markdown_table_escapes_pipes():
    text = table([{"a": 1, "b": "x|y"}, {"a": 2, "c": 3}])
    assert text.splitlines()[0] == "| a | b | c |"
    assert "x\\|y" in text
