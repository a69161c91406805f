"""A sweep model whose build() is slow, or kills its own process, for some cells.

``build(variant=N)`` is the cheap first-order lag of ``cheap_lag.py`` with the time
constant ``0.2 + 0.01 N`` s, so each variant is a diagram of its own. It sleeps
``sleep_s`` seconds first. For a variant listed in ``crash_variants`` (a
comma-separated build option, e.g. ``"7,23"``) it calls ``os._exit(3)``: the process
running it dies at once, without an exception or clean-up, as on a segfault in a
native library.
"""

import os
import time

from blockrc import Diagram

from cheap_lag import build as build_lag

STOP_TIME = 1.0
SIGNALS = ["y"]


def build(variant: int = 0, crash_variants: str = "", sleep_s: float = 0.0) -> Diagram:
    time.sleep(sleep_s)
    crashing = {int(v) for v in crash_variants.split(",") if v.strip()}
    if variant in crashing:
        os._exit(3)
    return build_lag(tau_s=0.2 + 0.01 * variant)
