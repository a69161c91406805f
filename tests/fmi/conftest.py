"""Shared fixtures of the FMI tests: small C FMUs of our own, the small lag FMUs and the seven
exported FMUs of ``fmus/``, each compiled with gcc once per session."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from blockrc.cli.main import main
from blockrc.model_file import load_model
from blockrc.fmi.export import export_fmu

FMU_RECIPES = Path(__file__).resolve().parents[2] / "fmus"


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


#: name -> (recipe file, FMI version, type)
EXPORTS = {
    "arm_me_fmi2": ("arm.py", 2, "me"),
    "arm_cs_fmi2": ("arm.py", 2, "cs"),
    "arm_me_fmi3": ("arm.py", 3, "me"),
    "arm_cs_fmi3": ("arm.py", 3, "cs"),
    "rc_controller_cs_fmi2": ("rc_controller.py", 2, "cs"),
    "rc_controller_cs_fmi3": ("rc_controller.py", 3, "cs"),
    "closed_loop_cs_fmi3": ("closed_loop.py", 3, "cs"),
}


@pytest.fixture(scope="session")
def exported_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """All seven FMUs, built without the built-in checks (the tests run them).

    ``arm_cs_fmi2`` goes through the ``blockrc export`` command line.
    """
    from concurrent.futures import ThreadPoolExecutor

    out = tmp_path_factory.mktemp("fmus")

    def build(name: str) -> Path:
        recipe_file, version, kind = EXPORTS[name]
        path = out / f"{name}.fmu"
        if name == "arm_cs_fmi2":
            code = main(["export", str(FMU_RECIPES / recipe_file), "--fmi-version", "2", "--fmi-type", "cs",
                         "-o", str(path), "--no-validate"])
            assert code == 0
        else:
            model = load_model(FMU_RECIPES / recipe_file)
            export_fmu(model.build({}), path, version, kind, validate=False, **model.module.FMU_EXPORT)
        return path

    with ThreadPoolExecutor(max_workers=2) as pool:  # gcc runs in parallel
        return dict(zip(EXPORTS, pool.map(build, EXPORTS)))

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
