"""The commands users wait for, timed end to end in fresh processes.

* ``paper cold``: ``blockrc paper`` from a fresh clone of this checkout (``git
  clone``, run with ``PYTHONPATH`` on the clone: no ``pip install``) with an
  empty cache folder, so every diagram is traced and compiled;
* ``paper warm``: the same command again, the cache now full;
* ``sweep 2 workers`` / ``sweep 1 worker``: ``blockrc sweep --paper-fig9 --fast``
  with the cache full, into a new store each time; the sweep's own *wall time*
  (cluster ready to last result stored) and its *cluster start* are parsed from
  its output;
* ``simulate``: ``blockrc simulate models/demo_multirate.py``, the total it
  reports against the wall time measured here.

Each entry records the wall time measured around the process and the load
average (``os.getloadavg``) before and after. Results go to ``commands.json``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Optional

from ..machine import describe, format_machine, load_average

HELP = "blockrc paper (fresh clone, cold and warm cache), the fast Fig. 9 sweep on 1 and 2 workers, simulate"

ROOT = Path(__file__).resolve().parents[2]


def add_arguments(parser: Any) -> None:
    parser.add_argument("--commands", default="paper,sweep,simulate", metavar="A,B",
                        help="commands suite: which of paper, sweep, simulate (default all)")


def _run(argv: list[str], env: dict[str, str], cwd: Path) -> dict[str, Any]:
    before = load_average()
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "blockrc.cli", *argv], env=env, cwd=cwd, capture_output=True,
                          text=True, stdin=subprocess.DEVNULL, timeout=3600)
    wall = time.perf_counter() - start
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(argv)} failed:\n{proc.stderr[-2000:]}")
    return {"command": "blockrc " + " ".join(argv), "wall_s": wall, "exit_code": proc.returncode,
            "load_average_before": before, "load_average_after": load_average(), "stdout": proc.stdout}


def _number(pattern: str, text: str) -> Optional[float]:
    match = re.search(pattern, text)
    return float(match.group(1)) if match else None


def paper(env: dict[str, str], work: Path) -> list[dict[str, Any]]:
    clone = work / "clone"
    subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True)
    env = {**env, "PYTHONPATH": str(clone)}
    out = []
    for label in ("paper cold (fresh clone, empty cache)", "paper warm"):
        entry = _run(["paper", "--no-progress", "--out", str(work / "paper")], env, clone)
        entry["label"] = label
        entry["reported_s"] = _number(r"wall time ([\d.]+) s since the command started", entry["stdout"])
        entry["cluster_start_s"] = _number(r"cluster start ([\d.]+) s", entry["stdout"])
        entry["sweep_s"] = _number(r"sweep ([\d.]+) s", entry["stdout"])
        out.append(entry)
    return out


def sweep(env: dict[str, str], work: Path) -> list[dict[str, Any]]:
    env = {**env, "PYTHONPATH": str(ROOT)}
    out = []
    warm = _run(["sweep", "--paper-fig9", "--fast", "--no-progress", "--store", str(work / "warm.sqlite")], env, ROOT)
    warm["label"] = "sweep warm-up (fills the cache)"
    out.append(warm)
    for workers in (2, 1, 2, 1):
        store = work / f"sweep_{len(out)}.sqlite"
        entry = _run(["sweep", "--paper-fig9", "--fast", "--workers", str(workers), "--no-progress",
                      "--store", str(store)], env, ROOT)
        entry["label"] = f"sweep {workers} worker(s), warm cache"
        entry["workers"] = workers
        entry["sweep_wall_s"] = _number(r"wall time\s+([\d.]+) s", entry["stdout"])
        entry["cluster_start_s"] = _number(r"cluster start\s+([\d.]+) s", entry["stdout"])
        out.append(entry)
    return out


def simulate(env: dict[str, str], work: Path) -> list[dict[str, Any]]:
    env = {**env, "PYTHONPATH": str(ROOT)}
    out = []
    for extra in ([], ["--whole-run", "--step-s", "1e-3", "--jit"]):
        entry = _run(["simulate", "models/demo_multirate.py", "--out", str(work / "simulate"), *extra], env, ROOT)
        entry["label"] = "simulate " + (" ".join(extra) or "(CVODES)")
        entry["reported_s"] = _number(r"wall time ([\d.]+) s since the command started", entry["stdout"])
        out.append(entry)
    return out


def run(args: Any) -> dict[str, Any]:
    """Run the selected commands, print a table, write ``commands.json``."""
    wanted = [c.strip() for c in args.commands.split(",") if c.strip()]
    load_before = load_average()
    work = Path(tempfile.mkdtemp(prefix="blockrc_commands_"))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["BLOCKRC_CACHE_DIR"] = str(work / "cache")
    entries: list[dict[str, Any]] = []
    try:
        for name in wanted:
            entries += {"paper": paper, "sweep": sweep, "simulate": simulate}[name](env, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    doc = {"entries": [{k: v for k, v in e.items() if k != "stdout"} for e in entries],
           "machine": describe(load_before), "created": time.strftime("%Y-%m-%d %H:%M:%S")}
    print(format_report(doc))
    path = args.results_dir / "commands.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {path}")
    return doc


def format_report(doc: dict[str, Any]) -> str:
    lines = [f"{'command':44s} {'wall [s]':>9s} {'reported':>9s} {'sweep':>7s} {'cluster':>8s}  load before/after"]
    for e in doc["entries"]:
        reported = e.get("reported_s")
        sweep_s = e.get("sweep_wall_s", e.get("sweep_s"))
        cluster = e.get("cluster_start_s")
        load = f"{'/'.join(map(str, e['load_average_before']))} -> {'/'.join(map(str, e['load_average_after']))}"
        lines.append(f"{e['label']:44s} {e['wall_s']:9.2f} {_opt(reported):>9s} {_opt(sweep_s):>7s} "
                     f"{_opt(cluster):>8s}  {load}")
    pairs = [e for e in doc["entries"] if "workers" in e and e.get("sweep_wall_s")]
    two = [e["sweep_wall_s"] for e in pairs if e["workers"] == 2]
    one = [e["sweep_wall_s"] for e in pairs if e["workers"] == 1]
    if two and one:
        lines.append(f"sweep speed-up 1 -> 2 workers: {min(one) / min(two):.2f}x (best of each)")
    lines.append(format_machine(doc["machine"]))
    return "\n".join(lines)


def _opt(value: Optional[float]) -> str:
    return "-" if value is None else f"{value:.2f}"
