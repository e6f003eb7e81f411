"""``fix ave/spatial`` output (``bins.spatial``) -> ``bins.chunk`` (``fix ave/chunk`` text).

LIGGGHTS 3.8 has no ``ave/chunk``; its ``ave/spatial`` file has one header line
``step nbins`` per sample and rows ``bin coord count vy wall_fy mass`` (per-atom
means), with bins covering the whole box. The conversion keeps the bins whose
centre lies in [0, L) and writes the LAMMPS layout (``step nbins total`` + rows),
so :func:`granwaves.binsfile.fields_from_chunks` reads both engines alike.
"""

from __future__ import annotations

from pathlib import Path

from granwaves.errors import RunFailed
from granwaves.rundir import atomic_write_text

SPATIAL_FILE = "bins.spatial"


def spatial_to_chunk(src: str | Path, dst: str | Path, length: float, nbins: int) -> int:
    """Convert; returns the number of samples. RunFailed if a sample lacks bins."""
    out = [
        "# converted by granwaves from LIGGGHTS fix ave/spatial (bins.spatial)",
        "# Timestep Number-of-chunks Total-count",
        "# Chunk Coord1 Ncount vy v_wall_fy mass",
    ]
    samples = 0
    block: list[list[str]] = []
    step = None

    def flush() -> None:
        nonlocal samples
        if step is None:
            return
        kept = [r for r in block if 0.0 <= float(r[1]) < length][:nbins]
        if len(kept) != nbins:
            raise RunFailed(f"{src}: step {step} has {len(kept)} bins in [0, L), want {nbins}")
        total = sum(round(float(r[2])) for r in kept)
        out.append(f"{step} {nbins} {total}")
        out.extend(f"{i + 1} {' '.join(r[1:])}" for i, r in enumerate(kept))
        samples += 1

    with open(src) as fh:
        for line in fh:
            if line.startswith("#") or not line.strip():
                continue
            parts = line.split()
            if len(parts) == 2:
                flush()
                step, block = int(parts[0]), []
            else:
                block.append(parts)
    flush()
    atomic_write_text(Path(dst), "\n".join(out) + "\n")
    return samples
