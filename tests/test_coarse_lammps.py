"""Coarse-grained fields of real runs against exact answers (issue 26, item 3): the
contact stress of two discs pressed together, the continuity equation of a LAMMPS flow
dumped every step, the momentum balance of a settled frictional column at rest, and
``run.dump_stress`` leaving the trajectory as it was."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import granwaves

from granwaves.coarse import CGOptions, coarse_grain_run
from granwaves.coarse.dumpread import read_blocks
from granwaves.deck.model import PAIR_VIRIAL_COLUMNS
from granwaves.dumpbins import open_dump, read_dump
from granwaves.errors import InputError

FRICTION = ["contact.mu=0.5", "contact.gamma_t=0.0", "wall.gamma_t=0.0"]


def _run(spec, out, sets, engine="lammps"):
    args = [a for s in sets for a in ("--set", s)]
    granwaves("run", spec, "-o", out, "--quiet", "--no-plot", "--engine", engine, *args, check=True)
    return out


@pytest.mark.parametrize("engine", ["lammps", "numpy"])
def test_pair_virial_of_two_discs_pressed_together(tmp_path, tube_spec_file, engine):
    """Two equal discs (r = 0.1 = the mean radius, so k_N sqrt(R_eff) = kn exactly) at
    rest, overlapping by delta = 0.002 along a line 30 degrees from the axis, no gravity:
    F = kn delta^1.5 and each disc's pair stress is -d F n n / 2 (d = 2r - delta)."""
    r, delta, alpha, kn = 0.1, 0.002, math.radians(30.0), 1.0e6
    d = 2 * r - delta
    n = np.array([math.sin(alpha), math.cos(alpha)])
    p1 = np.array([0.45, 5.0])
    p2 = p1 + d * n
    start = tmp_path / "pair.csv"
    start.write_text(f"x,y,vx,vy,radius\n{p1[0]},{p1[1]},0,0,{r}\n{p2[0]},{p2[1]},0,0,{r}\n")
    sets = ['particles.init="file"', f'particles.init_file="{start}"', "particles.radius_sd=0.0"]
    sets += ["run.gravity=0.0", "run.steps=2", "run.sample_every=1", "run.dump_stress=true"]
    out = _run(tube_spec_file, tmp_path / engine, sets, engine)
    ts = open_dump(out / "dump.lammpstrj").trajectory[0]
    stress = np.stack([ts.data[c] for c in PAIR_VIRIAL_COLUMNS], axis=1)
    force = kn * delta**1.5
    w = 0.5 * d * force * np.array([n[0] * n[0], n[1] * n[1], n[0] * n[1]])
    assert np.allclose(stress, -w[None, :], rtol=1e-8, atol=0), (stress, w)
    # the CG contact stress integrates to d F n n over the axis (W = 1)
    ds = coarse_grain_run(out, CGOptions("lucy", 0.2, 0.01))
    frame0 = ds.isel(time=0)
    integral = float(frame0["contact_stress_yy"].sum()) * ds.attrs["cg_spacing_cm"]
    assert integral == pytest.approx(d * force * n[1] ** 2, rel=1e-6)


@pytest.fixture(scope="module")
def flow_run(tmp_path_factory, tube_spec_file):
    """The paper's tube from a shaken lattice (velocity sd 30 cm/s: collisions from the
    start), 200 steps, dumped every step with the pair virial."""
    out = tmp_path_factory.mktemp("cg") / "flow"
    sets = [*FRICTION, 'particles.init="lattice"', "particles.init_velocity_sd=30.0"]
    sets += ["run.steps=200", "run.sample_every=1", "run.dump_stress=true"]
    return _run(tube_spec_file, out, sets)


def test_continuity_equation_on_a_lammps_flow(flow_run):
    """dM/dt + dP/dy = 0 for the CG line mass M and momentum P (exact in continuous time:
    phi is C^1). dP/dy is the kernel derivative at t; dM/dt the central difference of
    frames t +- m steps. Velocity Verlet makes x(t + dt) - x(t - dt) = 2 dt v(t) exactly,
    so at m = 1 only the kernel's curvature over a step's displacement and the dump's
    printed digits remain; the residual grows as m^2 (discretisation)."""
    ds = coarse_grain_run(flow_run, CGOptions("lucy"))
    dt = float(ds["time"][1] - ds["time"][0])
    M = ds["mass_line"].values
    dPdy = ds["dmomentum_y_dy_line"].values
    scale = np.sqrt(np.mean(dPdy[10:-10] ** 2))
    residual = {}
    for m in (1, 2, 4, 8):
        dMdt = (M[2 * m :] - M[: -2 * m]) / (2 * m * dt)
        r = dMdt + dPdy[m:-m]
        residual[m] = float(np.sqrt(np.mean(r**2)) / scale)
    print("continuity residual / rms dP/dy:", residual)
    assert residual[1] < 5e-4  # measured 8.0e-5
    assert 8 < residual[8] / residual[2] < 32  # m^2 (16; measured 18.2): discretisation


def test_block_reader_reads_what_mdanalysis_reads(flow_run, tmp_path):
    """The CG's block reader (pandas) gives MDAnalysis's float64 columns number for number
    (its frames in id order), in blocks of any size; a dump cut in a frame or in a line,
    or with a frame of another atom count, is an InputError naming the file."""
    dump = flow_run / "dump.lammpstrj"
    ref = read_dump(dump)
    columns = ["id", "x", "y", "vx", "vy", "radius", *PAIR_VIRIAL_COLUMNS]
    for frames in (7, 64):
        blocks = list(read_blocks(dump, columns, frames))
        assert [b.step.size for b in blocks[:-1]] == [frames] * (len(blocks) - 1)
        step = np.concatenate([b.step for b in blocks])
        got = {c: np.concatenate([b.columns[c] for b in blocks]) for c in columns}
        assert np.array_equal(step, ref["step"])
        order = np.argsort(got["id"], axis=1)
        for c in columns:
            assert np.array_equal(np.take_along_axis(got[c], order, 1), ref[c]), c
    lines = dump.read_text().splitlines(keepends=True)
    cut_frame, cut_line = tmp_path / "cut_frame.lammpstrj", tmp_path / "cut_line.lammpstrj"
    cut_frame.write_text("".join(lines[:-3]))
    cut_line.write_text("".join(lines)[:-5])
    other = tmp_path / "other.lammpstrj"
    per = 9 + 225
    other.write_text("".join(lines[: per + 3] + ["224\n"] + lines[per + 4 : 2 * per - 1]))
    with pytest.raises(InputError, match="frame 2 holds 224 atoms"):
        list(read_blocks(other, ["x"], 16))
    for path in (cut_frame, cut_line, other, tmp_path / "missing.lammpstrj"):
        with pytest.raises(InputError, match=path.name):
            for _ in read_blocks(path, ["x"], 16):
                pass


def _verlet_balance(ds) -> float:
    """rms of dP/dt - (R(t - dt) + 2 R(t) + R(t + dt)) / 4 over rms g M, R = the line
    forces -d(flux)/dy - g M + F^wall_y: velocity Verlet's v(t + dt) - v(t - dt) is
    exactly dt (a(t - dt) + 2 a(t) + a(t + dt)) / 2, so no time discretisation is left."""
    g = float(ds.attrs["gravity_cm_s2"])
    dt = float(ds["time"][1] - ds["time"][0])
    P, M = ds["momentum_y_line"].values, ds["mass_line"].values
    R = -ds["dflux_yy_dy_line"].values - g * M + ds["wall_fy_line"].values
    r = (P[2:] - P[:-2]) / (2 * dt) - (R[:-2] + 2 * R[1:-1] + R[2:]) / 4
    return float(np.sqrt(np.mean(r**2)) / np.sqrt(np.mean((g * M) ** 2)))


def test_momentum_balance_of_a_lammps_flow(flow_run):
    """dP/dt + d/dy (sum m v v phi + sum W_yy phi) = -g M + sum F^wall_y phi, every step
    of a colliding flow. What remains is the particle-centred contact stress (the
    trapezoid rule for each branch integral): it falls steeply with the width
    (measured 3.4 % at w = 2 diameters, 0.40 % at 4)."""
    wide = _verlet_balance(coarse_grain_run(flow_run, CGOptions("lucy", 0.8)))
    narrow = _verlet_balance(coarse_grain_run(flow_run, CGOptions("lucy", 0.4)))
    print("momentum balance residual / rms g M: w = 0.8:", wide, "w = 0.4:", narrow)
    assert wide < 5e-3
    assert narrow < 0.04
    assert narrow > 4 * wide  # at least (d / w)^2: the approximation, not a lost force


@pytest.fixture(scope="module")
def column_run(tmp_path_factory, tube_spec_file):
    """The paper's tube settled with mu_wp = 1.2 (floor removed at t = 0): it slides,
    jams and is at rest from ~0.5 s (|V| ~ 1 cm/s after a fall that would reach 590 cm/s
    by 0.6 s); frames every 50 steps."""
    out = tmp_path_factory.mktemp("cg") / "column"
    sets = [*FRICTION, "wall.mu=1.2", 'particles.init="settled"', "run.steps=20000"]
    sets += ["run.sample_every=50", "run.dump_stress=true"]
    return _run(tube_spec_file, out, sets)


def _static_balance(ds) -> tuple[float, float, float]:
    """(time-averaged residual, instantaneous residual, walls' share of the weight) of
    d/dy (sum m v v phi + sum W_yy phi) + g M - sum F^wall_y phi = 0 over t >= 0.6 s, the
    residuals as rms over rms g M. At rest the column still rings elastically (its
    dP/dt is ~10 % of g M at any instant), which the average over 161 frames removes."""
    g = float(ds.attrs["gravity_cm_s2"])
    late = ds.where(ds["time"] >= 0.6, drop=True)
    weight = g * late["mass_line"]
    residual = late["dflux_yy_dy_line"] + weight - late["wall_fy_line"]
    rms = lambda a: float(np.sqrt((a**2).mean()))  # noqa: E731
    averaged = rms(residual.mean("time")) / rms(weight.mean("time"))
    share = float(late["wall_fy_line"].sum() / weight.sum())
    return averaged, rms(residual) / rms(weight), share


def test_momentum_balance_of_a_static_frictional_column(column_run):
    """A static column: d sigma_yy/dy = -rho g + f_wall,y / W (per unit width; here in
    line form). Measured: 2.4 % at w = 2 diameters, 0.47 % at w = 4 (the particle-centred
    contact stress in a column where every disc touches, falling as (d / w)^2 or faster);
    the walls carry 99.8 % of the weight."""
    ds = coarse_grain_run(column_run, CGOptions("lucy", 0.8))
    late = ds.where(ds["time"] >= 0.6, drop=True)
    assert float(np.abs(late["velocity_y"]).max()) < 1.5  # at rest
    wide, instant, share = _static_balance(ds)
    narrow, _, _ = _static_balance(coarse_grain_run(column_run, CGOptions("lucy", 0.4)))
    print("static balance: w = 0.8:", wide, "w = 0.4:", narrow, "instant", instant, share)
    assert wide < 1e-2 and narrow < 0.05 and narrow > 3 * wide
    assert instant > 5 * wide  # the ringing is real and averages out
    assert share == pytest.approx(1.0, abs=0.01)
    # the wall shear stress is the y wall force per wall (tube: cos theta = 1)
    assert np.allclose(late["wall_shear_stress"], 0.5 * late["wall_fy_line"], atol=1e-9)
    assert float(late["wall_normal_stress"].mean()) > 0  # the walls push inward


def test_dump_stress_keeps_the_trajectory(tmp_path, tube_spec_file):
    """run.dump_stress adds columns, not a neighbour list: a frictional run's positions
    and velocities are the same digits with and without it."""
    sets = [*FRICTION, 'particles.init="lattice"', "particles.init_velocity_sd=30.0"]
    sets += ["run.steps=300", "run.sample_every=50"]
    off = _run(tube_spec_file, tmp_path / "off", sets)
    on = _run(tube_spec_file, tmp_path / "on", [*sets, "run.dump_stress=true"])

    def columns(path):
        rows = [ln.split() for ln in (path / "dump.lammpstrj").read_text().splitlines()]
        return [r[:11] for r in rows]

    assert columns(off) == columns(on)
    deck_off = (off / "deck.lmp").read_text().splitlines()
    deck_on = (on / "deck.lmp").read_text().splitlines()
    changed = [b for a, b in zip(deck_off, deck_on, strict=True) if a != b]
    assert len(changed) == 2  # the dump's columns and its format line, nothing else
    assert "c_pair_virial[1] c_pair_virial[2] c_pair_virial[4]" in changed[0]
    assert "dump_modify traj format line" in changed[1] and changed[1].count("%") == 14


def test_numpy_engine_dumps_lammps_pair_virial(flow_run, tmp_path, tube_spec_file):
    """The reference DEM's c_pair_virial columns are LAMMPS's, digit for digit (20 steps
    of the colliding flow: ~600 non-zero components a frame)."""
    sets = [*FRICTION, 'particles.init="lattice"', "particles.init_velocity_sd=30.0"]
    sets += ["run.steps=20", "run.sample_every=1", "run.dump_stress=true"]
    numpy_run = _run(tube_spec_file, tmp_path / "numpy", sets, "numpy")
    lammps, ref = open_dump(flow_run / "dump.lammpstrj"), open_dump(numpy_run / "dump.lammpstrj")
    touching = 0
    for frame in (1, 10, 20):
        a, b = lammps.trajectory[frame].data, ref.trajectory[frame].data
        sa = np.stack([a[c] for c in PAIR_VIRIAL_COLUMNS], axis=1)
        sb = np.stack([b[c] for c in PAIR_VIRIAL_COLUMNS], axis=1)
        assert np.array_equal(sa, sb)
        touching += int((sa != 0).sum())
    assert touching > 1000


def test_analyze_cg_writes_fields_nc(column_run):
    """``granwaves analyze DIR --cg`` writes fields.nc (time x y, units) with the binned
    fields beside the kernel fields, and the contact stress of the dumped virial."""
    import xarray as xr

    proc = granwaves("analyze", column_run, "--cg", "--cg-kernel", "lucy", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    with xr.open_dataset(column_run / "fields.nc", engine="h5netcdf") as ds:
        assert ds["pressure"].dims == ("time", "y") and ds["pressure"].attrs["units"] == "dyn/cm"
        assert ds.attrs["cg_kernel"] == "lucy" and ds.attrs["cg_contact_stress"] == 1
        assert ds["bin_count"].dims == ("time", "y_bin")
        assert float(ds["bin_count"].isel(time=-1).sum()) == 225
        assert float(ds["contact_stress_yy"].isel(time=-1).max()) > 1000  # dyn/cm, jammed
    bad = granwaves("analyze", column_run, "--cg", "--cg-kernel", "box")
    assert bad.returncode == 2 and "--cg-kernel" in bad.stderr and "Traceback" not in bad.stderr
