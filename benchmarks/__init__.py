"""blockrc's benchmarks; not part of the test suite.

``python -m benchmarks`` (or ``blockrc bench``) times the case file's RC run
(``shared/cases/paper-arm.md``: nominal model, 10 cycles = 45 s, PD law inside the
repetitive loop, Kp = 1, r = 4, learning from cycle 5) back to back in one
process, for blockrc, bdsim, PathSim, a hand-written scipy ``solve_ivp`` and a
compiled floor (CasADi RK4 generated as C, gcc -O3), checks every row's accuracy
(<= 1e-8 rad against a tight reference) and writes the table as JSON.  Further
sub-benchmarks: ``build`` (build + compile, cold and warm), ``chain`` (10 .. 10 000
blocks), ``profile`` (cProfile).  See ``docs/benchmarks.md``.

Modules: :mod:`.paper_rc` (the case's equations for the non-blockrc rows),
:mod:`.rows` (one module per implementation), :mod:`.suites` (one module per
sub-benchmark), :mod:`.timing`, :mod:`.cli`.
"""
