"""Issue 24: ``report --only STUDY`` into an existing report replaces only that study's
sections of report.md and report.json."""

from __future__ import annotations

import json
import shutil

from conftest import granwaves

from granwaves.report.common import Section
from granwaves.report.merge import merged_sections


def test_only_one_study_into_an_existing_report_keeps_the_others(tmp_path, repo_root):
    out = tmp_path / "rep"
    out.mkdir()
    shutil.copy(repo_root / "docs" / "report" / "report.json", out / "report.json")
    before = json.loads((out / "report.json").read_text())["sections"]
    theory = [s for s in before if "dvsk" in s["key"]]
    assert theory and len(before) > len(theory)
    theory[0]["why"] = "an old verdict to be replaced"
    (out / "report.json").write_text(json.dumps({"header": {}, "sections": before}))
    proc = granwaves("report", "--quick", "--only", "fig_dvsk", "-o", out)
    assert proc.returncode == 0, proc.stderr
    after = json.loads((out / "report.json").read_text())["sections"]
    assert [s["key"] for s in after] == [s["key"] for s in before]
    for old, new in zip(before, after, strict=True):
        if "dvsk" in old["key"]:
            assert new["why"] != "an old verdict to be replaced" and new["study"] == "fig_dvsk"
        else:
            assert {k: new[k] for k in old} == old  # kept as it was
    md = (out / "report.md").read_text()
    assert all(s["title"] in md for s in before) and "Merged: only fig_dvsk" in md


def test_merge_by_study_replaces_and_drops_that_study_only(tmp_path):
    def sec(key):
        return Section(key, key.upper(), "p", "o", "agrees", "w")

    data = {
        "sections": [
            {"study": "a", **sec("a1").__dict__},
            {"study": "a", **sec("a2").__dict__},
            {"study": "b", **sec("b1").__dict__},
        ]
    }
    (tmp_path / "report.json").write_text(json.dumps(data))
    entries, header = merged_sections(tmp_path, {"a": [sec("a3")]}, ["a", "b"])
    assert [(st, s.key) for st, s in entries] == [("a", "a3"), ("b", "b1")]
    assert header == {}
