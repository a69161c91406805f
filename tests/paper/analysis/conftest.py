"""Shared fixtures of the paper's analysis tests."""

import pytest

from blockrc.paper import PaperCase


@pytest.fixture(scope="session")
def case() -> PaperCase:
    return PaperCase.from_file()
