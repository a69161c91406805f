"""Tests that need a system program: skipped by name where it is missing, failed in CI.

Mark such a test with ``@pytest.mark.needs_program("dot")`` (Graphviz) or
``@pytest.mark.needs_program("chromium")`` (headless Chromium and chromedriver).
Where the program is not on ``PATH`` the test is skipped, and the skip reason
says what is missing and how to install it. With ``BLOCKRC_REQUIRE_SYSTEM_TOOLS=1``
(``.ci/run`` sets it after installing the programs) a missing program fails the
test instead, so CI cannot pass with these tests skipped.
"""

from __future__ import annotations

import os
import shutil

import pytest

#: Environment variable that turns a missing program into a failure.
REQUIRE_ENV = "BLOCKRC_REQUIRE_SYSTEM_TOOLS"

#: name -> (what it is, how to install it, groups of executables: one of each group must exist).
PROGRAMS: dict[str, tuple[str, str, tuple[tuple[str, ...], ...]]] = {
    "dot": ("the Graphviz 'dot' program", "Debian: apt-get install graphviz", (("dot",),)),
    "chromium": (
        "headless Chromium and chromedriver",
        "Debian: apt-get install chromium chromium-driver",
        (("chromium", "chromium-browser"), ("chromedriver",)),
    ),
}


def missing_executables(name: str) -> list[str]:
    """The executables of program ``name`` that are not on ``PATH`` (empty: all there)."""
    _, _, groups = PROGRAMS[name]
    return [" or ".join(group) for group in groups if not any(shutil.which(exe) for exe in group)]


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        "needs_program(name): the test needs a system program ('dot' or 'chromium'); skipped where it is "
        f"missing, failed instead when {REQUIRE_ENV}=1",
    )


def pytest_runtest_setup(item: pytest.Item) -> None:
    for mark in item.iter_markers("needs_program"):
        for name in mark.args:
            if name not in PROGRAMS:
                raise pytest.UsageError(f"needs_program: unknown program {name!r}; known: {sorted(PROGRAMS)}")
            missing = missing_executables(name)
            if not missing:
                continue
            what, install, _ = PROGRAMS[name]
            reason = f"needs {what} ({install}); not on PATH: {', '.join(missing)}"
            if os.environ.get(REQUIRE_ENV) == "1":
                pytest.fail(f"{reason}; {REQUIRE_ENV}=1 forbids skipping this test", pytrace=False)
            pytest.skip(reason)
