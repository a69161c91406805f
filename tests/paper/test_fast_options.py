"""FAST_OPTIONS (the whole run compiled, RK4 4 ms) measure the paper's case like the CVODES runs."""

import numpy as np

from blockrc.paper import PaperCase, run_case
from blockrc.paper.runs import FAST_OPTIONS


def test_fast_options_give_the_reference_metrics_to_1e_8():
    case = PaperCase.from_file()
    for scheme in ("rc", "pid"):
        ref, _ = run_case(case, scheme, 0.5, 1)
        fast, _ = run_case(case, scheme, 0.5, 1, options=FAST_OPTIONS.with_(jit=False))  # same function, VM
        assert abs(fast.metrics.max_error - ref.metrics.max_error) < 1e-8
        assert np.max(np.abs(np.subtract(fast.metrics.via_error_per_cycle, ref.metrics.via_error_per_cycle))) < 1e-8
