"""Run by tests/simulation/test_interrupts.py in a child process: a long run that is interrupted."""

import json
import sys
import time

import numpy as np

from blockrc import Constant, DiagramBuilder, Integrator, LeafBlock, ZeroOrderHold, simulate


class Logged(LeafBlock):
    """A periodic Python block holding a run resource that logs its open and close to a file."""

    def __init__(self, name, log):
        super().__init__(name, symbolic=False)
        self.declare_input("u", 1)
        self.declare_periodic_update(0.001)
        self.declare_output("y", lambda t, x, u, p: np.asarray(u[0]) + 0 * len(x.resource), depends_on="all")
        self.declare_run_resource(lambda t0, p: _open(log), lambda handle: _close(log, handle))


def _open(log):
    with open(log, "a") as fh:
        fh.write("open\n")
    return "handle"


def _close(log, handle):
    with open(log, "a") as fh:
        fh.write(f"close {handle}\n")


def main(path, log):
    b = DiagramBuilder("long")
    c = b.add(Constant("c", 1.0))
    i = b.add(Integrator("i"))
    z = b.add(ZeroOrderHold("z", 0.001))
    b.connect(c.output("y"), i.input("u"))
    b.connect(i.output("y"), z.input("u"))
    if path != "rk4":
        lg = b.add(Logged("logged", log))
        b.connect(z.output("y"), lg.input("u"))
    d = b.build()
    options = dict(whole_run=True, step_s=1e-3, jit=False) if path == "rk4" else dict(engine=path)
    stop = 40.0 if path == "rk4" else 500.0  # the whole run: one compiled call of a few tenths of a second
    if path == "rk4":
        simulate(d, stop, **options)  # trace once, so the interrupted run is the run itself
    print("started", flush=True)
    t0 = time.perf_counter()
    try:
        simulate(d, stop, **options)
        out = {"raised": None}
    except KeyboardInterrupt as exc:
        partial = getattr(exc, "partial_result", None)
        out = {"raised": "KeyboardInterrupt", "samples": 0 if partial is None else int(partial.time.size)}
    except BaseException as exc:  # noqa: BLE001 - reported to the parent test
        out = {"raised": type(exc).__name__, "message": str(exc)[:300]}
    out["after_start_s"] = time.perf_counter() - t0
    print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
