"""``granwaves run --np 2``: the same deck under MPI gives the same physics."""

from __future__ import annotations

import json

import numpy as np
from conftest import granwaves

from granwaves.fields import Fields


def _block_means(x: np.ndarray, nblocks: int = 10) -> np.ndarray:
    return np.array([b.mean() for b in np.array_split(x, nblocks)])


def test_np2_conserves_count_and_matches_np1_statistically(tmp_path, tube_spec_file):
    runs = {}
    for np_ in (1, 2):
        out = tmp_path / f"np{np_}"
        proc = granwaves(
            "run",
            tube_spec_file,
            "-o",
            out,
            "--np",
            str(np_),
            "--quiet",
            "--no-plot",
            "--set",
            "run.steps=40000",
            "--set",
            "run.dump=false",
        )
        assert proc.returncode == 0, proc.stderr
        runs[np_] = Fields.load(out / "fields.npz")
    assert json.loads((tmp_path / "np2" / "manifest.json").read_text())["mpi_ranks"] == 2
    for f in runs.values():
        assert (f.count.sum(axis=1) == 225).all()
    # mean flow speed over the second half: block means, agreement within 4 combined sigma
    stats = {}
    for k, f in runs.items():
        half = slice(len(f.time) // 2, None)
        v_cm = np.nansum(f.vy[half] * f.count[half], axis=1) / f.count[half].sum(axis=1)
        blocks = _block_means(v_cm)
        stats[k] = (blocks.mean(), blocks.std(ddof=1) / np.sqrt(len(blocks)))
    (m1, e1), (m2, e2) = stats[1], stats[2]
    assert abs(m1 - m2) < 4 * np.hypot(e1, e2), stats


def test_a_3d_pipe_on_two_ranks_is_split_along_its_axis_and_runs_the_same(tmp_path, repo_root):
    """``--np 2`` on the small pipe (workflows/pipe.toml: 60 frictionless spheres, 8000
    steps): space3d.lmp's ``processors 1 * 1`` gives LAMMPS's 1 x 2 x 1 grid (the ranks
    cut the axis y), every slice sample holds the 60 spheres, and the centre-of-mass
    velocity (gravity minus the wall's drag, down to -65 cm/s) is np = 1's to round-off
    (1.4e-14 cm/s measured): the decomposition changes the order of sums, not the physics."""
    from granwaves import scenario
    from granwaves.runner import run_scenario

    spec = scenario.load(repo_root / "workflows" / "pipe.toml", ["run.dump=false"])
    fields = {}
    for ranks in (1, 2):
        run_scenario(spec, tmp_path / f"np{ranks}", quiet=True, plot=False, ranks=ranks)
        fields[ranks] = Fields.load(tmp_path / f"np{ranks}" / "fields.npz")
    assert "1 by 2 by 1 MPI processor grid" in (tmp_path / "np2" / "log.lammps").read_text()
    assert (fields[2].count.sum(axis=1) == 60).all()
    v1, v2 = fields[1].cm_velocity(), fields[2].cm_velocity()
    assert v1[-1] < -50.0
    np.testing.assert_allclose(v2, v1, rtol=0, atol=1e-9 * np.abs(v1).max())
