"""Why one-rank runs go to a worker process without numpy (granwaves/engines/lammps_worker.py).

numpy's wheels bring OpenBLAS -> libgfortran -> libquadmath, whose constructor registers
printf handlers (``%Q``); glibc then formats every printf through its slow path, and
LAMMPS writes its dump with fprintf. Printed: LAMMPS's own loop time (the sum of the
log's "Loop time" lines: the integration and its output, no start-up) for the paper's
tube deck, 100 000 steps, run in-process by the ``lammps`` module

  after ``import numpy``         : as an in-process run in granwaves would be,
  without numpy                  : as the worker runs it,

each divided by the loop time of ``lmp -in deck.lmp`` run beside it, and the one by
the other (medians of the paired ratios, bootstrap 95% intervals); then the same
without the dump (``-var dump_every 0``), where the two must agree.

    python benchmarks/bench_printf.py [--steps 100000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from side_by_side import paired_median

HERE = Path(__file__).resolve().parent
#: one OpenBLAS thread, as ``granwaves`` sets it (its default pool, one thread per core,
#: slows a LAMMPS beside it on its own, with or without a dump)
ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
BIN = Path(sys.executable).parent

IN_PROCESS = """
import sys
if sys.argv[1] == "numpy":
    import numpy  # noqa: F401  (its libraries: OpenBLAS, libgfortran, libquadmath)
from granwaves.engines.lammps_libs import load_libraries
load_libraries()
import lammps
lmp = lammps.lammps(cmdargs=["-log", sys.argv[2], "-screen", "none", "-nocite", *sys.argv[3:]])
lmp.file("deck.lmp")
lmp.close()
"""


def loop_time(log: Path) -> float:
    return sum(float(ln.split()[3]) for ln in log.read_text().splitlines() if ln.startswith("Loop"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    spec = str(HERE.parent / "workflows" / "tube.toml")
    with tempfile.TemporaryDirectory() as tmp:
        deck = Path(tmp)
        subprocess.run(
            [str(BIN / "granwaves"), "deck", spec, "-o", tmp, "--set", f"run.steps={args.steps}"],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for label, extra in (
            ("dump every 100 steps", []),
            ("no dump", ["-var", "dump_every", "0"]),
        ):
            loops: dict[str, list[float]] = {"lmp": [], "numpy": [], "plain": []}
            for _ in range(args.repeats):
                for name in loops:
                    log = deck / f"{name}.log"
                    if name == "lmp":
                        cmd = [str(BIN / "lmp"), "-in", "deck.lmp", "-screen", "none"]
                        cmd += ["-log", str(log), *extra]
                    else:
                        cmd = [sys.executable, "-c", IN_PROCESS, name, str(log), *extra]
                    subprocess.run(cmd, cwd=deck, env=ENV, check=True, stdout=subprocess.DEVNULL)
                    loops[name].append(loop_time(log))
            print(f"paper's tube N=225, {args.steps} steps, {label}, {args.repeats} rounds")
            print(f"  lmp loop time (median)  {sorted(loops['lmp'])[args.repeats // 2]:.3f} s")
            for name, what in (("numpy", "after import numpy"), ("plain", "without numpy")):
                ratio, lo, hi = paired_median(loops[name], loops["lmp"])
                print(f"  in-process, {what:<19}/ lmp : {ratio:.3f} ({lo:.3f} ... {hi:.3f})")
            ratio, lo, hi = paired_median(loops["numpy"], loops["plain"])
            print(f"  after import numpy / without numpy   : {ratio:.3f} ({lo:.3f} ... {hi:.3f})")


if __name__ == "__main__":
    main()
