"""Where blockrc's time goes on the paper's run: cProfile, top 15 functions.

Two profiles: the steady run (``simulate(diagram, 45.0)`` on a diagram simulated
once before) and build + first simulate (new diagram: build, derive, compile, run).
Each is printed by internal time (the hot spots) and by cumulative time.
"""

from __future__ import annotations

import cProfile
import io
import json
import pstats
from typing import Any

HELP = "cProfile top 15 of blockrc's paper run (steady run, and build + first simulate)"
TOP = 15


def _stats(profiler: cProfile.Profile, key: str) -> str:
    out = io.StringIO()
    stats = pstats.Stats(profiler, stream=out)
    stats.strip_dirs().sort_stats(key).print_stats(TOP)
    text = out.getvalue()
    return text[text.find("   ncalls"):] if "   ncalls" in text else text


def profile_calls() -> dict[str, dict[str, str]]:
    from blockrc import simulate
    from blockrc.paper import PaperCase
    from blockrc.paper.runs import build_scheme

    case = PaperCase.from_file()
    diagram = build_scheme(case, "rc", 0.0, 0)
    simulate(diagram, 45.0)
    steady = cProfile.Profile()
    steady.runcall(simulate, diagram, 45.0)
    first = cProfile.Profile()
    first.runcall(lambda: simulate(build_scheme(case, "rc", 0.0, 0), 45.0))
    return {name: {"tottime": _stats(p, "tottime"), "cumulative": _stats(p, "cumulative")}
            for name, p in (("steady simulate", steady), ("build + first simulate", first))}


def add_arguments(parser: Any) -> None:  # no options of its own
    return None


def run(args: Any) -> dict[str, Any]:
    doc = profile_calls()
    for name, tables in doc.items():
        for key in ("tottime", "cumulative"):
            print(f"--- cProfile, {name}, top {TOP} by {key}")
            print(tables[key].rstrip())
    path = args.results_dir / "profile.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {path}")
    return doc
