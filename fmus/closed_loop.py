"""The whole Fig. 2 loop as an FMU (no inputs): outputs q, qd, q_ref, tau, e, p.

The units come from the arm and the controller blocks and are carried along the
wires to e, p and q_ref (docs/fmi-export.md, "Units").
"""

from blockrc.paper.case import PaperCase
from blockrc.paper.runs import build_scheme

FMU_EXPORT = {
    "description": "paper Fig. 2: repetitive control of the two-link arm, nominal case",
    "stop_time_s": 9.0,
    "step_size_s": 0.05,
}


def build(gamma: float = 0.0, seed: int = 0):
    """``rc_scheme`` of the case file for uncertainty ``gamma`` and ``seed``."""
    return build_scheme(PaperCase.from_file(), "rc", gamma, seed)
