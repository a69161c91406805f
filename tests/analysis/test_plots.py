"""The stability figures: importing them changes no matplotlib backend; they draw without pyplot."""

import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def test_importing_the_figures_keeps_the_users_backend():
    code = (
        "import matplotlib; matplotlib.use('svg')\n"
        "import blockrc.analysis.plots, blockrc.paper.analysis.stability_report, blockrc.paper.figures\n"
        "print(matplotlib.get_backend())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert out.stdout.strip() == "svg"


def test_a_figure_made_without_pyplot_is_written_as_png():
    import matplotlib.pyplot as plt

    from blockrc.analysis import plots
    from blockrc.paper.analysis.stability_report import figure_png

    before = plt.get_fignums()
    fig = plots.decay_figure([("a", np.array([1.0, 0.1, 0.01]), "o-")], "decay")
    assert fig.canvas.manager is None and plt.get_fignums() == before  # pyplot does not hold it
    png = figure_png(fig)
    assert png.startswith("iVBORw0KGgo")  # base64 of the PNG signature
