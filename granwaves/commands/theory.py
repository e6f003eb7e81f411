"""``granwaves theory``: dispersion relations, the continuum solver, tube and hopper formulas.

Sub-commands: ``dispersion`` (eq. ``eq:wk``), ``tube-dispersion`` (eq. ``eq:omega``),
``continuum`` (eq. ``eq:motion`` as in Fig. ``fig:dvsk``), ``tube`` (eq.
``eq:terminal`` ... eq. ``eq:tubesep``) and ``hopper`` (eq. ``eq:hopsol``,
eq. ``eq:hopgroup``). ``--json`` prints one JSON object and nothing else on stdout.
numpy and matplotlib are imported only inside :func:`run` (start-up speed).
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from granwaves.errors import InputError

# The imports of the command's work are inside its functions (measured start-up cost):
# granwaves.cli imports this module to build the parser, so `granwaves theory --help`
# takes 14 ms here, and would wait 132 ms more with them at the top
# (min of 7 timed imports, 2 cores).

_MODEL_KMAX = 20.0


def _add_json_plot(p: argparse.ArgumentParser, plot_help: str | None) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    if plot_help:
        p.add_argument("--plot", metavar="FILE.png", help=plot_help)


def _add_tube_material(p: argparse.ArgumentParser) -> None:
    p.add_argument("--p", type=float, required=True, help="packing fraction p (0 < p < 1)")
    p.add_argument("--W", type=float, default=1.0, help="tube width W (default 1.0)")
    p.add_argument("--g", type=float, default=981.0, help="gravity g (default 981.0)")
    p.add_argument("--fxy", type=float, required=True, help="f_xy(p) = FXY * p^MXY: coefficient")
    p.add_argument("--mxy", type=float, default=0.0, help="f_xy exponent (default 0)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="theory_command", metavar="SUBCOMMAND", required=True)

    d = sub.add_parser("dispersion", help="omega(k) of eq:wk for the force eq:force")
    d.add_argument("--mu", type=float, required=True, help="exponent mu of v in eq:force")
    d.add_argument("--nu", type=float, required=True, help="exponent nu of rho in eq:force")
    d.add_argument("--k", type=float, required=True, help="wavenumber k")
    d.add_argument("--kmax", type=float, default=None, help="stability scan up to k (default 20)")
    d.add_argument("--nk", type=int, default=400, help="wavenumbers in the scan (default 400)")
    _add_json_plot(d, "draw phase speed and growth rate against k")

    td = sub.add_parser("tube-dispersion", help="omega(k) of eq:omega for a uniform tube flow")
    td.add_argument("--k", type=float, required=True, help="wavenumber k (1/length)")
    _add_tube_material(td)
    td.add_argument("--D", type=float, default=0.2, help="particle diameter D (default 0.2)")
    td.add_argument("--fxx", type=float, required=True, help="f_xx(p) = FXX * p^MXX: coefficient")
    td.add_argument("--mxx", type=float, default=0.0, help="f_xx exponent (default 0)")
    td.add_argument("--kmax", type=float, default=None, help="scan up to k (default 10/D)")
    td.add_argument("--nk", type=int, default=400, help="wavenumbers in the scan (default 400)")
    _add_json_plot(td, "draw phase speed and growth rate against k")

    c = sub.add_parser("continuum", help="integrate eq:motion with eq:force (Fig. dvsk)")
    c.add_argument("--mu", type=float, required=True, help="exponent mu of v in eq:force")
    c.add_argument("--nu", type=float, required=True, help="exponent nu of rho in eq:force")
    c.add_argument("--length", type=float, default=10.0, help="periodic domain (default 10)")
    c.add_argument("--dx", type=float, default=0.01, help="grid spacing (default 0.01)")
    c.add_argument("--dt", type=float, default=0.001, help="time step (default 0.001, the paper's)")
    c.add_argument("--t-end", type=float, default=4.0, help="run time (default 4)")
    c.add_argument("--amplitude", type=float, default=0.01, help="pulse height (default 0.01)")
    c.add_argument("--width", type=float, default=0.25, help="Gaussian pulse sigma (default 0.25)")
    c.add_argument("--center", type=float, default=None, help="pulse centre (default length/4)")
    c.add_argument("--asselin", type=float, default=0.01, help="Robert-Asselin alpha (0.01)")
    c.add_argument(
        "--grid-damping", type=float, default=20.0, help="damping rate of the k = pi/dx mode (20)"
    )
    _add_json_plot(c, "space-time picture of rho like Fig. dvsk (x across, time down)")

    t = sub.add_parser("tube", help="v_s, U(p) and stagnant zones in a vertical tube")
    _add_tube_material(t)
    t.add_argument("--rhoB", type=float, default=1.0, help="material density rho_B (default 1)")
    t.add_argument("--mu", type=float, default=0.0, help="static friction coefficient (default 0)")
    t.add_argument("--Ps", type=float, default=0.0, help="static pressure P_s (default 0)")
    t.add_argument("--fyy", type=float, default=None, help="f_yy(p) = FYY * p^MYY (with --mu)")
    t.add_argument("--myy", type=float, default=0.0, help="f_yy exponent (default 0)")
    _add_json_plot(t, None)

    h = sub.add_parser("hopper", help="steady hopper flow eq:hopsol and U_h of eq:hopgroup")
    h.add_argument("--p", type=float, required=True, help="packing fraction p_o (0 < p < 1)")
    h.add_argument("--W0", type=float, default=1.0, help="bottom width W_o (default 1.0)")
    h.add_argument("--g", type=float, default=981.0, help="gravity g (default 981.0)")
    h.add_argument("--D", type=float, default=0.2, help="particle diameter D (default 0.2)")
    h.add_argument("--fxy", type=float, required=True, help="f_xy^o of f_xy = f_xy^o p^m")
    h.add_argument("--fxx", type=float, required=True, help="f_xx^o of f_xx = f_xx^o p^m")
    h.add_argument("--m", type=float, required=True, help="exponent m (not 1 or 3)")
    h.add_argument("--theta-deg", type=float, default=1.0, help="half angle theta (default 1 deg)")
    h.add_argument("--x", type=float, default=1.0, help="height x for U_h (default 1.0)")
    _add_json_plot(h, None)


# --------------------------------------------------------------------------- output


def _clean(obj):
    """JSON-safe: numpy scalars -> float, NaN/inf -> None, tuples -> lists."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if type(obj).__name__ == "bool_":  # numpy bool, without importing numpy here
        return bool(obj)
    if isinstance(obj, int):
        return obj
    try:
        value = float(obj)
    except (TypeError, ValueError):
        return str(obj)
    return value if math.isfinite(value) else None


def _emit(args, payload: dict, lines: list[str]) -> int:
    if args.json:
        sys.stdout.write(json.dumps(_clean(payload)) + "\n")
    else:
        sys.stdout.write("\n".join(lines) + "\n")
    return 0


def _fmt(value) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.6g}"


def _pair(z) -> list[float]:
    return [float(z.real), float(z.imag)]


# --------------------------------------------------------------------------- sub-commands


def _stability_payload(k: float, omega_at_k, scan, names=("kinetic", "dynamic")) -> dict:
    with_k = k != 0
    return {
        "omega": [_pair(w) for w in omega_at_k],
        "branches": list(names),
        "phase_speed": [float(w.real) / k if with_k else None for w in omega_at_k],
        "growth": [float(w.imag) for w in omega_at_k],
        "unstable": scan.unstable,
        "marginal": scan.marginal,
        "max_growth": scan.max_growth,
        "k_at_max_growth": scan.k_at_max_growth,
        "branch_at_max_growth": scan.branch_at_max_growth,
        "scan": {"k_min": float(scan.k[0]), "k_max": float(scan.k[-1]), "n": int(scan.k.size)},
    }


def _stability_lines(payload: dict) -> list[str]:
    lines = []
    for name, w, c in zip(
        payload["branches"], payload["omega"], payload["phase_speed"], strict=True
    ):
        lines.append(
            f"  {name:8s} omega = {w[0]:.6g} {w[1]:+.6g}i"
            f"   phase speed {_fmt(c)}   growth {w[1]:.6g}"
        )
    s = payload["scan"]
    verdict = (
        "UNSTABLE" if payload["unstable"] else ("marginal" if payload["marginal"] else "stable")
    )
    lines.append(
        f"  k in ({s['k_min']:.3g}, {s['k_max']:.3g}]: {verdict}; max Im omega = "
        f"{payload['max_growth']:.6g} at k = {payload['k_at_max_growth']:.4g} "
        f"({payload['branch_at_max_growth']} branch)"
    )
    return lines


def _run_dispersion(args) -> int:
    # lazy: granwaves.theory +119 ms at import (bench_imports.py)
    from granwaves.theory import dispersion as dsp

    k = args.k
    omega_k = dsp.model_omega(k, args.mu, args.nu)
    grid = dsp.wavenumber_grid(args.kmax if args.kmax is not None else _MODEL_KMAX, args.nk)
    omega = dsp.model_omega(grid, args.mu, args.nu)
    names = dsp.model_branch_names(args.mu)
    scan = dsp.stability(grid, omega, names=names)
    payload = {"model": "eq:force", "mu": args.mu, "nu": args.nu, "k": k}
    payload.update(_stability_payload(k, omega_k, scan, names))
    if args.mu != 0:
        k_small = 1e-6
        payload["kinetic_speed"] = dsp.model_kinetic_speed(args.mu, args.nu)
        payload["long_wave_phase_speed"] = float(
            dsp.model_omega(k_small, args.mu, args.nu)[0].real / k_small
        )
    else:
        payload["kinetic_speed"] = None  # v is not fixed by eq:uniform when mu = 0
    title = f"eq:wk, mu = {args.mu:g}, nu = {args.nu:g}"
    payload["plot"] = _maybe_plot(args, grid, omega, title, names)
    lines = [f"eq:wk (force eq:force), mu = {args.mu:g}, nu = {args.nu:g}, k = {k:g}:"]
    lines += _stability_lines(payload)
    lines.append(f"  kinetic speed (mu - nu + 1)/mu = {_fmt(payload['kinetic_speed'])} (eq:kvel2)")
    if payload["plot"]:
        lines.append(f"  plot: {payload['plot']}")
    return _emit(args, payload, lines)


def _maybe_plot(args, grid, omega, title: str, names=("kinetic", "dynamic")):
    if not getattr(args, "plot", None):
        return None
    # lazy: granwaves.theory.figures +83 ms at import (bench_imports.py)
    from granwaves.theory.figures import plot_dispersion

    return str(plot_dispersion(grid, omega, args.plot, title, names))


def _power(coefficient: float, exponent: float):
    # lazy: granwaves.theory.laws +11 ms at import (bench_imports.py)
    from granwaves.theory.laws import PowerLaw

    return PowerLaw(coefficient, exponent)


def _run_tube_dispersion(args) -> int:
    # lazy: granwaves.theory +119 ms at import (bench_imports.py)
    from granwaves.theory import dispersion as dsp
    from granwaves.theory import tube

    fxx, fxy = _power(args.fxx, args.mxx), _power(args.fxy, args.mxy)
    law_args = (args.p, fxx, fxy, args.D, args.W, args.g)
    flow = dsp.tube_flow(*law_args)
    omega_k = dsp.tube_omega(args.k, *law_args)
    kmax = args.kmax if args.kmax is not None else (10.0 / args.D if args.D > 0 else 50.0)
    grid = dsp.wavenumber_grid(kmax, args.nk)
    omega = dsp.tube_omega(grid, *law_args)
    scan = dsp.stability(grid, omega)
    k_small = 1e-6 * kmax
    payload = {"model": "eq:omega", "p": args.p, "k": args.k, "v0": flow.v0}
    payload.update(_stability_payload(args.k, omega_k, scan))
    payload["kinetic_speed"] = tube.kinetic_speed(args.p, fxy, args.W, args.g)
    payload["long_wave_phase_speed"] = float(dsp.tube_omega(k_small, *law_args)[0].real / k_small)
    payload["plot"] = _maybe_plot(args, grid, omega, f"eq:omega, p = {args.p:g}")
    lines = [f"eq:omega (tube), p = {args.p:g}, v0 = {flow.v0:.6g}, k = {args.k:g}:"]
    lines += _stability_lines(payload)
    lines.append(f"  U(p) of eq:rekvel = {payload['kinetic_speed']:.6g}")
    if payload["plot"]:
        lines.append(f"  plot: {payload['plot']}")
    return _emit(args, payload, lines)


def _run_continuum(args) -> int:
    # lazy: granwaves.theory.continuum +109 ms at import (bench_imports.py)
    from granwaves.theory.continuum import ContinuumSetup, run_and_measure

    setup = ContinuumSetup(
        mu=args.mu,
        nu=args.nu,
        length=args.length,
        dx=args.dx,
        dt=args.dt,
        t_end=args.t_end,
        amplitude=args.amplitude,
        width=args.width,
        center=args.length / 4 if args.center is None else args.center,
        asselin=args.asselin,
        grid_damping=args.grid_damping,
    )
    run, result = run_and_measure(setup)
    payload = result.as_dict()
    payload["plot"] = None
    if args.plot:
        # lazy: granwaves.theory.figures +83 ms at import (bench_imports.py)
        from granwaves.theory.figures import plot_space_time

        title = f"eq:motion, mu = {args.mu:g}, nu = {args.nu:g} (Fig. dvsk)"
        payload["plot"] = str(plot_space_time(run.x, run.t, run.rho, args.plot, title))
    g = result.grid
    lines = [
        f"eq:motion + eq:force, mu = {args.mu:g}, nu = {args.nu:g}: staggered leapfrog, "
        f"L = {g['length']:g}, dx = {g['dx']:g}, dt = {g['dt']:g} (Courant {g['courant']:.3g}), "
        f"t = 0..{result.t_stop:g} ({result.stop_reason})",
        f"  pulse speed (kinetic branch)    {_fmt(result.pulse_speed)}"
        f"   theory (mu - nu + 1)/mu = {_fmt(result.kinetic_speed)} (eq:kvel2)",
        f"  growth rate ({result.least_stable_branch} branch)  {_fmt(result.growth_rate)}"
        f"   theory max Im omega = {_fmt(result.theory_growth_rate)} (eq:wk)",
        f"  wave speed  ({result.least_stable_branch} branch)  {_fmt(result.wave_speed)}"
        f"   theory Re omega / k = {_fmt(result.theory_wave_speed)}",
        f"  measured over t in [{result.linear_window[0]:.3g}, {result.linear_window[1]:.3g}]"
        f"; pattern speed at the end {_fmt(result.final_pattern_speed)}",
    ]
    if payload["plot"]:
        lines.append(f"  plot: {payload['plot']}")
    return _emit(args, payload, lines)


def _run_tube(args) -> int:
    # lazy: granwaves.theory +13 ms at import (bench_imports.py)
    from granwaves.theory import tube

    fxy = _power(args.fxy, args.mxy)
    vs = tube.steady_velocity(args.p, fxy, args.W, args.g)
    payload = {
        "p": args.p,
        "W": args.W,
        "g": args.g,
        "rho_B": args.rhoB,
        "v_s": vs,
        "flux": tube.flux(args.p, fxy, args.W, args.g, args.rhoB),
        "U": tube.kinetic_speed(args.p, fxy, args.W, args.g),
        "static_friction": None,
    }
    lines = [
        f"tube, p = {args.p:g}, W = {args.W:g}, g = {args.g:g},"
        f" f_xy = {args.fxy:g} p^{args.mxy:g}:",
        f"  v_s (eq:terminal) = {vs:.6g}   j = rho_B p v_s = {payload['flux']:.6g}",
        f"  U = dj/drho (eq:rekvel) = {payload['U']:.6g}",
    ]
    if args.mu < 0:
        raise InputError(f"mu = {args.mu:g} must be >= 0")
    if args.mu > 0:
        if args.fyy is None:
            raise InputError("--fyy is required with --mu > 0 (v_c and D(p) need f_yy)")
        fyy = _power(args.fyy, args.myy)
        static = {"mu": args.mu, "P_s": args.Ps, "f_yy": [args.fyy, args.myy]}
        if not tube.flows(args.p, args.W, args.g, args.mu, args.Ps, args.rhoB):
            static["regime"] = "static column"
            lines.append(f"  mu = {args.mu:g}, P_s = {args.Ps:g}: rho g W <= mu P_s, static column")
        else:
            zones = tube.stagnant_zones(
                args.p, fxy, fyy, args.W, args.g, args.mu, args.Ps, args.rhoB
            )
            static["regime"] = "stagnant zones"
            static.update(zones.as_dict())
            lines += [
                f"  mu = {args.mu:g}, P_s = {args.Ps:g}:"
                f" v_s' (eq:rekvelmu) = {zones.v_s_prime:.6g}",
                f"  v_c = {zones.v_c:.6g} (printed form: {zones.v_c_as_printed:.6g}),"
                f" gamma = {zones.gamma:.6g}",
                f"  stagnant-zone spacing D(p) (eq:tubesep) = {zones.spacing:.6g}"
                f" (with the printed gamma: {zones.spacing_as_printed:.6g})",
            ]
        payload["static_friction"] = static
    return _emit(args, payload, lines)


def _run_hopper(args) -> int:
    # lazy: granwaves.theory +84 ms at import (bench_imports.py)
    from granwaves.theory import hopper

    model = hopper.HopperModel(
        W0=args.W0, g=args.g, D=args.D, f_xy0=args.fxy, f_xx0=args.fxx, m=args.m
    )
    state = hopper.steady_state(args.p, model)
    theta = math.radians(args.theta_deg)
    speeds = hopper.wave_speeds(args.p, model, theta, args.x)
    res_steady = [abs(r) for x in (0.0, args.x) for r in hopper.hopsteady_residual(state, model, x)]
    res_2 = [abs(r) for r in hopper.hopsteady2_residual(state, model)]
    res_full = [abs(r) for r in hopper.hop1_residual(state, model, theta, args.x)]
    payload = {
        "p0": args.p,
        "m": args.m,
        "theta": theta,
        **state.as_dict(),
        "residual_hopsteady": max(res_steady),
        "residual_hopsteady2": max(res_2),
        "residual_hop1_at_theta": max(res_full),
        **{k: v for k, v in speeds.as_dict().items() if k != "theta"},
    }
    lines = [
        f"hopper, p_o = {args.p:g}, W_o = {args.W0:g}, m = {args.m:g},"
        f" theta = {args.theta_deg:g} deg:",
        f"  v_s = {state.v_s:.6g}; eq:hopsol: A_o = {state.A0:.6g}, A_1 = {state.A1:.6g}"
        f" (printed (m-2) form: {_fmt(state.A1_as_printed)}), B_o = {state.B0:.6g}, B_1 = 0",
        f"  residuals: eq:hopsteady {max(res_steady):.2e}, eq:hopsteady2 {max(res_2):.2e},"
        f" eq:hop1 at theta {max(res_full):.2e} (O(theta^2))",
        f"  at x = {args.x:g} (local p = {speeds.p_local:.6g}): U_h (eq:hopgroup) = "
        f"{speeds.U_h:.6g}, U_t = {speeds.U_t:.6g}, C = (U_h - U_t)/theta = {_fmt(speeds.C)}",
    ]
    return _emit(args, payload, lines)


_RUNNERS = {
    "dispersion": _run_dispersion,
    "tube-dispersion": _run_tube_dispersion,
    "continuum": _run_continuum,
    "tube": _run_tube,
    "hopper": _run_hopper,
}


#: image formats matplotlib's Agg/PDF/SVG backends write (--plot FILE.<suffix>)
PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff", ".webp")


def check_plot_path(plot: str | None) -> None:
    """``--plot FILE``: a known image suffix, its folder made (or an InputError)."""
    if not plot:
        return
    # lazy: pathlib +4.8 ms at import (bench_imports.py)
    from pathlib import Path

    path = Path(plot)
    if path.suffix.lower() not in PLOT_SUFFIXES:
        raise InputError(
            f"--plot {plot}: unknown image suffix {path.suffix or '(none)'!r}; "
            f"use one of {', '.join(PLOT_SUFFIXES)}"
        )
    path.parent.mkdir(parents=True, exist_ok=True)  # OSError -> exit 2 naming it


def run(args) -> int:
    check_plot_path(getattr(args, "plot", None))
    return _RUNNERS[args.theory_command](args)
