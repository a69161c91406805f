"""Tests that need dot or Chromium: a named skip where the program is missing, a failure in CI.

Each check runs pytest in a subprocess on a real test that needs the program, with
a ``PATH`` that hides it (a folder of links to everything else on ``PATH``), once
as a user would and once as ``.ci/run`` does (``BLOCKRC_REQUIRE_SYSTEM_TOOLS=1``).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CASES = {
    "dot": ("tests/test_drawing.py::test_svg_shows_every_leaf_and_the_subsystem_cluster", ("dot",),
            "needs the Graphviz 'dot' program (Debian: apt-get install graphviz)"),
    "chromium": ("tests/test_needs_program.py::test_marked_chromium_test_body",
                 ("chromium", "chromium-browser", "chromedriver"), "needs headless Chromium and chromedriver"),
}


def path_without(folder: Path, hidden: tuple[str, ...]) -> str:
    """A PATH of one folder linking every program on the current PATH except ``hidden``."""
    folder.mkdir(parents=True, exist_ok=True)
    for directory in os.environ.get("PATH", "").split(os.pathsep):
        if not directory or not os.path.isdir(directory):
            continue
        for entry in os.scandir(directory):
            link = folder / entry.name
            if entry.name in hidden or link.exists() or link.is_symlink():
                continue
            link.symlink_to(entry.path)
    return str(folder)


def run_pytest(test_id: str, path: str, require: bool) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=path)
    env.pop("BLOCKRC_REQUIRE_SYSTEM_TOOLS", None)
    if require:
        env["BLOCKRC_REQUIRE_SYSTEM_TOOLS"] = "1"
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", test_id],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.needs_program("chromium")
def test_marked_chromium_test_body():
    """Stands in for the report's browser test (which takes minutes) in the checks below."""


@pytest.mark.parametrize("program", sorted(CASES))
def test_missing_program_is_a_named_skip_for_a_user(program, tmp_path):
    test_id, hidden, reason = CASES[program]
    proc = run_pytest(test_id, path_without(tmp_path / "bin", hidden), require=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "1 skipped" in proc.stdout and "passed" not in proc.stdout.splitlines()[-1], proc.stdout
    assert reason in proc.stdout, proc.stdout


@pytest.mark.parametrize("program", sorted(CASES))
def test_missing_program_fails_when_ci_requires_it(program, tmp_path):
    test_id, hidden, reason = CASES[program]
    proc = run_pytest(test_id, path_without(tmp_path / "bin", hidden), require=True)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    last = proc.stdout.splitlines()[-1]
    assert "1 error" in last and "skipped" not in last, proc.stdout  # fails at set-up, before the test body
    assert reason in proc.stdout and "BLOCKRC_REQUIRE_SYSTEM_TOOLS=1 forbids skipping" in proc.stdout, proc.stdout


@pytest.mark.needs_program("dot")
def test_present_program_runs_the_test_even_when_required(tmp_path):
    test_id, _, _ = CASES["dot"]
    proc = run_pytest(test_id, os.environ["PATH"], require=True)
    assert proc.returncode == 0 and "1 passed" in proc.stdout, proc.stdout + proc.stderr
