"""State events: the bouncing ball in blockrc beside scipy's solve_ivp with terminal events.

The ball of ``models/bouncing_ball.py`` (g = 9.81, h0 = 1 m, e = 0.8, rest below
0.01 m/s) over 20 s at rtol 1e-8: blockrc's compiled path (CVODES, crossings
located by the scheduler) against ``scipy.integrate.solve_ivp`` with a terminal
event, restarted after every impact (the usual way to write it with scipy), at the
same tolerances. Both impact sequences are compared with the closed form. Also
the wall time until the Zeno ball (no rest rule) stops with ``ZenoError``.
Writes ``events.json``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

HELP = "bouncing ball over 20 s: blockrc's located state events vs solve_ivp with terminal events"

G, H0, E, REST = 9.81, 1.0, 0.8, 0.01
STOP = 20.0
RTOL, ATOL = 1e-8, 1e-10


def closed_form() -> np.ndarray:
    v = np.sqrt(2 * G * H0)
    times = [np.sqrt(2 * H0 / G)]
    while E * v >= REST:
        v *= E
        times.append(times[-1] + 2 * v / G)
    return np.array(times)


def scipy_ball(method: str) -> np.ndarray:
    """Impacts with solve_ivp: a terminal event at h = 0 (falling), restart with v -> -e v."""

    def f(t: float, y: np.ndarray) -> list[float]:
        return [y[1], -G]

    def impact(t: float, y: np.ndarray) -> float:
        return y[0]

    impact.terminal = True  # type: ignore[attr-defined]
    impact.direction = -1  # type: ignore[attr-defined]
    t, y = 0.0, np.array([H0, 0.0])
    impacts = []
    while t < STOP:
        sol = solve_ivp(f, (t, STOP), y, method=method, events=impact, rtol=RTOL, atol=ATOL)
        if sol.status != 1:
            break
        t = float(sol.t_events[0][0])
        v = float(sol.y_events[0][0][1])
        impacts.append(t)
        if E * abs(v) < REST:
            break  # at rest from here on
        y = np.array([0.0, -E * v])
        # leave the floor: the event must not fire again at the restart instant
    return np.array(impacts)


def blockrc_ball() -> tuple[Any, Any]:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "models"))
    import bouncing_ball  # noqa: PLC0415

    from blockrc import simulate

    diagram = bouncing_ball.build(H0, E, G, REST)

    def run() -> np.ndarray:
        r = simulate(diagram, STOP, rtol=RTOL, atol=ATOL)
        return np.array([float(e) for e in r.events if e.kind == "state"])

    return diagram, run


def zeno_seconds(path: str) -> float:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "models"))
    import bouncing_ball  # noqa: PLC0415

    from blockrc import simulate
    from blockrc.errors import ZenoError

    start = time.perf_counter()
    try:
        simulate(bouncing_ball.build(H0, E, G, 0.0), STOP, engine=path)
    except ZenoError:
        return time.perf_counter() - start
    return float("nan")


def add_arguments(parser: Any) -> None:
    pass


def _median(fn: Any, repeats: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(max(1, repeats)):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times)), out


def run(args: Any) -> dict[str, Any]:
    repeats = int(getattr(args, "repeats", 5) or 5)
    exact = closed_form()
    start = time.perf_counter()
    _, blockrc_run = blockrc_ball()
    blockrc_run()  # first run: builds the fused functions and the integrator
    first_s = time.perf_counter() - start
    rows: dict[str, Any] = {}
    t_b, imp_b = _median(blockrc_run, repeats)
    rows["blockrc compiled (CVODES, located events)"] = (t_b, imp_b)
    for method in ("RK45", "DOP853", "LSODA"):
        t_s, imp_s = _median(lambda m=method: scipy_ball(m), repeats)
        rows[f"scipy solve_ivp {method} + terminal events"] = (t_s, imp_s)
    print(f"bouncing ball, {STOP:g} s, rtol {RTOL:g}, atol {ATOL:g}; {len(exact)} impacts in the closed form; "
          f"median of {repeats}")
    print(f"{'row':48s} {'median [s]':>11s} {'x blockrc':>10s} {'impacts':>8s} {'max |t - exact| [s]':>20s}")
    doc: dict[str, Any] = {"stop_s": STOP, "rtol": RTOL, "atol": ATOL, "impacts_exact": len(exact), "rows": {},
                           "blockrc_first_run_s": first_s}
    for name, (t, imp) in rows.items():
        n = min(len(imp), len(exact))
        err = float(np.max(np.abs(imp[:n] - exact[:n]))) if n else float("nan")
        print(f"{name:48s} {t:11.4f} {t / t_b:10.1f} {len(imp):8d} {err:20.2e}")
        doc["rows"][name] = {"median_s": t, "ratio_to_blockrc": t / t_b, "impacts": len(imp), "max_error_s": err}
    best_peer = min(v["median_s"] for k, v in doc["rows"].items() if k.startswith("scipy"))
    doc["speedup_vs_fastest_scipy"] = best_peer / t_b
    ratio = best_peer / t_b
    verdict = f"blockrc is {ratio:.1f}x faster than" if ratio >= 1 else f"blockrc is {1 / ratio:.1f}x slower than"
    print(f"{verdict} the fastest solve_ivp row (target: 10x faster; first run incl. build: {first_s:.3f} s)")
    for path in ("compiled", "interpreted"):
        doc[f"zeno_{path}_s"] = z = zeno_seconds(path)
        print(f"Zeno ball (no rest rule) stops with ZenoError after {z:.2f} s wall on the {path} path")
    out = args.results_dir / "events.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {out}")
    return doc
