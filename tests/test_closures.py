"""Measured closures (issue 26, item 4) and the theory fed with them (item 5), on
synthetic coarse-grained samples of known closures (no engine, a few seconds).

* the generalised eq:omega of granwaves.theory.measured reduces to the paper's
  eq:omega (dispersion.tube_omega) and eq:rekvel (tube.kinetic_speed) for Bagnold
  closures f = f_xy(p) V^2, sigma = (D/W) f_xx(p) V^2;
* its kinetic root's long-wave phase speed is J'(rho0) = V0 + rho0 dV0/drho;
* on synthetic data of known f(rho, V) and P(rho), the fitted laws recover the truth
  within their jackknife bands at the stated coverage (68 % bars with the t quantile
  of the replicates: between 60 % and 78 % of them cover over 100 draws), and so do V0
  and J' derived from them;
* the steady-state filter keeps balanced points and drops free-falling ones.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from granwaves.coarse.closures import (
    ClosureOptions,
    block_replicates,
    cell_sums,
    measure_closures,
    steady_samples,
)
from granwaves.coarse.prediction import predict
from granwaves.theory.dispersion import tube_omega
from granwaves.theory.laws import PowerLaw
from granwaves.theory.measured import measured_omega, uniform_flow
from granwaves.theory.tube import kinetic_speed

G, W = 981.0, 1.0
A0, A1 = 0.02, 0.2  # true f = (A0 + A1 rho) V^2


def true_f(rho, v):
    return (A0 + A1 * rho) * v**2


def true_v0(rho):
    return -np.sqrt(rho * G * W / (A0 + A1 * rho))


def true_sigma(rho, v=0.0):
    return 50.0 * rho + 400.0 * rho**3 + 0.0 * v


def true_kinetic_speed(rho):
    # J = rho V0(rho); V0' from f(rho, V0) = rho g W
    h = 1e-6
    return ((rho + h) * true_v0(rho + h) - (rho - h) * true_v0(rho - h)) / (2 * h)


class _Bagnold:
    """f = rho_B f_xy(p) V^2 (rho_B = 1, rho = p) with exact partials."""

    def __init__(self, law, factor=1.0):
        self.law, self.factor = law, factor

    def __call__(self, rho, v):
        return self.factor * self.law(rho) * v**2

    def d_rho(self, rho, v):
        return self.factor * self.law.derivative(rho) * v**2

    def d_v(self, rho, v):
        return self.factor * 2 * self.law(rho) * v


@pytest.mark.parametrize("m_xx", [-3.0, 1.5])
def test_measured_omega_is_the_papers_eq_omega_for_bagnold_closures(m_xx):
    f_xy, f_xx = PowerLaw(0.05, 1.2), PowerLaw(0.3, m_xx)
    D, p0 = 0.2, 0.4
    flow = uniform_flow(p0, _Bagnold(f_xy), _Bagnold(f_xx, D / W), W, G, v_range=(-500.0, -1e-3))
    assert flow.v0 == pytest.approx(-np.sqrt(p0 * G * W / f_xy(p0)), rel=1e-9)
    assert flow.kinetic_speed == pytest.approx(kinetic_speed(p0, f_xy, W, G), rel=1e-9)
    k = np.linspace(0.1, 20.0, 50)
    np.testing.assert_allclose(
        measured_omega(k, flow), tube_omega(k, p0, f_xx, f_xy, D, W, G), rtol=1e-9
    )


def test_kinetic_root_moves_at_j_prime_in_the_long_wave_limit():
    flow = uniform_flow(0.3, true_f, true_sigma, W, G, (-300.0, -1.0))
    omega = measured_omega(np.array([1e-5]), flow)
    assert omega[0, 0].real / 1e-5 == pytest.approx(true_kinetic_speed(0.3), rel=1e-5)
    assert flow.kinetic_speed == pytest.approx(true_kinetic_speed(0.3), rel=1e-6)


def synthetic_run(rng, n=8000, seed_bias=0.03):
    """Samples of one 'seed': densities, velocities scattered about V0(rho), an
    intermittent wall force (exponential, mean the law) and a noisy stress; each seed
    carries its own small bias (what the scatter between seeds has to cover)."""
    rho = rng.uniform(0.15, 0.65, n)
    v = true_v0(rho) * (1.0 + 0.25 * rng.standard_normal(n))
    bias_f, bias_s = 1.0 + seed_bias * rng.standard_normal(2)
    f = true_f(rho, v) * bias_f * rng.exponential(1.0, n)
    sigma = true_sigma(rho) * bias_s + 20.0 * rng.standard_normal(n)
    return {
        "rho": rho,
        "V": v,
        "f": f,
        "sigma": sigma,
        "rhoT": np.full(n, 1.0),
        "j": rho * v,
        "t": np.arange(n),
    }


OPTS = ClosureOptions(min_count=50)


def test_closures_recover_the_truth_within_their_bands_at_the_stated_coverage():
    rng = np.random.default_rng(2026)
    n_seeds, draws = 4, 100
    t68 = stats.t.ppf(0.5 + 0.6827 / 2, n_seeds - 1)
    points = [(0.25, true_v0(0.25)), (0.4, true_v0(0.4)), (0.55, 1.2 * true_v0(0.55))]
    hits = {"f": [], "P": [], "V0": [], "Jp": []}
    for _ in range(draws):
        reps = [cell_sums(synthetic_run(rng), OPTS) for _ in range(n_seeds)]
        c = measure_closures(reps, "seeds", OPTS)
        for rho, v in points:
            value, err = c.friction.band(rho, v)
            hits["f"].append(abs(value - true_f(rho, v)) < t68 * err)
            value, err = c.pressure.band(rho)
            hits["P"].append(abs(value - true_sigma(rho)) < t68 * err)
        p = predict(c, 0.4, W, G, 15.0)
        hits["V0"].append(
            abs(p.uniform_velocity.value - true_v0(0.4)) < t68 * p.uniform_velocity.err
        )
        hits["Jp"].append(
            abs(p.kinetic_speed.value - true_kinetic_speed(0.4)) < t68 * p.kinetic_speed.err
        )
    coverage = {k: float(np.mean(v)) for k, v in hits.items()}
    for name, cov in coverage.items():
        assert 0.60 <= cov <= 0.78, (name, coverage)


def test_one_seed_uses_time_blocks_and_says_so():
    rng = np.random.default_rng(7)
    samples = synthetic_run(rng, n=80000)
    reps = block_replicates(samples, OPTS)
    assert len(reps) == OPTS.blocks
    assert sum(r.count.sum() for r in reps) == samples["rho"].size
    c = measure_closures(reps, "time blocks of one run", OPTS)
    assert c.friction.replicate_kind == "time blocks of one run"
    value, err = c.friction.band(0.4, true_v0(0.4))
    assert abs(value - true_f(0.4, true_v0(0.4))) < 4 * err


def _dataset(wall_factor: float) -> xr.Dataset:
    """A uniform CG flow whose walls carry wall_factor times the weight."""
    nt, ny, rho, v = 60, 20, 0.4, -50.0
    full = np.full((nt, ny), 1.0)
    ds = xr.Dataset(
        {
            "density": (("time", "y"), rho * full),
            "velocity_y": (("time", "y"), v * full),
            "mass_line": (("time", "y"), rho * W * full),
            "wall_fy_line": (("time", "y"), wall_factor * rho * W * G * full),
            "kinetic_stress_yy": (("time", "y"), 10.0 * full),
            "contact_stress_yy": (("time", "y"), 5.0 * full),
            "temperature": (("time", "y"), 30.0 * full),
            "momentum_y": (("time", "y"), rho * v * full),
        },
        coords={"time": np.arange(nt) * 0.005, "y": np.arange(ny) * 0.1},
        attrs={"cg_contact_stress": 1, "gravity_cm_s2": G},
    )
    return ds


def test_the_r_filter_keeps_balanced_points_and_drops_free_fall():
    kept = steady_samples(_dataset(1.0), ClosureOptions(skip=0.1))
    assert kept["rho"].size == 54 * 20
    np.testing.assert_allclose(kept["sigma"], 15.0)
    np.testing.assert_allclose(kept["rhoT"], 0.4 * 30.0)
    assert steady_samples(_dataset(0.0), ClosureOptions())["rho"].size == 0  # free fall
    assert steady_samples(_dataset(0.0), ClosureOptions(r=np.inf))["rho"].size == 54 * 20


def test_no_contact_stress_is_refused():
    from granwaves.errors import InputError

    ds = _dataset(1.0)
    ds.attrs["cg_contact_stress"] = 0
    with pytest.raises(InputError, match="dump_stress"):
        steady_samples(ds)


def test_cell_comparison_tells_one_law_from_two():
    """compare_cells: two sets of seeds of one law give chi2/dof ~ 1; a friction 30 %
    larger in one of them is told apart (the locality test of the report)."""
    from granwaves.coarse.closures import compare_cells

    rng = np.random.default_rng(11)

    def point(scale: float):
        reps = []
        for _ in range(4):
            s = synthetic_run(rng, seed_bias=0.0)
            s["f"] = s["f"] * scale
            reps.append(cell_sums(s, OPTS))
        return measure_closures(reps, "seeds", OPTS)

    a, b, c = point(1.0), point(1.0), point(1.3)
    same, other = compare_cells(a, b), compare_cells(a, c)
    assert same.n_cells > 50
    assert 0.5 < same.chi2_dof < 2.0 and same.fraction_within_2sigma > 0.85
    assert other.chi2_dof > 3 * same.chi2_dof


def test_balance_density_is_where_the_walls_carry_the_weight():
    """Samples whose wall friction carries 0.6 + rho of the weight (<f> / (rho g W) =
    0.6 + rho: it crosses 1 at rho* = 0.4): rho* is found within its seeds' error and the
    uniform flow exists there (V0 near the law's); samples that carry more than the
    weight everywhere have no rho*."""
    from granwaves.coarse.balance import balance_density, predict_at_balance

    def crossing_run(rng):
        run = synthetic_run(rng)
        scale = np.sqrt((0.6 + run["rho"]) / 1.0625)  # <(1 + 0.25 z)^2> = 1.0625
        run["V"] = run["V"] * scale
        run["f"] = run["f"] * scale**2
        run["j"] = run["rho"] * run["V"]
        return run

    rng = np.random.default_rng(7)
    c = measure_closures([cell_sums(crossing_run(rng), OPTS) for _ in range(4)], "seeds", OPTS)
    rho_star, p = predict_at_balance(c, W, G, 15.0)
    assert 0 < rho_star.err < 0.03
    assert abs(rho_star.value - 0.4) < 3 * rho_star.err, rho_star
    assert p is not None and math.isfinite(p.uniform_velocity.value)
    assert p.uniform_velocity.value == pytest.approx(true_v0(rho_star.value), rel=0.1)
    plain = measure_closures([cell_sums(synthetic_run(rng), OPTS) for _ in range(4)], "seeds", OPTS)
    assert math.isnan(balance_density(plain, W, G).value)  # 1.06 of the weight everywhere
    assert predict_at_balance(plain, W, G, 15.0)[1] is None
