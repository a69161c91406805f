"""`blockrc simulate` reports the time of each step since the process started, adding up to its wall time."""

import re
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_reported_steps_add_up_to_the_command_s_wall_time(tmp_path):
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "blockrc.cli", "simulate", "models/demo_multirate.py", "--out", str(tmp_path),
         "--stop-time", "1"],
        cwd=REPO, capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=300,
    )
    wall = time.perf_counter() - start
    assert proc.returncode == 0, proc.stderr
    line = next(l for l in proc.stdout.splitlines() if l.startswith("wall time"))
    total = float(re.search(r"wall time ([\d.]+) s since the command started", line).group(1))
    steps = {name: float(v) for name, v in re.findall(r"(import|build|compile|run|writing) ([\d.]+) s", line)}
    assert list(steps) == ["import", "build", "compile", "run", "writing"]
    assert steps["import"] > 0.1  # Python, numpy, CasADi and blockrc are imported before the command runs
    assert abs(sum(steps.values()) - total) < 0.05 + 0.02 * total  # the steps cover the whole time so far
    assert total <= wall + 0.05  # counted from the process start, never more than the wall time measured here
    assert wall - total < 2.0  # what is left is starting the interpreter and its exit
