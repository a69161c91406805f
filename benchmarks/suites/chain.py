"""Scaling with the number of blocks: a chain of n blocks, built and simulated.

Diagram: ``Sine -> Gain_1 -> ... -> Gain_n -> Integrator`` (kind ``gain``: n
algebraic blocks, one state) or ``Sine -> lag_1 -> ... -> lag_n`` with first-order
lags ``x' = (u - x) / tau`` as 1x1 ``StateSpace`` blocks (kind ``lag``: n states).
Each size runs in its own process (with a time limit), so one size never slows or
blocks another; a chain of 2 blocks runs first there, so that imports and first-use
costs are not counted.  Measured: build (adding the blocks, wiring, ``build()``), the
first simulate (derives and compiles, then runs) and a second simulate (runs) of
1 s; plotted log-log with a line of slope 1 for reference.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HELP = "build and simulate time of a chain of 10 .. 10000 blocks, plotted log-log"

DEFAULT_SIZES = (10, 100, 1000, 10000)
STOP_TIME_S = 1.0
#: Seconds one size may take (build + two runs) before it is reported as timed out.
SIZE_TIMEOUT_S = 600.0


def build_chain(n: int, kind: str) -> Any:
    """The chain diagram of ``n`` blocks of ``kind`` ("gain" or "lag")."""
    from blockrc import DiagramBuilder, Gain, Integrator, Sine, StateSpace

    b = DiagramBuilder(f"{kind}_chain_{n}")
    src = b.add(Sine("source", 1.0, frequency_hz=1.0))
    prev = src.output("y")
    for i in range(n):
        if kind == "gain":
            blk = b.add(Gain(f"g{i}", 1.0 + 1e-4))
        else:
            blk = b.add(StateSpace(f"lag{i}", [[-10.0]], [[10.0]], [[1.0]], [[0.0]]))
        b.connect(prev, blk.input("u"))
        prev = blk.output("y")
    if kind == "gain":
        end = b.add(Integrator("end"))
        b.connect(prev, end.input("u"))
        prev = end.output("y")
    b.export_output(prev, "y")
    return b.build()


def measure_one(n: int, kind: str) -> dict[str, Any]:
    """Build and simulate one chain in this process [s]."""
    from blockrc import simulate

    simulate(build_chain(2, kind), STOP_TIME_S)  # first-use costs (imports, CasADi start-up) not counted
    t0 = time.perf_counter()
    diagram = build_chain(n, kind)
    t1 = time.perf_counter()
    first = simulate(diagram, STOP_TIME_S)
    t2 = time.perf_counter()
    simulate(diagram, STOP_TIME_S)
    t3 = time.perf_counter()
    return {"n": n, "kind": kind, "build_s": t1 - t0, "first_simulate_s": t2 - t1, "second_simulate_s": t3 - t2,
            "y_end": float(first["y"][-1][0]), "engine": str(getattr(first, "engine", ""))}


def measure(n: int, kind: str, timeout_s: float = SIZE_TIMEOUT_S) -> dict[str, Any]:
    """One size in a fresh process, with a time limit."""
    cmd = [sys.executable, "-m", "benchmarks.suites.chain", str(n), kind]
    root = Path(__file__).resolve().parents[2]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, cwd=root, check=False)
    except subprocess.TimeoutExpired:
        return {"n": n, "kind": kind, "error": f"timed out after {timeout_s:g} s"}
    if proc.returncode != 0:
        return {"n": n, "kind": kind, "error": " | ".join(proc.stderr.strip().splitlines()[-3:]) or "failed"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    """Log-log plot of build, first and second simulate against n, per kind."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    styles = {"build_s": "o-", "first_simulate_s": "s-", "second_simulate_s": "^-"}
    for kind in sorted({r["kind"] for r in rows}):
        ok = [r for r in rows if r["kind"] == kind and "error" not in r]
        if not ok:
            continue
        ns = [r["n"] for r in ok]
        for key, style in styles.items():
            ax.loglog(ns, [r[key] for r in ok], style, label=f"{kind}: {key[:-2].replace('_', ' ')}")
    all_ok = [r for r in rows if "error" not in r]
    if all_ok:
        n0 = min(r["n"] for r in all_ok)
        n1 = max(r["n"] for r in all_ok)
        t0 = min(r["build_s"] for r in all_ok if r["n"] == n0)
        ax.loglog([n0, n1], [t0, t0 * n1 / n0], "k:", label="slope 1 (linear)")
    ax.set_xlabel("blocks in the chain")
    ax.set_ylabel("wall time [s]")
    ax.set_title(f"blockrc: chain of n blocks, {STOP_TIME_S:g} s simulated")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def add_arguments(parser: Any) -> None:
    parser.add_argument("--sizes", default=",".join(str(n) for n in DEFAULT_SIZES), metavar="N,M",
                        help="chain suite: chain lengths (default %(default)s)")
    parser.add_argument("--kinds", default="gain,lag", metavar="K",
                        help="chain suite: gain (one state) and/or lag (n states) (default %(default)s)")


def run(args: Any) -> dict[str, Any]:
    from tqdm import tqdm

    sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    todo = [(k, n) for k in kinds for n in sizes]
    rows = [measure(n, k) for k, n in tqdm(todo, desc="chains", unit="size", disable=args.no_progress, leave=False)]
    png = args.results_dir / "chain.png"
    plot(rows, png)
    doc = {"rows": rows, "stop_time_s": STOP_TIME_S, "plot": str(png)}
    (args.results_dir / "chain.json").write_text(json.dumps(doc, indent=2) + "\n")
    print(format_report(doc))
    print(f"wrote {png} and {args.results_dir / 'chain.json'}")
    return doc


def format_report(doc: dict[str, Any]) -> str:
    lines = [f"{'kind':5s} {'n':>6s} {'build [s]':>10s} {'1st sim [s]':>12s} {'2nd sim [s]':>12s}"
             f" {'build/n [ms]':>13s} {'1st/n [ms]':>11s}"]
    for r in doc["rows"]:
        if "error" in r:
            lines.append(f"{r['kind']:5s} {r['n']:6d}  {r['error']}")
            continue
        lines.append(f"{r['kind']:5s} {r['n']:6d} {r['build_s']:10.3f} {r['first_simulate_s']:12.3f} "
                     f"{r['second_simulate_s']:12.3f} {1e3 * r['build_s'] / r['n']:13.3f} "
                     f"{1e3 * r['first_simulate_s'] / r['n']:11.3f}")
    return "\n".join(lines)


if __name__ == "__main__":  # one size, in its own process: python -m benchmarks.suites.chain N KIND
    print(json.dumps(measure_one(int(sys.argv[1]), sys.argv[2])))
