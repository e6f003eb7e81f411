"""The import graph of the ``granwaves`` package, read from its source (nothing is run).

Prints the modules, the internal imports, the import cycles, the imports that point up
the layering below, the number of layers (the longest chain of imports between the
top-level modules and subpackages, ``granwaves.analysis`` counting as one; and the same
over single modules), the modules over 500 lines and the lazy (in-function) imports::

    python scripts/import_graph.py            # the summary
    python scripts/import_graph.py --verbose  # every cycle, upward and lazy import

An import is an edge from the importing module to the module it names
(``from granwaves.analysis import pipeline`` names ``granwaves.analysis.pipeline``);
imports under ``if TYPE_CHECKING:`` are not edges (they never run), but their cycles are
counted apart (a reader follows them all the same). A package's
``__init__`` is the module of the package's own name. Lazy imports are those inside a
function body; each should carry a comment saying which start-up cost it saves.

The layering, lowest first (a module may import only its own layer or lower ones; the
first matching prefix decides, so the more specific prefix comes first):

====  ==========================================================================
 0    the package root ``granwaves``, errors, _version, stats, templates
 1    theory, gas, geometry, contact, material_law   (the paper's laws and objects)
 2    scenario, timestep, limits, overlaps, rundir, integrity, pour
 3    deck, dem, packing, fields, fields_mean, dumpbins, bins_follower, plot_axes, plot
 4    engines                                        (LAMMPS, numpy)
 5    liggghts, runner, bundle                       (running a scenario)
 6    analysis, validate, coarse, export
 7    sweep
 8    calibrate, report
 9    api_analysis, api
10    commands, cli, docsgen, __main__
====  ==========================================================================
"""

from __future__ import annotations

import argparse
import ast
import sys
from dataclasses import dataclass, field
from pathlib import Path

PACKAGE = "granwaves"
MAX_LINES = 500

#: module-name prefix (below ``granwaves.``) -> layer; the first match decides
LAYERS: tuple[tuple[str, int], ...] = (
    ("errors", 0),
    ("_version", 0),
    ("stats", 0),
    ("templates", 0),
    ("theory", 1),
    ("gas", 1),
    ("geometry", 1),
    ("contact", 1),
    ("normal_law", 1),
    ("material_law", 1),
    ("scenario", 2),
    ("model", 2),
    ("timestep", 2),
    ("limits", 2),
    ("overlaps", 2),
    ("rundir", 2),
    ("checkpoint", 2),
    ("integrity", 2),
    ("pour", 2),
    ("deck", 3),
    ("dem", 3),
    ("packing", 3),
    ("fields", 3),
    ("binsfile", 3),
    ("fields_mean", 3),
    ("dumpbins", 3),
    ("bins_follower", 3),
    ("plot_axes", 3),
    ("plot", 3),
    ("engines", 4),
    ("liggghts", 5),
    ("runner", 5),
    ("bundle", 5),
    ("collection", 5),
    ("analysis", 6),
    ("validate", 6),
    ("coarse", 6),
    ("export", 6),
    ("sweep", 7),
    ("calibrate", 8),
    ("report", 8),
    ("api_analysis", 9),
    ("api", 9),
    ("commands", 10),
    ("cli", 10),
    ("docsgen", 10),
    ("__main__", 10),
)


@dataclass
class Graph:
    """Modules (dotted name -> file) and internal imports (importer -> imported)."""

    files: dict[str, Path]
    edges: dict[str, set[str]] = field(default_factory=dict)
    typing_edges: dict[str, set[str]] = field(default_factory=dict)  # under TYPE_CHECKING
    lazy: list[tuple[str, str, int]] = field(default_factory=list)
    n_imports: int = 0

    def lines(self, module: str) -> int:
        return len(self.files[module].read_text().splitlines())


def layer_of(module: str) -> int:
    """The layer of ``module`` (the package root is layer 0)."""
    if module == PACKAGE:
        return 0
    rest = module[len(PACKAGE) + 1 :]
    for prefix, layer in LAYERS:
        if rest == prefix or rest.startswith(prefix + "."):
            return layer
    raise KeyError(f"{module} has no layer: add it to LAYERS in {__file__}")


def discover(root: Path) -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the package at ``root``."""
    files = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        files[".".join(parts)] = path
    return files


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _targets(node: ast.Import | ast.ImportFrom, module: str, files: dict) -> list[str]:
    """The internal modules one import statement names."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        base = node.module or ""
        if node.level:
            is_package = files[module].name == "__init__.py"
            anchor = module.split(".")
            anchor = anchor if is_package else anchor[:-1]
            anchor = anchor[: len(anchor) - (node.level - 1)]
            base = ".".join([*anchor, base] if base else anchor)
        names = []
        for alias in node.names:
            sub = f"{base}.{alias.name}"
            names.append(sub if sub in files else base)
    found = []
    for name in names:
        while name and name not in files:
            name = name.rpartition(".")[0]
        if name.startswith(PACKAGE) and name != module and name not in found:
            found.append(name)
    return found


def build(root: Path) -> Graph:
    """The graph of the package at ``root`` (its ``__init__.py`` folder)."""
    graph = Graph(discover(root))
    for module, path in graph.files.items():
        graph.edges[module] = set()
        graph.typing_edges[module] = set()
        tree = ast.parse(path.read_text(), filename=str(path))
        _walk(tree.body, module, graph, in_function=False)
    return graph


def _walk(body: list[ast.stmt], module: str, graph: Graph, in_function: bool) -> None:
    for node in body:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.body:
                if isinstance(child, ast.Import | ast.ImportFrom):
                    graph.typing_edges[module].update(_targets(child, module, graph.files))
            _walk(node.orelse, module, graph, in_function)
            continue
        if isinstance(node, ast.Import | ast.ImportFrom):
            for target in _targets(node, module, graph.files):
                graph.n_imports += 1
                graph.edges[module].add(target)
                if in_function:
                    graph.lazy.append((module, target, node.lineno))
            continue
        inner = in_function or isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        for name in ("body", "orelse", "finalbody", "handlers"):
            children = getattr(node, name, None)
            if isinstance(children, list) and children:
                _walk([c for c in children if isinstance(c, ast.AST)], module, graph, inner)
        if isinstance(node, ast.ExceptHandler | ast.Match):
            pass


def cycles(graph: Graph) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph.edges[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    sys.setrecursionlimit(10_000)
    for node in sorted(graph.edges):
        if node not in index:
            visit(node)
    return found


def with_typing(graph: Graph) -> Graph:
    """The graph with the imports under ``if TYPE_CHECKING:`` as edges too."""
    edges = {m: graph.edges[m] | graph.typing_edges.get(m, set()) for m in graph.edges}
    return Graph(graph.files, edges)


def upward(graph: Graph) -> list[tuple[str, str]]:
    """Imports from a module into a module of a higher layer."""
    return sorted(
        (a, b) for a, targets in graph.edges.items() for b in targets if layer_of(b) > layer_of(a)
    )


def layer_count(graph: Graph) -> int:
    """The number of modules on the longest chain of imports (cycles condensed)."""
    component = {m: m for m in graph.edges}
    for members in cycles(graph):
        for m in members:
            component[m] = members[0]
    condensed: dict[str, set[str]] = {c: set() for c in set(component.values())}
    for a, targets in graph.edges.items():
        for b in targets:
            if component[a] != component[b]:
                condensed[component[a]].add(component[b])
    depth: dict[str, int] = {}

    def height(node: str) -> int:
        if node not in depth:
            depth[node] = 1 + max((height(n) for n in condensed[node]), default=0)
        return depth[node]

    return max(height(n) for n in condensed)


def rooms(graph: Graph) -> Graph:
    """The graph of the top-level modules and subpackages (``granwaves.analysis`` stands
    for all its modules; imports inside one subpackage are dropped)."""

    def room(module: str) -> str:
        return ".".join(module.split(".")[:2])

    coarse = Graph({room(m): graph.files[m] for m in graph.files})
    coarse.edges = {r: set() for r in coarse.files}
    for a, targets in graph.edges.items():
        for b in targets:
            if room(a) != room(b):
                coarse.edges[room(a)].add(room(b))
    return coarse


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, default=Path(__file__).parents[1] / PACKAGE)
    parser.add_argument("--verbose", action="store_true")
    args = parser.parse_args(argv)
    graph = build(args.root)
    found_cycles = cycles(graph)
    found_upward = upward(graph)
    big = sorted((graph.lines(m), m) for m in graph.files if graph.lines(m) > MAX_LINES)
    n_edges = sum(len(t) for t in graph.edges.values())
    print(f"modules:          {len(graph.files)}")
    print(f"internal imports: {n_edges} module pairs ({graph.n_imports} import statements)")
    print(f"cycles:           {len(found_cycles)}")
    for members in found_cycles:
        print("   ", " <-> ".join(members))
    typing_cycles = cycles(with_typing(graph))
    print(f"cycles counting the imports under TYPE_CHECKING: {len(typing_cycles)}")
    for members in typing_cycles:
        print("   ", " <-> ".join(members))
    print(f"upward imports:   {len(found_upward)}")
    for a, b in found_upward:
        print(f"    {a} (layer {layer_of(a)}) -> {b} (layer {layer_of(b)})")
    packages = rooms(graph)
    room_cycles = cycles(packages)
    print(
        f"layers:           {layer_count(packages)} over {len(packages.files)} top-level modules "
        f"and subpackages ({layer_count(graph)} over the {len(graph.files)} modules)"
    )
    print(f"cycles between top-level modules and subpackages: {len(room_cycles)}")
    for members in room_cycles:
        print("   ", " <-> ".join(members))
    print(f"modules > {MAX_LINES} lines: {len(big)}")
    for lines, m in big:
        print(f"    {m}: {lines}")
    share = len(graph.lazy) / max(graph.n_imports, 1)
    print(f"lazy imports:     {len(graph.lazy)} of {graph.n_imports} ({share:.0%})")
    if args.verbose:
        for module, target, line in graph.lazy:
            print(f"    {graph.files[module]}:{line}: {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
