"""The 3-d pipe of 10^5 spheres (issue 25, item 8), timed side by side in one run.

    python benchmarks/bench_pipe3d.py [--steps 500] [--repeats 3] [--work DIR]

The pipe: D = 2 cm, d = 1 mm (D/d = 20), L = 48 cm periodic along y, 100 000 spheres
on a simple cubic lattice of spacing 1.05 d inside the cylinder (solid fraction 0.40),
radii 5 % uniform, random velocities of 20 cm/s (so collisions start at once),
pipe_raafat.toml's frictional contact law (kn = 1e7, mu = 0.3, Coulomb-capped spring),
dt = 3e-6 s, bins every 100 steps. Legs, each ``--steps`` steps, all from the same
particles.data:

* granwaves' deck (``lmp -in deck.lmp``) on np = 1 and np = 2 (target >= 1.8x);
* benchmarks/hand_pipe.lmp, an expert's deck of the same pipe (no bins, no overlap
  record) on np = 1 and 2 (target: granwaves >= 0.95x of it);
* benchmarks/hand_pipe_liggghts.lmp, the same pipe in LIGGGHTS 3.8 (a primitive
  ycylinder wall, hertz/stiffness) on np = 1 and 2.

Timings are each code's own "Loop time" (set-up excluded); every round runs every leg
once in turn, and ratios are the median of the rounds' paired ratios with a bootstrap
95 % interval (benchmarks/side_by_side.py). np = 2 needs both cores: on the shared
machine run the whole script under ``gwslot gwslot`` so no other job shares them.
The last round's LAMMPS timing breakdown (Pair, Neigh, Comm, Modify, Output, Other)
is printed for each LAMMPS leg.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from side_by_side import paired_median, print_medians

from granwaves.deck import build_deck
from granwaves.liggghts.engine import liggghts_binary, mpirun_binary
from granwaves.runner import prepare
from granwaves.scenario import load

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent
DIAMETER, LENGTH, RADIUS, SPACING, COUNT = 2.0, 48.0, 0.05, 1.05 * 0.1, 100_000
SETS = [
    f"geometry.length={LENGTH}",
    f"geometry.width={DIAMETER}",
    f"particles.count={COUNT}",
    "particles.init=file",
    "run.dt_from_contact=false",
    "run.dt=3e-6",
    "run.steps=1000",
    "run.sample_every=100",
    "run.dump=false",
]
SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Output", "Other")


def lattice_start(path: Path, seed: int = 1) -> None:
    """``init = "file"``: spheres on a simple cubic lattice of SPACING in the cylinder,
    radii RADIUS (1 +- 5 %) uniform, Gaussian velocities of 20 cm/s per component."""
    rng = np.random.default_rng(seed)
    c, reach = 0.5 * DIAMETER, 0.5 * DIAMETER - 0.6 * SPACING
    k = np.arange(-int(reach / SPACING), int(reach / SPACING) + 1) * SPACING
    dx, dz = (a.ravel() for a in np.meshgrid(k, k))
    keep = np.hypot(dx, dz) <= reach
    layer = np.column_stack([c + dx[keep], c + dz[keep]])
    layers = int(np.ceil(COUNT / len(layer)))
    if layers * SPACING > LENGTH:
        raise SystemExit(f"{COUNT} spheres need {layers} layers: more than L = {LENGTH}")
    y = (np.arange(layers) + 0.5) * SPACING
    xyz = np.column_stack(
        [np.tile(layer[:, 0], layers), np.repeat(y, len(layer)), np.tile(layer[:, 1], layers)]
    )[:COUNT]
    v = rng.normal(0.0, 20.0, size=(COUNT, 3))
    r = RADIUS * (1.0 + 0.05 * (2.0 * rng.random(COUNT) - 1.0))
    head = "x,y,z,vx,vy,vz,radius"
    np.savetxt(path, np.column_stack([xyz, v, r]), delimiter=",", header=head, comments="")


def write_decks(work: Path) -> dict[str, Path]:
    """granwaves' deck, the hand decks and their data files in ``work`` (kept: a second
    call reuses them)."""
    dirs = {name: work / name for name in ("granwaves", "hand", "liggghts")}
    if all((d / "particles.data").exists() for d in dirs.values()):
        return dirs
    for d in dirs.values():
        d.mkdir(parents=True, exist_ok=True)
    start = work / "start.csv"
    lattice_start(start)
    spec = load(
        HERE.parent / "workflows" / "pipe_raafat.toml", [*SETS, f"particles.init_file={start}"]
    )
    prepared = prepare(spec, "lammps")
    build_deck(prepared.scenario, prepared.packing).write(dirs["granwaves"])
    data = (dirs["granwaves"] / "particles.data").read_text()
    (dirs["hand"] / "particles.data").write_text(data)
    shutil.copy(HERE / "hand_pipe.lmp", dirs["hand"] / "deck.lmp")
    lig = data.replace("\n1 atom types\n", "\n2 atom types\n", 1)
    (dirs["liggghts"] / "particles_liggghts.data").write_text(lig)
    shutil.copy(HERE / "hand_pipe_liggghts.lmp", dirs["liggghts"] / "deck.lmp")
    (dirs["liggghts"] / "particles.data").write_text("")  # the marker of a finished set-up
    return dirs


def run_leg(code: str, run_dir: Path, ranks: int, steps: int) -> tuple[float, dict, float]:
    """(loop time, the timing breakdown in % of it, the final kinetic energy)."""
    if code == "liggghts":
        cmd = [liggghts_binary(), "-in", "deck.lmp", "-echo", "none"]
        launcher = [mpirun_binary(), "--allow-run-as-root", "-np", str(ranks)]
    else:
        cmd = [str(BIN / "lmp"), "-in", "deck.lmp"]
        launcher = [str(BIN / "mpiexec"), "-n", str(ranks)]
    cmd += ["-screen", "none", "-log", "log.lammps", "-var", "steps", str(steps)]
    if code == "granwaves":
        cmd += ["-var", "dump_every", "0"]
    if ranks > 1:
        cmd = launcher + cmd
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    subprocess.run(cmd, cwd=run_dir, check=True, env=env, capture_output=True)
    text = (run_dir / "log.lammps").read_text()
    loop = float(re.findall(r"Loop time of ([0-9.eE+-]+)", text)[-1])
    shares = {
        s: float(m.group(1))
        for s in SECTIONS
        if (m := re.search(rf"^{s}\s*\|.*\|\s*([0-9.]+)\s*$", text, re.M))
    }
    thermo = re.findall(rf"^\s+{steps}\s+{COUNT}\s+([0-9.eE+-]+)", text, re.M)
    return loop, shares, float(thermo[-1]) if thermo else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--work", type=Path, default=Path("bench_pipe3d_work"))
    ap.add_argument("--no-liggghts", action="store_true")
    args = ap.parse_args()
    dirs = write_decks(args.work.resolve())
    codes = ("granwaves", "hand") + (() if args.no_liggghts else ("liggghts",))
    legs = [(code, ranks) for code in codes for ranks in (1, 2)]
    times: dict[str, list[float]] = {f"{c} np={n}": [] for c, n in legs}
    shares, ke = {}, {}
    for _ in range(args.repeats):
        for code, ranks in legs:
            t, s, e = run_leg(code, dirs[code], ranks, args.steps)
            times[f"{code} np={ranks}"].append(t)
            shares[f"{code} np={ranks}"], ke[f"{code} np={ranks}"] = s, e
    title = f"loop time of {args.steps} steps, {COUNT} spheres, {args.repeats} rounds"
    print_medians(times, title)

    def ratio(label: str, a: str, b: str) -> None:
        m, lo, hi = paired_median(times[a], times[b])
        print(f"{label:<46} {m:6.3f}x  (95 % [{lo:.3f}, {hi:.3f}])")

    ratio("np=2 speed-up, granwaves' deck", "granwaves np=1", "granwaves np=2")
    ratio("np=2 speed-up, hand-tuned deck", "hand np=1", "hand np=2")
    for n in (1, 2):
        ratio(f"granwaves speed / hand-tuned speed, np={n}", f"hand np={n}", f"granwaves np={n}")
        if not args.no_liggghts:
            ratio(
                f"LAMMPS (hand) speed / LIGGGHTS speed, np={n}", f"liggghts np={n}", f"hand np={n}"
            )
    print("timing breakdown of the last round (% of the loop time):")
    for leg, s in shares.items():
        parts = ", ".join(f"{k} {v:.1f}" for k, v in s.items())
        print(f"  {leg:<16} {parts}   final KE {ke[leg]:.6g} erg")


if __name__ == "__main__":
    main()
