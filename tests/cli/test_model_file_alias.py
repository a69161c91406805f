"""The old home of the model-file loader still works for one release, with a warning."""

import importlib
import sys

import pytest

import blockrc.model_file


def test_the_cli_module_is_a_deprecated_alias_of_the_loader(tmp_path):
    sys.modules.pop("blockrc.cli.model_file", None)
    with pytest.warns(DeprecationWarning, match=r"blockrc\.cli\.model_file .*use blockrc\.model_file"):
        old = importlib.import_module("blockrc.cli.model_file")
    assert old.load_model is blockrc.model_file.load_model
    model = tmp_path / "tank.py"
    model.write_text("from blockrc import Constant, DiagramBuilder\n\n"
                     "def build(level: float = 1.0):\n    b = DiagramBuilder('tank')\n"
                     "    c = b.add(Constant('c', level))\n    b.export_output(c.output('y'), 'y')\n    return b.build()\n")
    loaded = old.load_model(model)
    assert old.parse_model_options(["--level", "2.5"], loaded) == {"level": 2.5}
    assert loaded.build({"level": 2.5}).name == "tank"
