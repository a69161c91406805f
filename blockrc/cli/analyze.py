"""``blockrc analyze``: condition (13) of the repetitive loop, and the real loop's rate.

``blockrc analyze [--degree D] [--r R | --exact] [--kp K] [--T T] [--json FILE]``
checks condition (13), ``|L(e^{j omega T}) - 1| < 1`` on ``[0, pi/T]``, for
``L(z) = H(z) Kp z^m Z{H0 M^d}`` (:mod:`blockrc.analysis.condition13`), prints
the maximum, where it occurs, the margin, the Kp range, and whether the result
is certified on the whole interval, and writes
``{"degree", "r", "kp", "T", "max_abs_L_minus_1", "omega_at_max", "certified",
"method", ...}`` to ``FILE``.

``--lifted --gamma G --seed S`` also linearises the nonlinear arm loop of
Fig. 2 along its converged orbit (:mod:`blockrc.paper.analysis.lifted_map`),
simulates it and adds ``{"spectral_radius", "norm2", "predicted_rate",
"simulated_rate", "a_priori_rate", ...}`` (rates over ``--cycles A B``,
default 6 10; :mod:`blockrc.paper.analysis.convergence` defines them).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Sequence

from .errors import CommandLineError

HELP = "check condition (13) of the repetitive loop (certified) and, with --lifted, the real loop's rate"
MODEL_OPTIONS = False


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc analyze``."""
    parser.add_argument("--degree", type=int, default=3, metavar="D", help="spline degree d, odd (default 3)")
    fir = parser.add_mutually_exclusive_group()
    fir.add_argument("--r", type=int, default=None, metavar="R", help="FIR truncation |i| <= R (default 4)")
    fir.add_argument("--exact", action="store_true", help="exact inverse H = 1/W instead of the FIR")
    parser.add_argument("--kp", type=float, default=1.0, metavar="K", help="learning gain Kp (default 1)")
    parser.add_argument("--T", type=float, default=0.5, metavar="T", dest="T", help="knot span T [s] (default 0.5)")
    parser.add_argument("--json", type=Path, metavar="FILE", help="write the results as JSON")
    parser.add_argument("--lifted", action="store_true", help="also analyse the real (nonlinear, uncertain) arm loop")
    parser.add_argument("--gamma", type=float, default=0.5, metavar="G", help="uncertainty level (default 0.5)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the uncertainty draw (default 0)")
    parser.add_argument(
        "--cycles", type=int, nargs=2, default=(6, 10), metavar=("A", "B"),
        help="cycles whose via-point errors give the rates (default 6 10)",
    )


def analyze(args: argparse.Namespace) -> dict[str, Any]:
    """Compute everything ``blockrc analyze`` reports, as a JSON-ready dict."""
    from ..analysis import LoopFunction, check_condition_13, kp_range

    if args.exact and args.lifted:
        raise CommandLineError(
            "--lifted needs a truncated FIR", found="--exact", hint="give --r R (the arm loop of Fig. 2 uses r = 4)"
        )
    r = 4 if args.r is None else args.r
    loop = (
        LoopFunction.exact(args.degree, args.kp, args.T) if args.exact
        else LoopFunction.truncated(args.degree, r, args.kp, args.T)
    )
    c13 = check_condition_13(loop)
    gains = kp_range(loop)
    out: dict[str, Any] = {
        "degree": c13.degree, "r": c13.r, "kp": c13.kp, "T": c13.T,
        "max_abs_L_minus_1": c13.max_abs_L_minus_1, "omega_at_max": c13.omega_at_max,
        "certified": c13.certified, "method": c13.method,
        "satisfied": c13.satisfied, "margin": c13.margin, "bernstein_bound": c13.bernstein_bound,
        "python_control_grid_max": c13.grid_max,
        "kp_range": None if gains.empty else [gains.low, gains.high],
    }
    if args.lifted:
        from ..paper.analysis.convergence import compare_rates
        from ..paper import PaperCase

        first, last = args.cycles
        case = PaperCase.from_file().with_(degree=args.degree, fir_r=r, kp=args.kp, knot_span_s=args.T)
        cmp = compare_rates(case, args.gamma, args.seed, first, last)
        out.update({
            "gamma": cmp.gamma, "seed": cmp.seed, "spectral_radius": cmp.spectral_radius, "norm2": cmp.norm2,
            "predicted_rate": cmp.predicted_rate, "simulated_rate": cmp.simulated_rate,
            "a_priori_rate": cmp.a_priori_rate, "error_map_spectral_radius": cmp.error_map_spectral_radius,
            "rate_cycles": [first, last], "simulated_via_errors": list(cmp.simulated_errors),
            "predicted_via_errors": list(cmp.predicted_errors),
        })
    return out


def summary(out: dict[str, Any]) -> str:
    """Human-readable lines of the results."""
    fir = "exact inverse" if out["r"] is None else f"r = {out['r']}"
    verdict = "holds" if out["satisfied"] else "VIOLATED"
    lines = [
        f"condition (13), d = {out['degree']}, {fir}, Kp = {out['kp']:g}, T = {out['T']:g} s: {verdict}",
        f"  max |L - 1|       = {out['max_abs_L_minus_1']:.12g}  at omega = {out['omega_at_max']:.6g} rad/s",
        f"  margin            = {out['margin']:.6g}",
        f"  certified         = {str(out['certified']).lower()}  (rigorous bound {out['bernstein_bound']:.6g})",
        f"  python-control    = {out['python_control_grid_max']:.12g}  (grid maximum)",
        "  Kp range          = " + ("none" if out["kp_range"] is None else f"({out['kp_range'][0]:g}, {out['kp_range'][1]:.6f})"),
        f"  method            : {out['method']}",
    ]
    if "spectral_radius" in out:
        a, b = out["rate_cycles"]
        lines += [
            f"real loop (Fig. 2), gamma = {out['gamma']:g}, seed = {out['seed']}:",
            f"  spectral radius   = {out['spectral_radius']:.6g}  (asymptotic rate per cycle)",
            f"  ||I + Kp G||_2    = {out['norm2']:.6g}  (steady-state lifted error map)",
            f"  predicted rate    = {out['predicted_rate']:.6g}  (cycles {a}..{b}, linear lifted model)",
            f"  simulated rate    = {out['simulated_rate']:.6g}",
            f"  a priori rate     = {out['a_priori_rate']:.6g}  (linear model from the start of learning)",
        ]
    return "\n".join(lines)


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Run ``blockrc analyze``."""
    out = analyze(args)
    print(summary(out))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0
