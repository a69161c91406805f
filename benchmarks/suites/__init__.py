"""The sub-benchmarks, one module each, selected by name on the command line.

``paper`` (the main table), ``build`` (build + compile, cold and warm),
``chain`` (scaling with the number of blocks), ``profile`` (cProfile of the
blockrc run), ``commands`` (``blockrc paper``, ``sweep`` and ``simulate`` end to
end in fresh processes).  Each module defines ``HELP`` and ``run(args) -> dict``.
"""

SUITES = ("paper", "build", "chain", "profile", "events", "fmu", "commands")
