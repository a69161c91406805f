"""Stability analysis of the paper's arm loop (Fig. 2 and Fig. 3).

* :mod:`.nominal_loop` -- the nominal loop of Fig. 3 from the library's blocks.
* :mod:`.arm_span_map`, :mod:`.periodic_orbit`, :mod:`.lifted_map`,
  :mod:`.convergence` -- the real arm loop of Fig. 2 linearised cycle to cycle.
* :mod:`.stability_report`, :mod:`.report_cache` -- the HTML stability report,
  its cached paper analysis.

The generic methods (condition (13), linearisation, plots) are in
:mod:`blockrc.analysis`; ``docs/stability.md`` describes them.
"""
