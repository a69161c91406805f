"""The paper's case (``paper-arm.json``), shipped as package data."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

CASE_FILE = "paper-arm.json"


def load_case() -> dict[str, Any]:
    """Load the case file that pins every number of the paper's run.

    Returns
    -------
    dict
        A fresh copy of ``blockrc/robots/data/paper-arm.json`` (plant
        parameters, controller gains, reference via-points, run settings);
        the numbers of docs/paper.md, "The case".
    """
    text = resources.files("blockrc.robots").joinpath("data", CASE_FILE).read_text(encoding="utf-8")
    return json.loads(text)
