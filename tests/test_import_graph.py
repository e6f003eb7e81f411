"""The structure of the package (issue 22, item 6), read from the source by
``scripts/import_graph.py``: no import cycles, no import that points up the layering of
that script's docstring, no module over 500 lines.

The layer count is pinned at today's number (LAYERS_NOW): the test fails when a longer
chain of imports comes back, and the pin is lowered as the chain falls.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: the longest chain of imports between top-level modules and subpackages today (the
#: issue's aim: 10; see test_layers)
LAYERS_NOW = 10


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
    assert graph_module.upward(graph) == []


def test_no_cycles_between_top_level_modules_and_subpackages(graph_module, graph):
    """``granwaves.engines`` and ``granwaves.liggghts`` etc. as single nodes: no cycle
    (issue 22: bundle <-> engines <-> liggghts <-> runner <-> settle was one)."""
    assert graph_module.cycles(graph_module.rooms(graph)) == []


def test_layers(graph_module, graph):
    """The longest chain of imports between top-level modules and subpackages (10):
    commands > report > calibrate > sweep > runner > engines > packing > model > geometry >
    errors. The issue's aim, met since the start and the settling (which runs an engine's
    own deck) moved into engines."""
    assert graph_module.layer_count(graph_module.rooms(graph)) <= LAYERS_NOW


def test_no_module_over_500_lines(graph_module, graph):
    big = {m for m in graph.files if graph.lines(m) > graph_module.MAX_LINES}
    assert big == set()


def test_every_module_has_a_layer(graph_module, graph):
    for module in graph.files:
        graph_module.layer_of(module)  # KeyError names a module missing from LAYERS


def test_the_runner_knows_no_engine_internals(graph):
    """Issue 22 item 4: the runner asks the engine (``granwaves.engines.get_engine`` and
    the Engine interface); it neither renders a deck nor names an engine's modules."""
    engine_side = ("granwaves.deck", "granwaves.engines.", "granwaves.liggghts")
    for module in ("granwaves.runner",):
        found = graph.edges[module] | graph.typing_edges[module]
        # engines.base: the interface; engines.start: the start of a run (a settled start
        # settles through the engine's own deck; the runner asks it for a packing only)
        allowed = ("granwaves.engines.base", "granwaves.engines.start")
        inside = sorted(m for m in found if m.startswith(engine_side) and m not in allowed)
        assert inside == [], (module, inside)


def lazy_imports_without_reason(root: Path) -> list[str]:
    """``file:line`` of every import inside a function with no ``# lazy:`` comment on
    its line or in the comments and imports directly above it (one comment may head a
    run of imports)."""
    missing = []
    for path in sorted(root.rglob("*.py")):
        text = path.read_text()
        lines = text.splitlines()
        tree = ast.parse(text)
        nodes = [n for n in ast.walk(tree) if isinstance(n, ast.Import | ast.ImportFrom)]
        import_lines = {i for n in nodes for i in range(n.lineno, n.end_lineno + 1)}
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for node in ast.walk(fn):
                if not isinstance(node, ast.Import | ast.ImportFrom):
                    continue
                above = []
                i = node.lineno - 1  # 1-based line number of the line above
                while i >= 1 and (lines[i - 1].strip().startswith("#") or i in import_lines):
                    above.append(lines[i - 1])
                    i -= 1
                own = lines[node.lineno - 1 : node.end_lineno]
                if not any("# lazy:" in line for line in own + above):
                    missing.append(f"{path.relative_to(root.parent)}:{node.lineno}")
    return missing


def test_lazy_imports_say_why(tmp_path):
    """Issue 22 item 6: an import inside a function is there for a measured start-up
    cost (benchmarks/bench_imports.py) and says so in a ``# lazy:`` comment."""
    pkg = tmp_path / "granwaves"
    pkg.mkdir()
    (pkg / "m.py").write_text(
        "def f():\n    # lazy: scipy, 300 ms\n    import scipy\n    import os\n\n"
        "def g():\n    import re  # lazy: a reason\n\n"
        "def h():\n    import json\n"
    )
    assert lazy_imports_without_reason(pkg) == ["granwaves/m.py:10"]
    assert lazy_imports_without_reason(ROOT / "granwaves") == []
