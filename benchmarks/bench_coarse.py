"""What coarse-graining a run costs against the run itself (issue 26: at most 10 %).

The default run (the paper's tube, workflows/tube.toml: 225 discs, 100 000 steps, a dump
frame every 100 steps: 1001 frames) with ``run.dump_stress = true``, run with ``granwaves
run``; then the dump is coarse-grained (:func:`granwaves.coarse.coarse_grain_run`:
the block reader, the kernel sums, the Dataset; default Gaussian, w = 2 diameters,
150 grid points). Printed side by side per round: the engine's loop time (the
manifest's ``wall_s``), the CG time and the time the CG's reader alone takes to read the
dump, and the ratios CG / simulation with and without the reading (median of the rounds);
then MDAnalysis's reader on the same dump (what the CG read through before). Also the
stencil's kernel sum against a dense (grid x discs) numpy sum on the same frames (the
plain-numpy alternative), as a ratio.

    gwslot .venv/bin/python benchmarks/bench_coarse.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def simulate(out: Path) -> float:
    cmd = [str(Path(sys.executable).parent / "granwaves"), "run", str(ROOT / "workflows/tube.toml")]
    cmd += ["-o", str(out), "--no-plot", "--overwrite", "--quiet", "--set", "run.dump_stress=true"]
    subprocess.run(cmd, check=True, capture_output=True)
    return float(json.loads((out / "manifest.json").read_text())["wall_s"])


def coarse_grain(out: Path) -> float:
    from granwaves.coarse import coarse_grain_run

    t0 = time.perf_counter()
    coarse_grain_run(out)
    return time.perf_counter() - t0


def read_only(out: Path) -> float:
    """Seconds the CG's reader takes to read the columns it needs from every frame."""
    from granwaves.coarse.dump import BLOCK_FRAMES
    from granwaves.coarse.dumpread import read_blocks

    columns = ["x", "y", "vx", "vy", "radius", "f_walls[2]", "f_walls[3]"]
    columns += ["c_pair_virial[1]", "c_pair_virial[2]", "c_pair_virial[4]"]
    t0 = time.perf_counter()
    for _ in read_blocks(out / "dump.lammpstrj", columns, BLOCK_FRAMES):
        pass
    return time.perf_counter() - t0


def read_mdanalysis(out: Path) -> float:
    """Seconds MDAnalysis's LAMMPSDUMP reader takes for every frame (the reader before)."""
    from granwaves.dumpbins import open_dump

    t0 = time.perf_counter()
    for ts in open_dump(out / "dump.lammpstrj").trajectory:
        ts.data["radius"]  # noqa: B018
    return time.perf_counter() - t0


def stencil_vs_dense(frames: int = 200) -> tuple[float, float]:
    """Seconds for ``frames`` kernel sums of 225 discs x 14 quantities, stencil vs dense."""
    from granwaves.coarse.axial import AxialGrid, stencil
    from granwaves.coarse.kernels import Gaussian

    rng = np.random.default_rng(1)
    k, grid = Gaussian(0.4), AxialGrid(15.0, 150, True)
    ys = rng.uniform(0, 15, (frames, 225))
    w = rng.normal(size=(225, 14))
    t0 = time.perf_counter()
    a = [stencil(grid, k, y).smear(w) for y in ys]
    t1 = time.perf_counter()
    b = []
    for y in ys:
        s = grid.y[:, None] - y[None, :]
        s -= grid.length * np.round(s / grid.length)  # nearest image
        b.append((k.value(s) @ w).T)
    t2 = time.perf_counter()
    assert np.allclose(a, b)
    return t1 - t0, t2 - t1


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        coarse_grain(Path(simulate(out) and out))  # warm: imports, caches
        rows = [(simulate(out), coarse_grain(out), read_only(out)) for _ in range(args.repeats)]
        mda = read_mdanalysis(out)
    total = [c / s for s, c, _ in rows]
    kernel = [(c - r) / s for s, c, r in rows]
    pairs = ", ".join(f"{s:.2f}/{c:.2f}/{r:.2f}" for s, c, r in rows)
    print(
        f"default run: CG / simulation (median) {statistics.median(total):.3f} (range "
        f"{min(total):.3f} - {max(total):.3f}); without the reading of the dump "
        f"{statistics.median(kernel):.3f} (range {min(kernel):.3f} - {max(kernel):.3f}); "
        f"simulation s / CG s / reading s: {pairs}; MDAnalysis's reader alone: {mda:.2f} s "
        f"({mda / statistics.median(r for _, _, r in rows):.1f} x the CG's reader)"
    )
    st, dense = stencil_vs_dense()
    print(
        f"kernel sums, 200 frames: stencil {st:.3f} s, dense {dense:.3f} s: dense / stencil "
        f"{dense / st:.2f}"
    )


if __name__ == "__main__":
    main()
