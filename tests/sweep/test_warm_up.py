"""A worker's warm-up imports the modules a sweep needs and skips one it cannot import."""

import os
import sys

from blockrc.sweep.cluster import WARM_UP_MODULES, warm_up


def test_warm_up_imports_the_modules_and_skips_a_missing_one():
    sys.modules.pop("colorsys", None)
    assert warm_up(("colorsys", "no_such_module_for_blockrc")) == os.getpid()
    assert "colorsys" in sys.modules and "no_such_module_for_blockrc" not in sys.modules
    assert not any(m.startswith("blockrc.paper") for m in WARM_UP_MODULES)  # the generic sweep names no paper module
