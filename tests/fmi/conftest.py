"""Shared fixtures of the FMI tests: the small lag FMUs, compiled with gcc once per session."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest


def lag_fixtures():
    """The fixture builder module ``fixtures/lag_fmus.py`` (loaded once)."""
    name = "blockrc_test_lag_fmus"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, Path(__file__).parent / "fixtures" / "lag_fmus.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


@pytest.fixture(scope="session")
def fmus():
    """{name: path} of the lag FMUs (FMI 2 and 3, ME and CS, and fault variants)."""
    return lag_fixtures().build_lag_fmus()
