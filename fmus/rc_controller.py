"""The Fig. 2 repetitive controller as an FMU: inputs q, qd (2 each), output tau (2).

Everything of ``blockrc.paper.loops.rc_scheme`` except the arm: the B-spline
generator (ZOH and exact moving averages with delayed reads), the PD
inverse-dynamics law (16) and the discrete repetitive loop (sampler, internal
model, FIR H(z)) at the knot span T. Co-Simulation only (delayed reads). The
units of q, qd and tau are the controller block's; e and p get rad along the
wires (the sampled q, the generator's control points).
"""

from blockrc.paper.controller import rc_controller

FMU_EXPORT = {
    "description": "repetitive controller of paper Fig. 2 (generator, PD inverse dynamics, RC loop)",
    "output_derivatives": True,
    "stop_time_s": 4.5,
    "step_size_s": 0.01,
}


def build(gamma: float = 0.0, seed: int = 0):
    """The controller with its arm model drawn for uncertainty ``gamma`` and ``seed``."""
    return rc_controller(gamma=gamma, seed=seed)
