"""Shared fixtures of the sweep tests."""

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
CHEAP_MODEL = HERE / "models" / "cheap_lag.py"


@pytest.fixture
def cheap_model() -> Path:
    """A first-order lag y' = (K u - y) / tau: build option ``tau_s``, block parameter ``gain.K``."""
    return CHEAP_MODEL
