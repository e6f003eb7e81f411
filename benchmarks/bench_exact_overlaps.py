"""What the exact overlap record costs (run.overlap_record = "exact",
granwaves.engines.exact_overlaps), against the deck's bound alone.

Two columns of the regime map (workflows/regime_map_*.toml's settings, 20 000 steps, no
dump): the spaced start at mu_wp = 0.5 (a free fall: few contacts) and the settled start at
mu_wp = 1.2 (a static column: every disc touching). Each runs with ``granwaves run`` in
turn, once with the exact record and once without (both with the bound once per sample),
and the ratio of the engine's loop times (the manifests' ``wall_s``) is printed, paired
round by round. The settled column is settled once, before the rounds (its cache).

    gwslot .venv/bin/python benchmarks/bench_exact_overlaps.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

COMMON = ["contact.mu=0.5", "contact.gamma_t=0.0", "wall.gamma_t=0.0", "run.steps=20000"]
COMMON += ["run.dump=false", "run.overlap_every=0"]
CASES = {
    "free fall (spaced, mu_wp 0.5)": ["wall.mu=0.5"],
    "static (settled, mu_wp 1.2)": ["wall.mu=1.2", 'particles.init="settled"'],
}


def loop_time(out: Path, sets: list[str]) -> float:
    cmd = [sys.executable, "-m", "granwaves", "run", str(ROOT / "workflows/tube.toml")]
    cmd += ["-o", str(out), "--no-plot", "--overwrite"]
    cmd += [a for s in COMMON + sets for a in ("--set", s)]
    subprocess.run(cmd, check=True, capture_output=True)
    return float(json.loads((out / "manifest.json").read_text())["wall_s"])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for name, sets in CASES.items():
            exact = sets + ['run.overlap_record="exact"']
            loop_time(Path(tmp) / "warm", sets)  # the settling cached, the worker warm
            pairs = []
            for _ in range(args.repeats):
                pairs.append((loop_time(Path(tmp) / "e", exact), loop_time(Path(tmp) / "b", sets)))
            ratios = [e / b for e, b in pairs]
            loops = ", ".join(f"{e:.2f}/{b:.2f}" for e, b in pairs)
            print(
                f"{name}: exact / bound (paired, median) {statistics.median(ratios):.2f} "
                f"(range {min(ratios):.2f} - {max(ratios):.2f}; loop s {loops})"
            )


if __name__ == "__main__":
    main()
