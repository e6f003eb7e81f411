"""The refactor's guard: every workflow's base scenario, short, gives the same trajectories.

Each case runs a workflow's base scenario (or a sweep file's base with its ``[set]``
and one point) for a few thousand steps through :func:`granwaves.runner.run_scenario`
with each engine that supports it, and compares the sha256 of the dump's
``id x y vx vy`` text, of ``bins.chunk`` and (open bottom) of ``outflow.dat`` with
hashes recorded on the code before the deck-model refactor (commit bcb86cc). Any change
of the deck LAMMPS runs, of the data file, of the numpy engine's model or of the file
writers changes a hash. ``GRANWAVES_RECORD_HASHES=1`` prints the table instead.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

from granwaves import scenario
from granwaves.runner import run_scenario

WORKFLOWS = Path(__file__).resolve().parent.parent / "workflows"

#: name -> (workflow file, --set assignments); every case dumps every sample.
CASES: dict[str, tuple[str, list[str]]] = {
    # the paper's tube (tube.toml; base of fig_dtube, table_vdense, ...)
    "tube": ("tube.toml", ["run.steps=1500", "run.sample_every=500"]),
    # the frictional tube (fig_mdstube / mu_wp_regimes [set])
    "friction_tube": (
        "tube.toml",
        [
            "contact.mu=0.5",
            "contact.gamma_t=0.0",
            "wall.mu=0.9",
            "wall.gamma_t=0.0",
            "run.steps=1500",
            "run.sample_every=500",
        ],
    ),
    # radius classes (run.radius_classes = 3) on the tube
    "classes_tube": (
        "tube.toml",
        ["run.radius_classes=3", "run.steps=1500", "run.sample_every=500"],
    ),
    # the lattice start in a periodic hopper at theta = 0 (fig_mdhop's first point)
    "lattice_hopper0": (
        "hopper.toml",
        [
            "geometry.half_angle_deg=0.0",
            "particles.count=370",
            "run.steps=1000",
            "run.sample_every=500",
        ],
    ),
    # the paper's periodic hopper with its lid (hopper.toml; base of table_vhop, fig_dhopper)
    "hopper": ("hopper.toml", ["run.steps=1000", "run.sample_every=500"]),
    # the periodic hopper's lid with radius classes
    "classes_hopper": (
        "hopper.toml",
        ["run.radius_classes=2", "run.steps=1000", "run.sample_every=500"],
    ),
    # the open hopper (open_hopper.toml; base of fig_mdohop)
    "open_hopper": ("open_hopper.toml", ["run.steps=600", "run.sample_every=300"]),
    # open bottom with radius classes and friction (fig_mdohop's (c) point, shortened)
    "classes_open_hopper": (
        "open_hopper.toml",
        [
            "run.radius_classes=2",
            "contact.mu=0.5",
            "contact.gamma_t=0.0",
            "wall.mu=0.5",
            "wall.gamma_t=0.0",
            "run.steps=600",
            "run.sample_every=300",
        ],
    ),
    # rotation (nve/sphere), the lammps engine only
    "rotation_tube": ("tube.toml", ["run.rotation=true", "run.steps=1000", "run.sample_every=500"]),
}

#: the numpy engine: what it supports (no rotation, no lid)
NUMPY_CASES = (
    "tube",
    "friction_tube",
    "classes_tube",
    "lattice_hopper0",
    "open_hopper",
    "classes_open_hopper",
)

#: (case, engine) -> {file: sha256}, recorded at bcb86cc
HASHES: dict[tuple[str, str], dict[str, str]] = {
    ("tube", "lammps"): {
        "dump": "c65e21eced40a327d64af6179fcf0cc414c119b99734fd953b8242ab45b2629f",
        "bins.chunk": "df9ae2d2c5e45bf29597644629c0d0746868b5bde15933a10c6babaa0dc9cf81",
    },
    ("friction_tube", "lammps"): {
        "dump": "f9ecd0bb1bd3dc13a1ad9588ba24d095e94e023f0a705c4cd0946fd2b6e0a145",
        "bins.chunk": "1aa8fd16f65d56b4c58fc353c179abc5eac794e974e7bb81cdccb5492993fbe0",
    },
    ("classes_tube", "lammps"): {
        "dump": "d94d1c621700047ff790a32b4089bb127896017c0fe0aade6b3bb419e46f82d7",
        "bins.chunk": "76122a390b5016f74d0bcd3615fca5ca915abadd5b2a33957fdb094a81ef04fb",
    },
    ("lattice_hopper0", "lammps"): {
        "dump": "27b1630bb8519b936aa2ca3c44e1f24ee0aac2de8c9a4ac4b6a18255bcfa0bf1",
        "bins.chunk": "0b3b07034a05bc0ad13313d249929a2268fc18fd988c3caafae54722c8778e19",
    },
    ("hopper", "lammps"): {
        "dump": "7033fdc9e79dc950d77c3d40a70fe1ac5b0a345808a6b3ad4ac150f83a486178",
        "bins.chunk": "96798b2a0d262266de582674b9e9f91a7ee1e2a69021ac035f3899a8c42bb2b4",
    },
    ("classes_hopper", "lammps"): {
        "dump": "333c90f9a0f15a9d79582b70b113522ad80dd23917eb03b553128d25a9f5e28d",
        "bins.chunk": "acaa736b1484ed144e61a35744ac487fb3d7d62544601f9741e9e417b822ae42",
    },
    ("open_hopper", "lammps"): {
        "dump": "adf75ee7e2e29673a3a31a8b469f5da2b38e0f198e0f2d7c622dc1021e6df0e9",
        "bins.chunk": "9877238d4a92bc0161d90a4a6df8fd5d00da58e2f76ff6faf40ce4285beae0df",
        "outflow.dat": "53084d7795b9a10604826bff408d42145f395af9101e0f4e294f16f881e2c48d",
    },
    ("classes_open_hopper", "lammps"): {
        "dump": "2e61361e2e0f3868648682255b8dcd3dd7ec05a0d6d436adffb6244578389e7a",
        "bins.chunk": "b49900473d1a8226bcdbe41be4e40b9d041fd43ab08b43f52936e3eccbfe4463",
        "outflow.dat": "b1b70d7abfa1c9ef7dc3cb426823e01b311ca75fbd972e130d0a250cf6ec02b3",
    },
    # changed on purpose (session 9): the paper's law's discs rotate with a disc's inertia
    # (fix nve/sphere disc, I = m r^2 / 2), no longer a sphere's 2/5 m r^2
    # (tests/test_rotation_inertia.py)
    ("rotation_tube", "lammps"): {
        "dump": "57e516e36c18839f5c9c27dbffcc7cf738d6c09fa1071e98bb5409b7f1a33750",
        "bins.chunk": "45e3f8b80358e42966bc465c5b41d4a7df41bb61cce0f61c58776b60755d954f",
    },
    ("tube", "numpy"): {
        "dump": "c65e21eced40a327d64af6179fcf0cc414c119b99734fd953b8242ab45b2629f",
        "bins.chunk": "bc8463844e8b09b811155736b2d7b4537936f9f9043bbe4720f1eb16330e8519",
    },
    ("friction_tube", "numpy"): {
        "dump": "f9ecd0bb1bd3dc13a1ad9588ba24d095e94e023f0a705c4cd0946fd2b6e0a145",
        "bins.chunk": "948480dc650d7ee06db2ef3ce12451852e0f5427e0ffce2d1c15ecfe48f0063c",
    },
    ("classes_tube", "numpy"): {
        "dump": "d94d1c621700047ff790a32b4089bb127896017c0fe0aade6b3bb419e46f82d7",
        "bins.chunk": "e3c18c0a02177dcc8f3dc5830ea7423a035ebd5bf843fae157ebd28ce812ad12",
    },
    ("lattice_hopper0", "numpy"): {
        "dump": "27b1630bb8519b936aa2ca3c44e1f24ee0aac2de8c9a4ac4b6a18255bcfa0bf1",
        "bins.chunk": "6f2a1131306df96024a90c80b14842f00e6f5de8699890e23636694bcab174ca",
    },
    ("open_hopper", "numpy"): {
        "dump": "adf75ee7e2e29673a3a31a8b469f5da2b38e0f198e0f2d7c622dc1021e6df0e9",
        "bins.chunk": "cc29053a9662d83d0aad1e2889d31c3a4d595bf6179c3df9995c5f780cf24899",
        "outflow.dat": "53084d7795b9a10604826bff408d42145f395af9101e0f4e294f16f881e2c48d",
    },
    ("classes_open_hopper", "numpy"): {
        "dump": "f005e8e27bdfd502d0fa019896bfcfdd9105a33b46d3224c87ffd2d56dc29698",
        "bins.chunk": "71a7acfef981ed992c00da2aa524dee18a012fe1a2ab21c90cae3c32d755e8d3",
        "outflow.dat": "b1b70d7abfa1c9ef7dc3cb426823e01b311ca75fbd972e130d0a250cf6ec02b3",
    },
}


def _dump_text(path: Path) -> str:
    """The dump's step lines and its ``id x y vx vy`` columns (full text as written)."""
    out = []
    lines = path.read_text().splitlines()
    k = 0
    while k < len(lines):
        assert lines[k] == "ITEM: TIMESTEP"
        step, n = lines[k + 1], int(lines[k + 3])
        names = lines[k + 8].split()[2:]
        cols = [names.index(c) for c in ("id", "x", "y", "vx", "vy")]
        out.append(f"step {step}")
        for ln in lines[k + 9 : k + 9 + n]:
            w = ln.split()
            out.append(" ".join(w[c] for c in cols))
        k += 9 + n
    return "\n".join(out) + "\n"


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def run_hashes(case: str, engine: str, tmp: Path) -> dict[str, str]:
    workflow, sets = CASES[case]
    spec = scenario.load(WORKFLOWS / workflow, [*sets, "run.dump=true"])
    run_scenario(spec, tmp, engine_name=engine, quiet=True, plot=False)
    out = {"dump": _sha(_dump_text(tmp / "dump.lammpstrj"))}
    out["bins.chunk"] = _sha((tmp / "bins.chunk").read_text())
    if (tmp / "outflow.dat").is_file():
        out["outflow.dat"] = _sha((tmp / "outflow.dat").read_text())
    return out


PARAMS = [(c, "lammps") for c in CASES] + [(c, "numpy") for c in NUMPY_CASES]


@pytest.mark.parametrize(("case", "engine"), PARAMS, ids=[f"{c}-{e}" for c, e in PARAMS])
def test_trajectory_hash_unchanged(case: str, engine: str, tmp_path: Path) -> None:
    got = run_hashes(case, engine, tmp_path / "run")
    if os.environ.get("GRANWAVES_RECORD_HASHES"):
        print(f"\nHASH ({case!r}, {engine!r}): {got!r},")
        return
    assert got == HASHES[(case, engine)]
