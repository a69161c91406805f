"""A solution that blows up: one error with the time and state reached, the samples up to there, no flood."""

import subprocess
import sys
from pathlib import Path

SCRIPT = r"""
import casadi as ca
from blockrc import DiagramBuilder, LeafBlock, simulate
from blockrc.errors import SolverError

class Square(LeafBlock):
    def __init__(self, name):
        super().__init__(name)
        self.declare_continuous_state([1.0], lambda t, x, u, p: x.continuous ** 2)  # x = 1 / (1 - t)
        self.declare_output("y", lambda t, x, u, p: x.continuous, depends_on=())

b = DiagramBuilder("blow")
b.add(Square("sq"))
try:
    simulate(b.build(), 2.0)
except SolverError as exc:
    r = exc.partial_result
    print("REACHED", exc.context["reached"])
    print("LAST", r.time[-1], r["sq.y"][-1, 0])
    print("HINT", exc.context["hint"])
"""


def test_blow_up_is_reported_once_with_the_time_and_state_reached():
    root = Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=300, cwd=root,
                          env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"})
    out = done.stdout + done.stderr
    assert "REACHED t = 0.99" in out
    last = [line for line in out.splitlines() if line.startswith("LAST")][0].split()
    t_last, y_last = float(last[1]), float(last[2])
    assert 0.99 < t_last < 1.0 and abs(y_last - 1 / (1 - t_last)) < 1e-3 * y_last  # samples kept up to there
    assert "grows without bound" in out
    assert out.count("Inf detected") == 0 and len(out.splitlines()) < 30  # no flood of solver warnings
