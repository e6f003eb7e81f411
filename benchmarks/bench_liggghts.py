"""LIGGGHTS against LAMMPS on the same scenarios, timed side by side in one run.

    python benchmarks/bench_liggghts.py [--steps 2000] [--repeats 3]

Scenarios: the paper's tube (N = 225, L = 15) on 1 rank, given 100x the steps, and
the long tube (N = 22 500, L = 1500, the paper's density) on 1 and 2 ranks. Both
codes run the deck granwaves renders for them (lammps_templates/ and
liggghts_templates/: the same data file, bins every 100 steps, no dump) with
dt = 3.5e-5 (as benchmarks/bench_mpi.py). Timings are each code's own "Loop time"
(set-up excluded), alternating codes, median of the repeats. LAMMPS runs with the
venv's lmp / mpiexec (MPICH), LIGGGHTS with Debian's binary and Open MPI's mpirun.
Prints the times and the ratios LAMMPS time / LIGGGHTS time (> 1: LIGGGHTS faster).
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from granwaves.deck import build_deck
from granwaves.liggghts.deck import render_liggghts_deck
from granwaves.liggghts.engine import liggghts_binary, mpirun_binary
from granwaves.model import ScenarioModel
from granwaves.packing import make_packing
from granwaves.runner import prepare
from granwaves.scenario import load

BIN = Path(sys.executable).parent
SCENARIOS = {
    "paper": ["run.dt=3.5e-5", "run.dump=false"],
    "long": [
        "run.dt=3.5e-5",
        "run.dump=false",
        "geometry.length=1500",
        "particles.count=22500",
    ],
}


def write_decks(tmp: Path, name: str, sets: list[str]) -> dict[str, Path]:
    spec = load(None, sets)
    prepared = prepare(spec, "lammps")
    deck = build_deck(prepared.scenario, prepared.packing)
    lmp_dir, lig_dir = tmp / f"{name}_lammps", tmp / f"{name}_liggghts"
    for d in (lmp_dir, lig_dir):
        d.mkdir()
    deck.write(lmp_dir)
    render_liggghts_deck(
        ScenarioModel.from_spec(spec), make_packing(ScenarioModel.from_spec(spec))
    ).write(lig_dir)
    return {"lammps": lmp_dir, "liggghts": lig_dir}


def loop_time(code: str, run_dir: Path, ranks: int, steps: int) -> float:
    if code == "lammps":
        cmd = [str(BIN / "lmp"), "-in", "deck.lmp", "-screen", "none"]
        launcher = [str(BIN / "mpiexec"), "-n", str(ranks)]
    else:
        cmd = [liggghts_binary(), "-in", "deck.lmp", "-echo", "none", "-screen", "none"]
        launcher = [mpirun_binary(), "--allow-run-as-root", "-np", str(ranks)]
    cmd += ["-log", "log.lammps", "-var", "steps", str(steps), "-var", "dump_every", "0"]
    if ranks > 1:
        cmd = launcher + cmd
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    subprocess.run(cmd, cwd=run_dir, check=True, env=env, capture_output=True)
    text = (run_dir / "log.lammps").read_text()
    return float(re.findall(r"Loop time of ([0-9.eE+-]+)", text)[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="steps of the long tube")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    cases = [("paper", 1, 100 * args.steps), ("long", 1, args.steps), ("long", 2, args.steps)]
    times: dict[tuple[str, int, str], list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        dirs = {name: write_decks(Path(tmp), name, sets) for name, sets in SCENARIOS.items()}
        for rep in range(args.repeats):
            order = ("lammps", "liggghts") if rep % 2 == 0 else ("liggghts", "lammps")
            for name, ranks, steps in cases:
                for code in order:
                    t = loop_time(code, dirs[name][code], ranks, steps)
                    times.setdefault((name, ranks, code), []).append(t)
    print(f"loop time, median of {args.repeats} alternating runs")
    for name, ranks, steps in cases:
        med = {c: statistics.median(times[(name, ranks, c)]) for c in ("lammps", "liggghts")}
        label = "N=225, L=15   " if name == "paper" else "N=22500, L=1500"
        print(
            f"  {label} np={ranks} {steps:>7} steps: lammps {med['lammps']:7.3f} s, "
            f"liggghts {med['liggghts']:7.3f} s -> lammps/liggghts = "
            f"{med['lammps'] / med['liggghts']:.2f}x"
        )


if __name__ == "__main__":
    main()
