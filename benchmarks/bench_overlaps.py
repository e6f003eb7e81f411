"""What recording the largest overlaps every step costs (issue 21, granwaves.overlaps).

The paper's frictional tube (workflows/mu_wp_regimes.toml's settings, 50 000 steps, no
dump) rendered once; the same deck without its "largest contact forces" block beside
it. Both run with plain ``lmp`` in turn (benchmarks/side_by_side.py), and the ratio of
LAMMPS's own loop times is printed, paired round by round.

    gwslot .venv/bin/python benchmarks/bench_overlaps.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

BLOCK = re.compile(r"# ---- the largest contact forces.*?(?=# ---- trajectory)", re.S)


def loop_time(lmp: str, deck: str, cwd: Path) -> float:
    log = cwd / "bench.log"
    subprocess.run(
        [lmp, "-in", deck, "-log", str(log), "-screen", "none", "-nocite"], cwd=cwd, check=True
    )
    return float(re.search(r"^Loop time of ([0-9.eE+-]+)", log.read_text(), re.M).group(1))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    bindir = Path(sys.executable).parent
    lmp = str(bindir / "lmp")
    decks = {"every step": "every.lmp", "once per sample": "sample.lmp", "without": "plain.lmp"}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        sets = ["contact.mu=0.5", "contact.gamma_t=0.0", "wall.gamma_t=0.0", "wall.mu=0.5"]
        sets += ["run.steps=50000", "run.dump=false"]
        for name, every in (("every.lmp", "1"), ("sample.lmp", "0")):
            cmd = [str(bindir / "granwaves"), "deck", str(ROOT / "workflows/tube.toml")]
            cmd += ["-o", str(out / every), "--set", f"run.overlap_every={every}"]
            cmd += [a for s in sets for a in ("--set", s)]
            subprocess.run(cmd, check=True, capture_output=True)
            (out / name).write_text((out / every / "deck.lmp").read_text())
            (out / "particles.data").write_text((out / every / "particles.data").read_text())
        deck = (out / "every.lmp").read_text()
        plain = BLOCK.sub("", deck)
        assert plain != deck, "deck.lmp has no overlap block"
        (out / "plain.lmp").write_text(plain)
        times: dict[str, list[float]] = {k: [] for k in decks}
        for _ in range(args.repeats):
            for k, name in decks.items():
                times[k].append(loop_time(lmp, name, out))
    for k, v in times.items():
        runs = ", ".join(f"{t:.2f}" for t in v)
        print(f"{k:<16} median loop {statistics.median(v):.3f} s  ({runs})")
    for k in ("every step", "once per sample"):
        ratios = [a / b for a, b in zip(times[k], times["without"], strict=True)]
        print(
            f"{k} / without (paired, median): {statistics.median(ratios):.3f}  "
            f"(range {min(ratios):.3f} - {max(ratios):.3f})"
        )


if __name__ == "__main__":
    main()
