"""The structure of the package (issue 22, item 6), read from the source by
``scripts/import_graph.py``: no import cycles, no import that points up the layering of
that script's docstring, no module over 500 lines.

The modules being rewritten in parallel (issue 22 items 1-4) are listed in PENDING; the
lead empties those lists after merging, so that the assertions cover every module.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: known departures, each in a module of issue 22 items 1-4 (turn on after merging)
PENDING_UPWARD = {("granwaves.engines", "granwaves.liggghts.engine")}
PENDING_SIZE: set[str] = set()  # scenario.py and fields.py were split (items 1-2)
#: layers once PENDING_UPWARD is gone (the issue's aim: 10)
LAYERS_NOW = 15


@pytest.fixture(scope="module")
def graph_module():
    spec = importlib.util.spec_from_file_location("import_graph", ROOT / "scripts/import_graph.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["import_graph"] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def graph(graph_module):
    return graph_module.build(ROOT / "granwaves")


def test_the_script_sees_imports_cycles_and_upward_edges(graph_module, tmp_path):
    """On a made-up package of known structure: a cycle, an upward and a lazy import."""
    pkg = tmp_path / "granwaves"
    (pkg / "sweep").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "stats.py").write_text("from granwaves import api\n")  # layer 0 -> 9: upward
    (pkg / "api.py").write_text("def f():\n    from granwaves.stats import x\n")  # lazy
    (pkg / "sweep" / "__init__.py").write_text("")
    (pkg / "sweep" / "plan.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from granwaves import api\n"
    )
    g = graph_module.build(pkg)
    assert g.edges["granwaves.stats"] == {"granwaves.api"}
    assert g.edges["granwaves.sweep.plan"] == set()  # TYPE_CHECKING imports never run
    assert g.typing_edges["granwaves.sweep.plan"] == {"granwaves.api"}
    assert graph_module.cycles(g) == [["granwaves.api", "granwaves.stats"]]
    assert graph_module.upward(g) == [("granwaves.stats", "granwaves.api")]
    assert [(m, t) for m, t, _ in g.lazy] == [("granwaves.api", "granwaves.stats")]


def test_no_import_cycles(graph_module, graph):
    assert graph_module.cycles(graph) == []
    assert graph_module.cycles(graph_module.with_typing(graph)) == []


def test_no_upward_imports(graph_module, graph):
    assert set(graph_module.upward(graph)) <= PENDING_UPWARD


def test_layers(graph_module, graph):
    """The longest chain of imports between top-level modules and subpackages.

    With the pending upward import the engines, liggghts, bundle, runner and settle form
    one cycle that counts as one layer (11); without it the chain is honest (15):
    commands > report > calibrate > validate > liggghts > bundle > runner > settle >
    engines > deck > packing > scenario > timestep > contact > normal_law. The issue's
    aim is 10, not met yet: lower LAYERS_NOW as the chain falls (engines that render
    the model themselves, item 4, cut the liggghts > bundle > runner > settle links).
    """
    # with the cycle counted as one layer: 11 (normal_law.py, the contact law's normal
    # submodel, is one layer below contact); the aim of 10 is not met yet
    assert graph_module.layer_count(graph_module.rooms(graph)) <= 11
    edges = {
        m: targets - {b for a, b in PENDING_UPWARD if a == m} for m, targets in graph.edges.items()
    }
    merged = graph_module.Graph(graph.files, edges)
    assert graph_module.layer_count(graph_module.rooms(merged)) <= LAYERS_NOW


def test_no_module_over_500_lines(graph_module, graph):
    big = {m for m in graph.files if graph.lines(m) > graph_module.MAX_LINES}
    assert big <= PENDING_SIZE, big - PENDING_SIZE


def test_every_module_has_a_layer(graph_module, graph):
    for module in graph.files:
        graph_module.layer_of(module)  # KeyError names a module missing from LAYERS
