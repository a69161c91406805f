"""CI runs the README's test command, verbatim: the tests, then the type check."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    commands = re.findall(r"^pip install -e \"\.\[test\]\" && .*$", readme, flags=re.M)
    assert len(commands) == 1, commands
    command = commands[0]
    assert "python -m pytest -q" in command and "python -m mypy blockrc" in command
    assert "{ " + command + "; }" in (ROOT / ".ci" / "run").read_text(encoding="utf-8")


def test_mypy_is_configured_and_installed_with_the_tests():
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert "[tool.mypy]" in text and re.search(r'test = \[[^\]]*"mypy', text)
