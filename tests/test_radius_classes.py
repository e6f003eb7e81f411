"""Radius classes (``run.radius_classes``): the paper's ``kn * delta**1.5`` by atom types.

K = 0 keeps the single mapping at the mean radius bit for bit; K >= 1 splits the radii
into geometric classes with per-pair k_N and per-class walls. Checked here: the largest
force error against brute force, its fall with K, head-on collisions in real LAMMPS
against the exact law's ODE, the numpy engine against LAMMPS number for number, and
bad K at the command line.
"""

from __future__ import annotations

import hashlib
import json
import math
import os

import numpy as np
import pytest
from conftest import granwaves
from scipy.integrate import solve_ivp

from granwaves import scenario
from granwaves.contact import (
    class_force_errors,
    class_pair_k_N,
    class_wall_k_N,
    classes_from_edges,
    contact_classes_summary,
    geometric_class_bound,
    hertz_force_error,
    mean_mapping_errors,
    minimax_reference_radius,
    radius_classes,
)
from granwaves.deck import build_deck, lammps_equal
from granwaves.deck.canonical import canonical_commands
from granwaves.deck.reader import DeckOutputs, deck_type_coefficients
from granwaves.dumpbins import read_dump
from granwaves.engines.lammps_engine import split_run
from granwaves.engines.lammps_session import load_lammps, new_lammps
from granwaves.engines.numpy_engine import NumpyEngine
from granwaves.fields import Fields
from granwaves.model import ScenarioModel
from granwaves.overlaps import without_record
from granwaves.packing import make_packing
from granwaves.runner import prepare

#: sha256 of (the deck's LAMMPS commands, particles.data) rendered by the code *before*
#: radius classes existed (commit 38966f3) from ``scenario.load(None, sets)`` (the third
#: entry, the spec hash of then, is kept for the record: the new key changes every hash).
#: The commands are :func:`granwaves.deck.canonical.canonical_commands` (comments and line
#: layout aside): the templates were rewritten as recipes after that commit, and the
#: deck text of bcb86cc, byte for byte the deck of 38966f3 (sha256 540f3b24..., a56f0451...,
#: 701dbd56..., cb54664a..., 6adfc316... for the five cases), has exactly these commands.
GOLDEN_K0 = {
    "tube": (
        [],
        "35c7cfd2caff78ae0071bc5daab21d30cb774f85266fe215275fd9e7e10a574e",
        "023998e6f09831e93627649f4ea9f5575adffd276fd7680ea556b262e43dde86",
        "4e86e0f0c22dda848eab855c422460040237d8c89d95284559d76df362e67665",
    ),
    "tube_mu": (
        ["contact.mu=0.5", "wall.mu=0.9"],
        "a29fc6e43e19ac0435307269293b4a9ce17caee4546d9c014f6ba44ac62ed5ea",
        "023998e6f09831e93627649f4ea9f5575adffd276fd7680ea556b262e43dde86",
        "448b83730bf34a08ac80f005a4dab158b2d74096582d945d7f0db7e26edab085",
    ),
    "hopper_lid": (
        ['geometry.kind="hopper"', "geometry.half_angle_deg=10"],
        "c3e2755bcdcdddb193993efd584be3662f8df60099c0be9bd1b08e23b1cd5cb3",
        "706e03ea6ba01bef8430f3427bcba47333f67a3596d20a2019a609dacc97513f",
        "beb00cf832bd0c1980ad02a944ed4b19c0680532bb941a5c6f1068a5b9ed6f70",
    ),
    "hopper_open": (
        ['geometry.kind="hopper"', "geometry.half_angle_deg=10", 'geometry.boundary="open"'],
        "00de516b6a449e4990e03ca7de7c18925621bd707a9207ccc353be72e09bc457",
        "65f93b22202b68b5b08193c2cf7d19fb8fbe22b1cfd19bcd9d2f0bfe4ecbef19",
        "4146409a98af1b7ae4d72e2b165ae3bba4543a0cec8f11a995fe1a4af05fd4bb",
    ),
    "tube_open": (
        ['geometry.boundary="open"'],
        "c9badd52fd679eabcb029a0dc5d6202272dff05a71607c20e185d4fe1c44c06f",
        "0091682eb190982f1365b8c816f06bf2f49c556203751d3883d00deb30269d06",
        "e3ad0f031298688296cbf7c63ccb08208de4aa2ca2dd4ac45cd0bbc5bf3c9fe2",
    ),
}


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def _deck(sets):
    spec = scenario.load(None, sets)
    prepared = prepare(spec, "lammps")
    return spec, prepared.packing, build_deck(prepared.scenario, prepared.packing)


# ---- K = 0 is the deck of before ---------------------------------------------------


@pytest.mark.parametrize("case", sorted(GOLDEN_K0))
def test_k0_decks_are_bit_identical_to_before_the_classes(case):
    sets, deck_sha, data_sha, _spec_sha_then = GOLDEN_K0[case]
    spec, _, deck = _deck(sets)
    assert spec["run"]["radius_classes"] == 0
    commands = without_record(canonical_commands(deck.input_text))  # issue 21's additions
    assert _sha("\n".join(commands)) == deck_sha
    assert _sha(deck.data_text) == data_sha
    assert "pair_coeff      * * hertz ${kN_pp}" in deck.input_text
    assert "1 atom types" in deck.data_text and deck.classes is None
    with_classes = scenario.load(None, [*sets, "run.radius_classes=2"])
    assert scenario.spec_hash(with_classes) != scenario.spec_hash(spec)


# ---- the largest force error -------------------------------------------------------


def _brute_force(radii: np.ndarray, types: np.ndarray, r_ref) -> tuple[float, float]:
    """max |sqrt(R_eff / R_ref(a, b)) - 1| over all pairs of the radii (a disc with itself
    stands for two discs of that radius), and max |sqrt(r / r_c) - 1| at a wall."""
    ref = np.asarray(r_ref)[types - 1]
    ri, rj = np.meshgrid(radii, radii, indexing="ij")
    ai, aj = np.meshgrid(ref, ref, indexing="ij")
    pair = np.abs(np.sqrt((ri * rj / (ri + rj)) / (ai * aj / (ai + aj))) - 1.0).max()
    wall = np.abs(np.sqrt(radii / ref) - 1.0).max()
    return float(pair), float(wall)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("k", [1, 2, 3, 5, 8])
def test_largest_errors_are_those_of_brute_force_over_the_radii(seed, k):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(k, 300))
    radii = np.abs(rng.normal(0.1, rng.uniform(0.005, 0.03), n)) + 0.02
    if seed % 3 == 0:  # a gap in the radii: some classes stay empty
        radii = np.concatenate([radii[: n // 2] * 0.5, radii[n // 2 :] * 1.5])
    classes = radius_classes(radii, k)
    if seed % 3 == 0 and k >= 5:
        assert 0 in classes.counts  # empty classes are covered
    err = class_force_errors(classes)
    pair, wall = _brute_force(radii, classes.types, classes.r_ref)
    assert err.pair == pytest.approx(pair, rel=1e-12, abs=1e-15)
    assert err.wall == pytest.approx(wall, rel=1e-12, abs=1e-15)
    assert sum(classes.counts) == n and set(classes.types) <= set(range(1, k + 1))
    # never worse than the geometric bins' closed form at their edges
    assert err.pair <= geometric_class_bound(radii.min(), radii.max(), k) + 1e-15
    # and random radii drawn inside every class pair's bounds never exceed it
    lo, hi = np.array(classes.lower), np.array(classes.upper)
    for a in np.flatnonzero(classes.counts):
        ra = rng.uniform(lo[a], hi[a], 500)
        for b in np.flatnonzero(classes.counts):
            rb = rng.uniform(lo[b], hi[b], 500)
            r_ref = classes.r_ref[a] * classes.r_ref[b] / (classes.r_ref[a] + classes.r_ref[b])
            e = np.abs(np.sqrt(ra * rb / (ra + rb) / r_ref) - 1.0).max()
            assert e <= err.pair_matrix[a, b] + 1e-15


def test_k0_error_is_the_mean_mapping_by_brute_force():
    radii = make_packing(ScenarioModel.from_spec(scenario.load(None))).radius
    pair, wall = mean_mapping_errors(radii.min(), radii.max(), 0.1)
    bf_pair, bf_wall = _brute_force(radii, np.ones(len(radii), np.int64), [0.1])
    assert pair == pytest.approx(bf_pair, rel=1e-12) and wall == pytest.approx(bf_wall, rel=1e-12)


def test_the_reference_radius_is_minimax():
    lo, hi = 0.046, 0.071
    rc = minimax_reference_radius(lo, hi)
    worst = max(abs(hertz_force_error(lo, rc)), abs(hertz_force_error(hi, rc)))
    assert -hertz_force_error(lo, rc) == pytest.approx(hertz_force_error(hi, rc), rel=1e-12)
    for other in (rc * 0.999, rc * 1.001, (lo + hi) / 2, math.sqrt(lo * hi)):
        assert max(abs(hertz_force_error(lo, other)), abs(hertz_force_error(hi, other))) > worst
    assert minimax_reference_radius(0.08, 0.08) == pytest.approx(0.08, rel=1e-15)


#: largest pair (= wall) error of the paper's radii (0.1 +- 0.02, N = 225, seed 1; the
#: drawn radii span 0.0458 ... 0.1574), measured: K = 0 (the mean mapping) 0.3234,
#: K = 1: 0.2994, 2: 0.1521, 4: 0.0766, 8: 0.0383, 16: 0.0185.
PAPER_ERRORS = {0: 0.3234, 1: 0.2994, 2: 0.1521, 4: 0.0766, 8: 0.0383, 16: 0.0185}


def test_error_falls_with_k_on_the_paper_radii_and_geometric_bins_are_best():
    radii = make_packing(ScenarioModel.from_spec(scenario.load(None))).radius
    errs = {}
    for k in PAPER_ERRORS:
        s = contact_classes_summary(radii, k, 0.1)
        errs[k] = s["largest_pair_error"]
        assert s["largest_wall_error"] == pytest.approx(errs[k], rel=1e-2)
        assert errs[k] == pytest.approx(PAPER_ERRORS[k], abs=1e-4)
    values = [errs[k] for k in sorted(errs)]
    assert all(b < a for a, b in zip(values[:-1], values[1:], strict=True))
    # the brief asked for < 2 % at K = 8: a geometric split of a 3.4x radius range into 8
    # classes cannot do better than 3.9 % (ratio 1.17 per class); 2 % needs K = 16
    assert errs[8] < 0.04 and errs[16] < 0.02 and errs[0] > 0.3
    for k in (2, 4, 8):
        lo, hi = radii.min(), radii.max()
        width = classes_from_edges(radii, lo + (hi - lo) * np.arange(k + 1) / k)
        quantile = classes_from_edges(radii, np.quantile(radii, np.arange(k + 1) / k))
        assert class_force_errors(width).pair > errs[k]
        assert class_force_errors(quantile).pair > errs[k]


# ---- the deck -----------------------------------------------------------------------


def test_k3_deck_types_pair_coeffs_walls_and_var_kn_in_lammps(tmp_path):
    spec, packing, deck = _deck(["run.radius_classes=3"])
    classes = deck.classes
    assert classes.k == 3 and "3 atom types" in deck.data_text
    atoms = deck.data_text.split("Atoms # sphere\n\n")[1].split("\n\n")[0].splitlines()
    assert [int(ln.split()[1]) for ln in atoms] == classes.types.tolist()
    text = deck.input_text
    for a in range(1, 4):
        assert f"group           class_{a} type {a}" in text
        assert (
            f"fix             walls_{a} class_{a} wall/gran granular hertz ${{kN_wall_{a}}}" in text
        )
        for b in range(a, 4):
            assert f"pair_coeff      {a} {b} hertz ${{kN_{a}_{b}}} ${{gamma_n}}" in text
    assert "pair_coeff      * *" not in text and "##" not in text
    assert "vy v_wall_fy mass" in text and "v_wall_fx v_wall_fy" in text
    summary = deck.contact_classes
    assert summary["K"] == 3 and summary["reference_radii"] == list(classes.r_ref)
    # -var kn 2e6 on the command line: every k_N is computed inside LAMMPS from it
    deck.write(tmp_path)
    lammps = load_lammps()
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        lmp = lammps.lammps(
            cmdargs=["-log", "none", "-screen", "none", "-nocite", "-var", "kn", "2e6"]
        )
        lmp.commands_string(split_run(text))
        ref = classes.r_ref
        for a in range(3):
            got = lmp.extract_variable(f"kN_wall_{a + 1}")
            assert got == pytest.approx(class_wall_k_N(5e6, ref[a]), rel=1e-15)
            for b in range(a, 3):
                got = lmp.extract_variable(f"kN_{a + 1}_{b + 1}")
                assert got == pytest.approx(class_pair_k_N(2e6, ref[a], ref[b]), rel=1e-15)
        lmp.close()
    finally:
        os.chdir(cwd)
    # the numpy engine reads the same numbers from the deck text (with LAMMPS's %.15g)
    typed = deck_type_coefficients(text)
    assert typed.pair_k_N[0, 2] == lammps_equal(class_pair_k_N(1e6, ref[0], ref[2]))
    assert typed.wall_k_N[1] == lammps_equal(class_wall_k_N(5e6, ref[1]))


# ---- head-on collisions in LAMMPS against the exact law -----------------------------

W, V, GAP = 0.5, 100.0, 1e-9  # tube width, impact speed (cm/s), initial gap (cm)
RA, RB = 0.08, 0.13
KN, KN_WALL, GAMMA = 1.0e6, 5.0e6, 500.0
#: dt of the collision runs: the damping force of velocity Verlet uses the half-step
#: velocity, which puts the peak force O(gamma_n dt) off the ODE's (measured: +0.78
#: gamma_n dt at dt = 4e-6 ... 2.5e-7, first order); gamma_n dt = 1.25e-4 is the tolerance.
DT = 2.5e-7
DISCRETISATION = GAMMA * DT


def _collision_csv(path) -> None:
    """A (0.08) and B (0.13) head on along y; C (0.13) into the right wall, D (0.08) into
    the left wall; every contact starts at t = 0 (gap 1e-9 cm) at 100 cm/s."""
    rows = [
        (W / 2, 3.0, 0.0, V / 2, RA),
        (W / 2, 3.0 + RA + RB + GAP, 0.0, -V / 2, RB),
        (W - RB - GAP, 8.0, V, 0.0, RB),
        (RA + GAP, 12.0, -V, 0.0, RA),
    ]
    path.write_text("x,y,vx,vy,radius\n" + "".join(",".join(map(repr, r)) + "\n" for r in rows))


def _collide(tmp_path, k: int) -> dict:
    """Run the four discs in LAMMPS step by step (no gravity): x, v, f per step."""
    _collision_csv(tmp_path / "discs.csv")
    steps = int(1.4e-3 / DT)
    spec = scenario.load(
        None,
        [
            f"geometry.width={W}",
            'particles.init="file"',
            f'particles.init_file="{tmp_path / "discs.csv"}"',
            "run.gravity=0.0",
            f"run.dt={DT}",
            f"run.steps={steps}",
            f"run.radius_classes={k}",
            "run.dump=false",
        ],
    )
    prepared = prepare(spec, "lammps")
    deck = build_deck(prepared.scenario, prepared.packing)
    run = tmp_path / f"k{k}"
    run.mkdir()
    deck.write(run)
    cwd = os.getcwd()
    os.chdir(run)
    x, v, f = [], [], []
    try:
        lmp = new_lammps()
        lmp.commands_string(split_run(deck.input_text))
        lmp.command("run 0 pre yes post no")
        for _ in range(steps):
            lmp.command("run 1 pre no post no")
            for name, out in (("x", x), ("v", v), ("f", f)):
                out.append(np.array(lmp.numpy.extract_atom(name)[:4, :2]))
        lmp.close()
    finally:
        os.chdir(cwd)
    return {"x": np.array(x), "v": np.array(v), "f": np.array(f), "deck": deck}


def _ode_peak(kn: float, m_eff: float) -> float:
    """Largest |F| of m_eff d'' = -kn d^1.5 - gamma_n m_eff d' from d = 0, d' = V."""

    def rhs(_t, y):
        return [y[1], -kn / m_eff * max(y[0], 0.0) ** 1.5 - GAMMA * y[1]]

    sol = solve_ivp(
        rhs, (0.0, 2e-3), [0.0, V], method="DOP853", rtol=1e-12, atol=1e-16, dense_output=True
    )
    t = np.linspace(0.0, 1.2e-3, 400001)
    d, dd = sol.sol(t)
    return float((kn * np.clip(d, 0.0, None) ** 1.5 + GAMMA * m_eff * dd).max())


@pytest.fixture(scope="module")
def collisions(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("collide")
    return {k: _collide(tmp, k) for k in (0, 2)}


def _contacts():
    """(name, atom index, axis, sign of the force on it, kn, R_eff, m_eff)."""
    ma, mb = math.pi * RA**2, math.pi * RB**2
    return [
        ("pair A-B", 0, 1, -1.0, KN, RA * RB / (RA + RB), ma * mb / (ma + mb)),
        ("C at the wall", 2, 0, -1.0, KN_WALL, RB, mb),
        ("D at the wall", 3, 0, +1.0, KN_WALL, RA, ma),
    ]


def test_classes_give_the_exact_laws_peak_force_and_k0_misses_it(collisions):
    """Discs of 0.08 and 0.13 each in its own class (K = 2): the peak forces of the pair and
    of both wall contacts are the exact law's (kn delta^1.5, ODE) to within the class error
    (0 here: a class of one radius is exact) plus the integrator's gamma_n dt. K = 0 has the
    stiffness kn sqrt(R_eff / R_ref) instead: its peaks are that ODE's, and miss the exact
    law's by far more than the tolerance."""
    classes = collisions[2]["deck"].contact_classes
    assert classes["counts"] == [2, 2] and classes["largest_pair_error"] < 1e-15
    r_ref0 = {KN: 0.05, KN_WALL: 0.1}  # the mean mapping: r_mean / 2 and r_mean
    for name, atom, axis, _, kn, r_eff, m_eff in _contacts():
        exact = _ode_peak(kn, m_eff)
        k2 = float(np.abs(collisions[2]["f"][:, atom, axis]).max())
        assert abs(k2 / exact - 1.0) < classes["largest_pair_error"] + DISCRETISATION, name
        miss = hertz_force_error(r_eff, r_ref0[kn])  # K = 0: stiffness kn (1 + miss)
        k0 = float(np.abs(collisions[0]["f"][:, atom, axis]).max())
        mapped = _ode_peak(kn * (1.0 + miss), m_eff)
        assert abs(k0 / mapped - 1.0) < DISCRETISATION, name
        assert abs(k0 / exact - 1.0) > 10.0 * DISCRETISATION, name


def test_lammps_stiffness_is_kn_with_classes_and_off_by_sqrt_reff_over_rref_without(collisions):
    """F_elastic / delta^1.5 from LAMMPS's x, v and f at the deepest overlap: kn exactly
    (to round-off) with the classes, kn (sqrt(R_eff / R_ref) - 1 + 1) at K = 0."""
    r_ref0 = {KN: 0.05, KN_WALL: 0.1}
    for k, run in collisions.items():
        x, v, f = run["x"], run["v"], run["f"]
        for name, atom, axis, sign, kn, r_eff, m_eff in _contacts():
            m = math.pi * (RA if atom in (0, 3) else RB) ** 2
            v_half = v[:, atom, axis] - 0.5 * DT * f[:, atom, axis] / m  # what f was made with
            if atom == 0:  # the pair: overlap and approach speed of A and B
                delta = RA + RB - (x[:, 1, 1] - x[:, 0, 1])
                v_half_b = v[:, 1, 1] - 0.5 * DT * f[:, 1, 1] / (math.pi * RB**2)
                approach = v_half - v_half_b
            elif atom == 2:
                delta, approach = RB - (W - x[:, 2, 0]), v_half
            else:
                delta, approach = RA - x[:, 3, 0], -v_half
            s = int(np.argmax(delta))
            elastic = sign * f[s, atom, axis] - GAMMA * m_eff * approach[s]
            stiffness = elastic / delta[s] ** 1.5
            want = kn if k else kn * (1.0 + hertz_force_error(r_eff, r_ref0[kn]))
            assert stiffness == pytest.approx(want, rel=1e-8), (k, name)


# ---- the numpy engine against LAMMPS ------------------------------------------------

K3 = ["run.radius_classes=3", "run.steps=2000", "run.sample_every=100"]


@pytest.fixture(scope="module")
def k3_runs(tmp_path_factory, tube_spec_file):
    """The paper's tube with K = 3, 2000 steps, through the command line, both engines."""
    out = tmp_path_factory.mktemp("k3")
    runs = {}
    for engine in ("lammps", "numpy"):
        sets = [a for s in K3 for a in ("--set", s)]
        granwaves(
            "run",
            tube_spec_file,
            "-o",
            out / engine,
            "--engine",
            engine,
            "--quiet",
            "--no-plot",
            *sets,
            check=True,
        )
        runs[engine] = out / engine
    return runs


def _last_digit(values: np.ndarray, digits: int) -> np.ndarray:
    mag = np.abs(values)
    with np.errstate(divide="ignore"):
        exp = np.floor(np.log10(np.where(mag > 0, mag, 1.0)))
    return np.where(mag > 0, 10.0 ** (exp - (digits - 1)), 0.0)


#: Measured on this K = 3 tube (seed 1): the dump frames are the same numbers through step
#: 1900; at 2000 one vx of magnitude 0.07 differs by 3e-10 (3 units of its 8th digit), the
#: round-off of the force sums grown through the collisions (in double precision the
#: largest velocity difference at 2000 steps is 1.1e-9 cm/s), as for K = 0.
IDENTICAL_UP_TO = 1900
ROUND_OFF_AT_2000 = {"x": 1e-10, "y": 1e-10, "vx": 1e-8, "vy": 1e-8, "wall_fx": 1e-6}
ROUND_OFF_AT_2000["wall_fy"] = 1e-6


def test_k3_tube_numpy_engine_number_for_number_with_lammps(k3_runs):
    """The dumps are the same numbers up to step 1900 and agree to round-off at 2000 (as
    tests/test_numpy_engine.py for K = 0), with the classes' atom types; equal bin counts."""
    for engine, run in k3_runs.items():
        manifest = json.loads((run / "manifest.json").read_text())
        assert manifest["status"] == "ok", (engine, manifest.get("error"))
        cc = manifest["contact_classes"]
        assert cc["K"] == 3 and len(cc["reference_radii"]) == 3 and sum(cc["counts"]) == 225
        assert cc["largest_pair_error"] < cc["mean_mapping"]["largest_pair_error"] / 3
    ours, theirs = (read_dump(k3_runs[e] / "dump.lammpstrj") for e in ("numpy", "lammps"))
    assert np.array_equal(ours["step"], theirs["step"]) and len(ours["step"]) == 21
    spec, _, deck = _deck(K3)
    assert np.array_equal(theirs["type"][0], deck.classes.types)
    assert np.array_equal(ours["type"], theirs["type"])
    same = ours["step"] <= IDENTICAL_UP_TO
    for name, tol in ROUND_OFF_AT_2000.items():
        a, b = ours[name], theirs[name]
        assert np.array_equal(a[same], b[same]), name
        assert np.abs(a - b).max() <= tol, name
    touched = {int(t) for t in theirs["type"][theirs["wall_fx"] != 0]}
    assert touched == {1, 2, 3}  # every class's wall fix acts (and is compared)
    fa, fb = (Fields.load(k3_runs[e] / "fields.npz") for e in ("lammps", "numpy"))
    assert np.array_equal(fa.count, fb.count)


def test_k3_tube_bit_for_bit_over_the_first_steps(tmp_path):
    """40 steps (wall contacts from step 35): no disc has three contacts yet, so the sums
    have the same order and x, v and the class-summed wall force are equal bit for bit."""
    spec, packing, deck = _deck(["run.radius_classes=3", "run.dump=false"])
    deck.write(tmp_path)
    cwd = os.getcwd()
    os.chdir(tmp_path)
    lammps = []
    try:
        lmp = new_lammps()
        lmp.commands_string(split_run(deck.input_text))
        for k in range(9):
            lmp.command("run 0 pre yes post no" if k == 0 else "run 5 pre no post no")
            fw = [np.array(lmp.numpy.extract_variable(f"wall_f{c}", "all", 1)) for c in "xy"]
            lammps.append(
                (
                    np.array(lmp.numpy.extract_atom("x")[:225, :2]),
                    np.array(lmp.numpy.extract_atom("v")[:225, :2]),
                    np.column_stack(fw)[:225],
                )
            )
        ids = np.array(lmp.numpy.extract_atom("id")[:225])
        lmp.close()
    finally:
        os.chdir(cwd)
    assert np.array_equal(ids, np.arange(1, 226))  # no sorting: atom order is id order
    dem = NumpyEngine().build_dem(deck.model.scenario, packing)
    ours = []

    def snap(d):
        ours.append((d.positions.copy(), d.velocities.copy(), d.wall_forces.copy()))

    dem.setup()
    snap(dem)
    dem.run(40, snap, 5)
    for (xa, va, fa), (xb, vb, fb) in zip(lammps, ours, strict=True):
        assert np.array_equal(xa, xb) and np.array_equal(va, vb) and np.array_equal(fa, fb)
    assert np.abs(ours[-1][2]).max() > 0  # wall contacts are compared too
    assert set(np.unique(dem.types)) == {1, 2, 3}


def test_k3_open_hopper_numpy_engine_number_for_number(tmp_path, tube_spec_file):
    """Class wall fixes on the hopper's region planes, with parking: the dumps are the same
    text over 1000 steps, as for K = 0 in tests/test_numpy_engine.py."""
    sets = [
        'geometry.kind="hopper"',
        'geometry.boundary="open"',
        "geometry.half_angle_deg=10",
        "geometry.length=10",
        "particles.count=300",
        "run.steps=1000",
        "run.radius_classes=3",
    ]
    args = [a for s in sets for a in ("--set", s)]
    runs = {}
    for engine in ("lammps", "numpy"):
        runs[engine] = tmp_path / engine
        granwaves(
            "run",
            tube_spec_file,
            "-o",
            runs[engine],
            "--engine",
            engine,
            "--quiet",
            "--no-plot",
            *args,
            check=True,
        )
    a, b = (read_dump(runs[e] / "dump.lammpstrj") for e in ("lammps", "numpy"))
    assert len(a["step"]) == 11 and set(np.unique(a["type"])) == {1, 2, 3}
    for name, d in {"x": 10, "y": 10, "vx": 8, "vy": 8, "wall_fx": 8, "wall_fy": 8}.items():
        unit = _last_digit(np.maximum(np.abs(a[name]), np.abs(b[name])), d)
        assert np.all(np.abs(a[name] - b[name]) <= unit), name
    assert (a["wall_fx"] != 0).any()
    assert (runs["lammps"] / "outflow.dat").read_text() == (
        runs["numpy"] / "outflow.dat"
    ).read_text()


def test_k3_periodic_hopper_with_lid_runs_and_each_class_fix_acts_on_its_class(tmp_path):
    """The lid (LAMMPS only): one lid fix pair per class; every 250 steps over 5000, every
    class fix has forces on discs of its own type only, wall_fy is the sum over all of
    them, and the walls of every class do push (at some sample)."""
    spec, packing, deck = _deck(
        ['geometry.kind="hopper"', "geometry.half_angle_deg=10", "run.radius_classes=3"]
    )
    assert deck.input_text.count("region lid_left contacts") == 3
    deck.write(tmp_path)
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        lmp = new_lammps()
        lmp.commands_string(split_run(deck.input_text))
        acting = set()
        for k in range(20):
            lmp.command(f"run 250 pre {'yes' if k == 0 else 'no'} post no")
            n = lmp.get_natoms()
            types = np.array(lmp.numpy.extract_atom("type")[:n])
            total = np.zeros(n)
            for c in (1, 2, 3):
                for fix in (f"walls_{c}", f"lid_left_{c}", f"lid_right_{c}"):
                    fy = np.array(lmp.numpy.extract_fix(fix, 1, 2))[:n, 2]
                    assert not fy[types != c].any(), fix
                    if fy.any():
                        acting.add(c)
                    total += fy
            wall_fy = np.array(lmp.numpy.extract_variable("wall_fy", "all", 1))[:n]
            np.testing.assert_array_equal(wall_fy, total)
        lmp.close()
    finally:
        os.chdir(cwd)
    assert acting == {1, 2, 3}


# ---- bad K ---------------------------------------------------------------------------


@pytest.mark.parametrize("value", ["-1", "226", "2.5", "true", '"four"'])
def test_bad_radius_classes_exit_2(tmp_path, tube_spec_file, value):
    out = tmp_path / "r"
    proc = granwaves("run", tube_spec_file, "-o", out, "--set", f"run.radius_classes={value}")
    assert proc.returncode == 2, proc.stderr
    assert "run.radius_classes" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists()


def test_more_classes_than_discs_of_an_init_file_exit_2(tmp_path, tube_spec_file):
    start = tmp_path / "two.csv"
    start.write_text("x,y,vx,vy,radius\n0.5,5.0,0.0,0.0,0.1\n0.5,10.0,0.0,0.0,0.12\n")
    out = tmp_path / "r"
    proc = granwaves(
        "run",
        tube_spec_file,
        "-o",
        out,
        "--set",
        'particles.init="file"',
        "--set",
        f'particles.init_file="{start}"',
        "--set",
        "run.radius_classes=3",
    )
    assert proc.returncode == 2, proc.stderr
    assert "run.radius_classes" in proc.stderr and "Traceback" not in proc.stderr


def test_numpy_engine_deck_outputs_list_the_class_wall_fixes():
    _, _, deck = _deck(["run.radius_classes=2"])
    out = DeckOutputs.parse(deck.input_text)
    assert out.wall_fixes == (("walls_1", 1), ("walls_2", 2))
    assert out.chunk_values == ("vy", "v_wall_fy", "mass")
    assert out.dump_names[-2:] == ("wall_fx", "wall_fy")
