"""Shared fixtures of the FMI tests: small C FMUs of our own, compiled with gcc once per session."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest


def _fixture_module(stem: str):
    """A builder module of ``fixtures/`` (loaded once)."""
    name = f"blockrc_test_{stem}"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, Path(__file__).parent / "fixtures" / f"{stem}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def lag_fixtures():
    """The lag builder module ``fixtures/lag_fmus.py``."""
    return _fixture_module("lag_fmus")


def model_fixtures():
    """The fixture-model builder module ``fixtures/model_fmus.py``."""
    return _fixture_module("model_fmus")


@pytest.fixture(scope="session")
def fmus():
    """{name: path} of the lag FMUs (FMI 2 and 3, ME and CS, and fault variants)."""
    return lag_fixtures().build_lag_fmus()


@pytest.fixture(scope="session")
def model_fmus():
    """{name: path} of the fixture models (``bouncing_ball``, ``stair``, ``terminate``,
    ``feedthrough``, ``discrete_types``; ``_fmi2`` and ``_fmi3``; ME and CS in each)."""
    return model_fixtures().build_model_fmus()


@pytest.fixture(autouse=True)
def _fmi2_log_proxy():
    """After each test, point FMPy's FMI 2 logger proxy back at a logger that lives as long
    as the process (a test that runs ``fmpy.simulate_fmu(..., logger=f)`` leaves it at a freed one)."""
    yield
    from blockrc.fmi.importing.instance import claim_fmi2_log_proxy

    claim_fmi2_log_proxy()
