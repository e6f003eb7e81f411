"""Kernel coarse-graining with exact answers, no engine (issue 26): the kernels integrate
to 1 (also across the periodic seam), a lattice's CG mass is the lattice's, the
particle-centred contact stress against Weinhart's branch integral, the Dataset."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate

from granwaves.coarse.axial import AxialGrid, stencil
from granwaves.coarse.dataset import fields_dataset, write_netcdf
from granwaves.coarse.dump import CGFields
from granwaves.coarse.frame import CG_FIELDS, Frame, coarse_grain_frame
from granwaves.coarse.kernels import GAUSSIAN_CUTOFF_SIGMAS, Gaussian, Lucy, make_kernel
from granwaves.errors import InputError
from granwaves.geometry import geometry_from_section

KERNELS = [Gaussian(0.4), Lucy(0.4)]
TUBE = {"kind": "tube", "length": 15.0, "width": 1.0, "half_angle_deg": 0.0}


def _tube(length: float = 15.0, periodic: bool = True):
    return geometry_from_section(
        {**TUBE, "length": length, "boundary": "periodic" if periodic else "open"}
    )


def _kink(kernel) -> float:
    """|phi'| just inside the cutoff (0 for Lucy, C^2 there): the midpoint sum's bound."""
    return abs(float(kernel.derivative(np.array([kernel.cutoff * (1 - 1e-12)]))[0]))


def _grid_bound(kernel, h: float) -> float:
    """Euler-Maclaurin bound on |h sum_g phi(y_g - y) - 1|. The Gaussian's kink at +-c
    (phi' jumps by |phi'(c)|) gives at most |phi'(c)| h^2 / 4. Lucy is C^2: its third
    derivative jumps by 120 / c^4 at 0 and by 30 / c^4 at each of +-c, so the error is
    the B4 term (7 / 5760) h^4 180 / c^4 (5 % allowed for the higher orders)."""
    if isinstance(kernel, Lucy):
        return 1.05 * 7 / 5760 * h**4 * 180 / kernel.cutoff**4 + 1e-12
    return _kink(kernel) * h**2 / 4 + 1e-12


def _sd(kernel) -> float:
    """Closed-form standard deviation: Lucy's is its width; the shifted, cut Gaussian's
    from int s^2 exp(-s^2/2w^2) = w^3 sqrt(2 pi) erf(c / w sqrt 2) - 2 c w^2 exp(-c^2/2w^2)."""
    if isinstance(kernel, Lucy):
        return kernel.width
    w, c = kernel.width, kernel.cutoff
    e = math.exp(-0.5 * (c / w) ** 2)
    erf = math.erf(c / (w * math.sqrt(2)))
    second = w**3 * math.sqrt(2 * math.pi) * erf - 2 * c * w**2 * e - e * 2 * c**3 / 3
    zeroth = w * math.sqrt(2 * math.pi) * erf - 2 * c * e
    return math.sqrt(second / zeroth)


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda k: k.name)
def test_kernel_integrates_to_one_with_its_width_and_derivative(kernel):
    c = kernel.cutoff
    one, _ = integrate.quad(kernel.value, -c, c, points=[0.0], epsabs=1e-14)
    var, _ = integrate.quad(lambda s: s * s * kernel.value(s), -c, c, points=[0.0])
    zero, _ = integrate.quad(kernel.derivative, -c, c, points=[0.0])
    minus_one, _ = integrate.quad(lambda s: s * kernel.derivative(s), -c, c, points=[0.0])
    assert one == pytest.approx(1.0, abs=1e-12)
    assert math.sqrt(var) == pytest.approx(_sd(kernel), rel=1e-10)
    assert zero == pytest.approx(0.0, abs=1e-12)
    assert minus_one == pytest.approx(-1.0, abs=1e-10)
    # derivative: finite differences of the value
    s = np.linspace(-c * 0.99, c * 0.99, 41)
    fd = (kernel.value(s + 1e-6) - kernel.value(s - 1e-6)) / 2e-6
    assert np.allclose(kernel.derivative(s), fd, rtol=1e-6, atol=1e-6)
    # the stencil's one-pass pair is the two functions, also at and beyond the cutoff
    s = np.concatenate([np.linspace(-1.5 * c, 1.5 * c, 301), [-c, c]])
    phi, dphi = kernel.value_and_derivative(s)
    assert np.allclose(phi, kernel.value(s), rtol=1e-14, atol=1e-15)
    assert np.allclose(dphi, kernel.derivative(s), rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda k: k.name)
def test_kernel_sums_to_one_on_the_grid_across_the_seam(kernel):
    """A disc anywhere, also within the cutoff of y = 0 or y = L: its grid weights sum
    to 1 (the images across the seam make up the rest), to the midpoint rule's error
    (:func:`_grid_bound`: 8e-6 for Lucy, 3e-4 for the Gaussian at h = w / 4)."""
    grid = AxialGrid.with_spacing(15.0, 0.25 * kernel.width, True)
    y = np.array([0.0, 0.013, 0.5, 7.3, 14.99, 15.0 - 1e-9, 14.8])
    st = stencil(grid, kernel, y)
    sums = st.smear(np.eye(y.size)).sum(axis=1) * grid.spacing
    bound = _grid_bound(kernel, grid.spacing)
    assert np.all(np.abs(sums - 1.0) <= bound), (sums - 1.0, bound)
    # the derivative weights sum to 0 (a displaced disc keeps its mass), to the midpoint
    # sum's error: phi' jumps by |phi'(c)| at the Gaussian's cut (at most |phi'(c)| h);
    # Lucy's third derivative jumps by 180 / c^4 in all, at most h^3 180 / c^4 max|B3| / 3!
    dsum = st.smear_gradient(np.eye(y.size)).sum(axis=1) * grid.spacing
    h, c = grid.spacing, kernel.cutoff
    dbound = 180 / c**4 * h**3 * (math.sqrt(3) / 36) / 6 if isinstance(kernel, Lucy) else 0.0
    assert np.all(np.abs(dsum) <= _kink(kernel) * h + dbound + 1e-12), dsum
    assert np.abs(dsum).max() > 0.2 * (_kink(kernel) * h + dbound)  # the bound is tight
    # an open bottom has no images: a disc at y = 0 keeps only its upper half
    open_grid = AxialGrid(grid.length, grid.n, False)
    half = stencil(open_grid, kernel, np.array([0.0])).smear(np.eye(1)).sum() * grid.spacing
    assert half == pytest.approx(0.5, abs=bound + 1e-12)


def test_the_gaussian_vanishes_continuously_at_its_cut():
    g = Gaussian(0.4)
    c = g.cutoff
    assert float(g.value(np.array([c * (1 - 1e-9)]))[0]) == pytest.approx(0.0, abs=1e-8)
    assert c == GAUSSIAN_CUTOFF_SIGMAS * 0.4


def _lattice_frame(nx: int, ny: int, d: float, y0: float = 0.0) -> Frame:
    x = (np.arange(nx) + 0.5) * d
    y = y0 + (np.arange(ny) + 0.5) * d
    xx, yy = np.meshgrid(x, y)
    n = xx.size
    r = np.full(n, 0.5 * d)
    return Frame(0, xx.ravel(), yy.ravel(), np.zeros(n), np.zeros(n), r, math.pi * r * r)


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda k: k.name)
def test_cg_mass_of_a_lattice_is_the_lattice_mass(kernel):
    """A square lattice (spacing d = 0.2, 5 across W = 1, 75 rows: a periodic tube
    filled): the CG density is the lattice's m / d^2 = pi / 4 at every grid point, the
    packing fraction pi / 4, the integral of the line mass the lattice's total mass."""
    d = 0.2
    frame = _lattice_frame(5, 75, d)
    geom = _tube()
    grid = AxialGrid.with_spacing(geom.length, 0.25 * kernel.width, True)
    f = coarse_grain_frame(frame, grid, kernel, geom)
    m = float(frame.mass[0])
    assert np.allclose(f["density"], m / d**2, rtol=2e-4)
    assert np.allclose(f["packing_fraction"], math.pi / 4, rtol=2e-4)
    assert np.allclose(f["number_density"], 1 / d**2, rtol=2e-4)
    total = f["mass_line"].sum() * grid.spacing
    assert total == pytest.approx(frame.mass.sum(), rel=_grid_bound(kernel, grid.spacing))
    # at rest: no kinetic stress, no temperature
    assert np.allclose(f["kinetic_stress_yy"], 0.0) and np.allclose(f["temperature"], 0.0)


def test_hopper_density_uses_the_local_width():
    """A hopper lattice block: density = line mass / W(y) with W = W0 + 2 y tan(theta)."""
    geom = geometry_from_section(
        {
            "kind": "hopper",
            "length": 15.0,
            "width": 1.0,
            "half_angle_deg": 10.0,
            "boundary": "periodic",
        }
    )
    frame = _lattice_frame(5, 10, 0.2, y0=5.0)
    k = Gaussian(0.4)
    grid = AxialGrid.with_spacing(15.0, 0.1, True)
    f = coarse_grain_frame(frame, grid, k, geom)
    assert np.allclose(f["density"] * geom.width_at(grid.y), f["mass_line"])
    assert not np.allclose(geom.width_at(grid.y), 1.0)


def _branch_integral(kernel, y, yi, yj, nodes: int = 64) -> np.ndarray:
    """Weinhart's int_0^1 phi(y - y_i + s (y_i - y_j)) ds by Gauss-Legendre."""
    s, w = np.polynomial.legendre.leggauss(nodes)
    s, w = 0.5 * (s + 1), 0.5 * w
    return (w * kernel.value(y[:, None] - yi + s * (yi - yj))).sum(axis=1)


def test_particle_centred_contact_stress_against_the_branch_integral():
    """Two discs pressed together along y (d = 0.19 between centres, force F). The
    particle-centred stress puts half of d F at each centre: the trapezoid rule for
    Weinhart's branch integral. Same integral over y (d F, exactly); locally it differs
    by the trapezoid's d^2 / 12 phi'' (2 % of the peak at w = 2 diameters); measured
    within 10 % of that prediction."""
    k = Gaussian(0.4)
    grid = AxialGrid.with_spacing(15.0, 0.01, True)
    yi, yj, force = 7.595, 7.405, 123.0  # disc i above j, pushed up by F
    dist = yi - yj
    w_i = 0.5 * dist * force  # each disc's W_yy
    frame = Frame(
        0,
        np.array([0.5, 0.5]),
        np.array([yi, yj]),
        np.zeros(2),
        np.zeros(2),
        np.full(2, 0.1),
        np.full(2, math.pi * 0.01),
        np.zeros(2),
        np.zeros(2),
        -np.array([[0.0, w_i, 0.0], [0.0, w_i, 0.0]]),  # LAMMPS's sign: S = -W
    )
    f = coarse_grain_frame(frame, grid, k, _tube())
    exact = dist * force * _branch_integral(k, grid.y, yi, yj)  # W = 1
    centred = f["contact_stress_yy"]
    assert centred.sum() * grid.spacing == pytest.approx(dist * force, rel=_grid_bound(k, 0.01))
    assert exact.sum() * grid.spacing == pytest.approx(dist * force, rel=_grid_bound(k, 0.01))
    peak = float(k.value(np.array([0.0]))[0])
    predicted = dist**2 / 12 * peak / k.width**2  # |phi''(0)| d^2 / 12 over phi(0)
    measured = np.max(np.abs(centred - exact)) / (dist * force * peak)
    assert measured == pytest.approx(predicted, rel=0.1)
    assert 0.015 < predicted < 0.025
    assert np.allclose(f["contact_stress_xx"], 0.0) and np.allclose(f["contact_stress_xy"], 0.0)


def test_kernel_errors_name_the_option():
    with pytest.raises(InputError, match="--cg-kernel"):
        make_kernel("box", 0.4)
    with pytest.raises(InputError, match="width"):
        make_kernel("lucy", -1.0)
    with pytest.raises(InputError, match="--cg-width"):
        stencil(AxialGrid(1.0, 10, True), Gaussian(0.4), np.array([0.5]))


def test_dataset_round_trips_through_netcdf_with_units(tmp_path):
    xr = pytest.importorskip("xarray")
    k = Lucy(0.3)
    geom = _tube()
    grid = AxialGrid.with_spacing(15.0, 0.1, True)
    frames = [_lattice_frame(5, 20, 0.2, y0=y0) for y0 in (1.0, 1.5)]
    per = [coarse_grain_frame(fr, grid, k, geom) for fr in frames]
    values = {name: np.stack([p[name] for p in per]) for name in CG_FIELDS}
    cg = CGFields(
        np.array([0.0, 0.1]),
        np.array([0, 100]),
        grid.y,
        geom.width_at(grid.y),
        values,
        k,
        grid,
        False,
    )
    ds = fields_dataset(None, cg)
    path = write_netcdf(ds, tmp_path / "fields.nc")
    back = xr.open_dataset(path, engine="h5netcdf")
    assert back["density"].dims == ("time", "y")
    assert back["density"].attrs["units"] == "g/cm^2"
    assert back.attrs["cg_kernel"] == "lucy"
    assert np.array_equal(back["density"].values, values["density"])
    back.close()
    # a new run into the directory removes fields.nc, its picture and a half-written
    # netCDF (RUN_OUTPUTS: a rerun left stale ones before)
    from granwaves.coarse.figure import CG_PICTURE
    from granwaves.rundir import RUN_OUTPUTS, clear_stale_outputs

    assert {path.name, CG_PICTURE} <= set(RUN_OUTPUTS)
    (tmp_path / CG_PICTURE).write_bytes(b"png")
    (tmp_path / f".{path.name}.tmp4242").write_bytes(b"half")
    clear_stale_outputs(tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_liggghts_refuses_dump_stress_and_the_default_hash_is_unchanged():
    from granwaves import api as gw
    from granwaves.engines.base import ENGINE_CAPABILITIES, check_capabilities

    tube = Path(__file__).resolve().parent.parent / "workflows" / "tube.toml"
    on = gw.load_scenario(tube, {"run.dump_stress": True})
    with pytest.raises(InputError, match="run.dump_stress"):
        check_capabilities("liggghts", ENGINE_CAPABILITIES["liggghts"], on.model)
    off = gw.load_scenario(tube, {"run.dump_stress": False})
    assert off.hash == gw.load_scenario(tube).hash != on.hash
    # the default's run id is the one from before the key existed (HASH_NEUTRAL_DEFAULTS)
    from granwaves.scenario import spec_hash

    without = {s: {k: v for k, v in t.items() if k != "dump_stress"} for s, t in off.spec.items()}
    assert spec_hash(without) == off.hash


def test_hopper_wall_force_resolved_on_each_wall():
    """Two discs at the two walls of a 10-degree hopper, each pushed by its wall along
    the inward normal (|F| = 50) and up along the wall (friction 20): per wall length
    (cos theta per unit height) and averaged over the two walls, the normal stress is
    50 cos theta phi and the shear 20 cos theta phi, whichever the side."""
    theta = math.radians(10.0)
    geom = geometry_from_section(
        {
            "kind": "hopper",
            "length": 15.0,
            "width": 1.0,
            "half_angle_deg": 10.0,
            "boundary": "periodic",
        }
    )
    y = np.array([5.0, 5.0])
    left_n, left_t = (
        np.array([math.cos(theta), math.sin(theta)]),
        np.array([-math.sin(theta), math.cos(theta)]),
    )
    right_n, right_t = (
        np.array([-math.cos(theta), math.sin(theta)]),
        np.array([math.sin(theta), math.cos(theta)]),
    )
    f = np.stack((50 * left_n + 20 * left_t, 50 * right_n + 20 * right_t))
    x = np.array([-5.0 * math.tan(theta) + 0.1, 1.0 + 5.0 * math.tan(theta) - 0.1])
    frame = Frame(
        0, x, y, np.zeros(2), np.zeros(2), np.full(2, 0.1), np.full(2, 0.0314), f[:, 0], f[:, 1]
    )
    k = Lucy(0.4)
    grid = AxialGrid.with_spacing(15.0, 0.05, True)
    out = coarse_grain_frame(frame, grid, k, geom)
    phi = 2 * k.value(grid.y - 5.0)  # two discs at y = 5
    assert np.allclose(out["wall_normal_stress"], 50 * math.cos(theta) * phi / 2, atol=1e-9)
    assert np.allclose(out["wall_shear_stress"], 20 * math.cos(theta) * phi / 2, atol=1e-9)
    assert np.allclose(out["wall_fy_line"], f[:, 1].sum() * phi / 2, atol=1e-9)
