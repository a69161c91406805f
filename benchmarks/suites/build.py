"""Build + compile time of the paper's RC diagram, cold (fresh process) and warm.

*cold*: a new Python process imports blockrc, builds the diagram and simulates it
twice; run twice in a row, so a cache kept on disk across runs would show in the
second process.  *warm*: in this process, a new diagram object is built and
simulated twice, ``repeats`` times.  ``compile ~ first simulate - second simulate``
(the first run of a diagram derives its per-block functions, the fused graph and
the integrator).  With ``jit`` also the same with ``SimulationOptions(jit=True)``
(C generated and compiled by gcc).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HELP = "build + compile time of the paper's diagram, cold (new process) and warm"

#: Run in a fresh interpreter: prints one JSON line of timings.
_COLD_SCRIPT = r"""
import json, sys, time
t0 = time.perf_counter()
from blockrc import simulate
from blockrc.paper import PaperCase
from blockrc.paper.runs import build_scheme
from blockrc.simulation import SimulationOptions
t1 = time.perf_counter()
options = SimulationOptions(jit=bool(int(sys.argv[1])))
diagram = build_scheme(PaperCase.from_file(), "rc", 0.0, 0)
t2 = time.perf_counter()
simulate(diagram, 45.0, options=options)
t3 = time.perf_counter()
simulate(diagram, 45.0, options=options)
t4 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "build_s": t2 - t1, "first_simulate_s": t3 - t2, "second_simulate_s": t4 - t3}))
"""


def cold(jit: bool = False) -> dict[str, float]:
    """One fresh process: import, build, first and second simulate [s]."""
    proc = subprocess.run([sys.executable, "-c", _COLD_SCRIPT, "1" if jit else "0"], capture_output=True, text=True,
                          check=False, timeout=900)
    if proc.returncode != 0:
        raise RuntimeError(f"cold build failed:\n{proc.stderr[-2000:]}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["compile_s"] = out["first_simulate_s"] - out["second_simulate_s"]
    return out


def warm(repeats: int, jit: bool = False) -> dict[str, float]:
    """In this process: medians over ``repeats`` new diagrams of build, first and second simulate [s]."""
    from blockrc import simulate
    from blockrc.paper import PaperCase
    from blockrc.paper.runs import build_scheme
    from blockrc.simulation import SimulationOptions

    options = SimulationOptions(jit=jit)
    case = PaperCase.from_file()
    simulate(build_scheme(case, "rc", 0.0, 0), 45.0, options=options)  # imports and first-use costs
    rows = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        diagram = build_scheme(case, "rc", 0.0, 0)
        t1 = time.perf_counter()
        simulate(diagram, 45.0, options=options)
        t2 = time.perf_counter()
        simulate(diagram, 45.0, options=options)
        t3 = time.perf_counter()
        rows.append((t1 - t0, t2 - t1, t3 - t2))
    build_s, first_s, second_s = (float(np.median([r[i] for r in rows])) for i in range(3))
    return {"build_s": build_s, "first_simulate_s": first_s, "second_simulate_s": second_s,
            "compile_s": first_s - second_s}


def add_arguments(parser: Any) -> None:
    parser.add_argument("--jit", action="store_true", help="build suite: also measure SimulationOptions(jit=True)")


def run(args: Any) -> dict[str, Any]:
    doc: dict[str, Any] = {"cold": [cold(), cold()], "warm": warm(args.repeats)}
    if args.jit:
        doc["cold_jit"] = [cold(jit=True), cold(jit=True)]
        doc["warm_jit"] = warm(max(1, min(args.repeats, 3)), jit=True)
    print(format_report(doc))
    path = args.results_dir / "build.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {path}")
    return doc


def format_report(doc: dict[str, Any]) -> str:
    cols = ("import_s", "build_s", "first_simulate_s", "second_simulate_s", "compile_s")
    lines = [f"{'paper RC diagram':22s} " + " ".join(f"{c[:-2]:>16s}" for c in cols) + "   [s]"]
    for key, value in doc.items():
        for i, row in enumerate(value if isinstance(value, list) else [value]):
            label = f"{key} #{i + 1}" if isinstance(value, list) else f"{key} (median)"
            lines.append(f"{label:22s} " + " ".join(f"{row[c]:16.4f}" if c in row else f"{'-':>16s}" for c in cols))
    lines.append("build = build_scheme (DiagramBuilder.build, flattening); compile ~ first - second simulate")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    print(json.dumps(cold()))
