"""Start-up costs of imports, side by side in one run (issue 22, item 6: "lazy imports
only where a measured start-up cost needs them").

Each number comes from fresh interpreters (``python -X importtime``: the self time of
every module a statement imports for the first time), the minimum over ``--repeats``:

  heavy modules       : ``import X`` alone (numpy, scipy.*, matplotlib.pyplot,
                        MDAnalysis, lammps, xarray, pandas, ...), in ms;
  granwaves --help    : the console script's wall time against a bare ``python -c
                        pass`` (ratio), and the imports behind it;
  --lazy              : every import inside a function of granwaves/ (the module's
                        file:line, what it imports), with what moving it to the top
                        of its module would add to that module's import: the self
                        times of the modules it imports that the module does not
                        import already (0: nothing measurable). These are the numbers
                        the ``# lazy:`` comments quote.

  --against DIR       : ``python -m granwaves --help`` with this checkout's package
                        against DIR's (e.g. ``git archive main | tar -x -C DIR``),
                        alternating, the median of the paired ratios.

    python benchmarks/bench_imports.py [--repeats 5] [--lazy] [--against DIR] [--json FILE]
"""

from __future__ import annotations

import argparse
import ast
import functools
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent

HEAVY = (
    "numpy",
    "scipy.signal",
    "scipy.optimize",
    "scipy.integrate",
    "scipy.spatial",
    "scipy.stats",
    "scipy.interpolate",
    "scipy.ndimage",
    "matplotlib",
    "matplotlib.pyplot",
    "PIL.Image",
    "MDAnalysis",
    "lammps",
    "xarray",
    "pandas",
    "skimage.measure",
    "ruptures",
    "tqdm",
    "tomli_w",
    "granwaves",
    "granwaves.cli",
    "granwaves.analysis.pipeline",
    "granwaves.report.build",
)


@functools.cache
def import_times(code: str, repeats: int) -> dict[str, float]:
    """module -> self time (ms) of each module imported by an interpreter running
    ``code``, min over ``repeats`` fresh interpreters (``-X importtime``; the start-up's
    own modules included: compare with ``code = "pass"``)."""
    best: dict[str, float] = {}
    for _ in range(repeats):
        done = subprocess.run(
            [sys.executable, "-X", "importtime", "-c", code],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        if done.returncode != 0:
            raise SystemExit(f"{code!r} failed:\n{done.stderr[-2000:]}")
        seen: dict[str, float] = {}
        for line in done.stderr.splitlines():
            if not line.startswith("import time:") or "self [us]" in line:
                continue
            self_us, _, name = line[len("import time:") :].split("|")
            seen[name.strip()] = int(self_us) / 1000.0
        for name, ms in seen.items():
            best[name] = min(best.get(name, ms), ms)
    return best


def added_cost(module: str, statement: str, repeats: int) -> float:
    """ms that ``statement`` (an import) adds after ``import module``: the self times of
    the modules it imports first (0 when the module imports all of them already)."""
    before = import_times(f"import {module}", repeats)
    both = import_times(f"import {module}; {statement}", repeats)
    return sum(ms for name, ms in both.items() if name not in before)


def wall(argv: list[str], repeats: int) -> float:
    """Minimum wall time (s) of a command over ``repeats``."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(argv, capture_output=True, check=True, cwd=ROOT)
        times.append(time.perf_counter() - t0)
    return min(times)


def help_pairs(other: Path, n: int) -> tuple[list[float], list[float]]:
    """``python -m granwaves --help`` timed n times with this checkout's package and with
    ``other``'s, alternating (s)."""
    here, there = [], []
    for _ in range(n):
        for path, times in ((ROOT, here), (other, there)):
            env = dict(os.environ, PYTHONPATH=str(path))
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "granwaves", "--help"],
                env=env,
                capture_output=True,
                check=True,
            )
            times.append(time.perf_counter() - t0)
    return here, there


def function_imports(root: Path = ROOT / "granwaves") -> list[tuple[str, int, str, str]]:
    """(file, line, module, statement) for every import inside a function of the package
    (``statement``: the import with a relative module made absolute)."""
    found = []
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        package = parts[:-1]
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        tree = ast.parse(path.read_text())
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for node in ast.walk(fn):
                if not isinstance(node, ast.Import | ast.ImportFrom):
                    continue
                line = node.lineno
                if isinstance(node, ast.ImportFrom) and node.level:
                    anchor = package[: len(package) - (node.level - 1)]
                    base = ".".join([*anchor, node.module] if node.module else anchor)
                    node = ast.ImportFrom(module=base, names=node.names, level=0)
                found.append((str(path.relative_to(ROOT)), line, module, ast.unparse(node)))
    return sorted(set(found))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--lazy", action="store_true", help="also every function-level import")
    p.add_argument("--against", help="a checkout to time `granwaves --help` against")
    p.add_argument("--json", help="write the numbers to this file")
    args = p.parse_args(argv)
    out: dict = {"repeats": args.repeats, "heavy_ms": {}, "lazy": []}

    print(f"import alone (ms; min of {args.repeats} fresh interpreters, -X importtime)")
    start = import_times("pass", args.repeats)  # the interpreter's own start-up modules
    for name in HEAVY:
        got = import_times(f"import {name}", args.repeats)
        ms = sum(v for m, v in got.items() if m not in start)
        out["heavy_ms"][name] = ms
        print(f"  {name:32s} {ms:8.1f}")

    exe = BIN / "granwaves"
    gw = [str(exe)] if exe.exists() else [sys.executable, "-m", "granwaves"]
    bare = wall([sys.executable, "-c", "pass"], args.repeats)
    helped = wall([*gw, "--help"], args.repeats)
    waves_help = wall([*gw, "waves", "--help"], args.repeats)
    out.update(python_s=bare, help_s=helped, waves_help_s=waves_help)
    print(f"\nwall time (s; min of {args.repeats})")
    print(f"  python -c pass            {bare:.3f}")
    print(f"  granwaves --help          {helped:.3f}  ({helped / bare:.2f} x python)")
    print(f"  granwaves waves --help    {waves_help:.3f}  ({waves_help / bare:.2f} x python)")

    if args.against:
        mine, theirs = help_pairs(Path(args.against), 3 * args.repeats)
        ratio = statistics.median(a / b for a, b in zip(mine, theirs, strict=True))
        out.update(help_here_s=mine, help_against_s=theirs, help_ratio=ratio)
        print(
            f"  granwaves --help, here / {args.against}: {ratio:.3f} (median of "
            f"{len(mine)} alternating pairs; min {min(mine):.4f} s vs {min(theirs):.4f} s)"
        )

    if args.lazy:
        print("\nfunction-level imports: ms added to their module's import if moved to its top")
        pairs: dict[tuple[str, str], float] = {}
        for file, line, module, statement in function_imports():
            if (module, statement) not in pairs:
                pairs[module, statement] = added_cost(module, statement, args.repeats)
            ms = pairs[module, statement]
            row = {"file": file, "line": line, "statement": statement, "added_ms": ms}
            out["lazy"].append(row)
            print(f"  {file}:{line:<5d} {ms:8.1f}  {statement}")
        costs = [row["added_ms"] for row in out["lazy"]]
        print(f"  {len(costs)} imports; median {statistics.median(costs):.1f} ms")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
