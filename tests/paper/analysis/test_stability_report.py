"""``blockrc report``: the HTML renders in headless Chromium with its figures visible.

The report of ``models/fig2_rc.py`` linearises the paper's sampled-data loop (arm,
generator, repetitive controller) opened where the control points enter the arm
loop, and plots its loop transfer function.
"""

import io
import shutil
from pathlib import Path

import numpy as np
import pytest

from blockrc.cli.main import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
MODELS = Path(__file__).resolve().parents[3] / "models"
DISCRETE_PI = Path(__file__).resolve().parents[2] / "analysis" / "data" / "discrete_pi.py"


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "report.html"
    assert main(["report", str(MODELS / "fig2_rc.py"), "-o", str(path), "--seeds", "1", "--no-progress"]) == 0
    return path


def test_report_is_self_contained(report):
    text = report.read_text()
    assert "data:image/png;base64," in text
    assert "http://" not in text and "https://" not in text and "<script" not in text
    for needle in ("Condition (13)", "d=3, r=8", "d=3, exact", "VIOLATED", "Range of Kp", "1.992481",
                   "Model fig2_rc: linearisation", "loop opened at <code>arm_loop.p</code>", "dt = 0.5 s",
                   "Bode plot: loop transfer function L at arm_loop.p", "Nyquist plot: loop transfer function L",
                   "no pole outside the unit circle"):
        assert needle in text, needle
    assert "Not linearised" not in text


def test_report_of_the_fig4_loop_and_of_a_discrete_loop(tmp_path, capsys):
    """The paper analysis comes from the cache written by the fixture above; the model sections are new."""
    for model, needle in ((MODELS / "fig4_arm_inverse_dynamics.py", "robot_with_inverse_dynamics.p"),
                          (DISCRETE_PI, "from the exported inputs to the exported outputs")):
        path = tmp_path / f"{model.stem}.html"
        assert main(["report", str(model), "-o", str(path), "--seeds", "1", "--no-progress"]) == 0
        text = path.read_text()
        assert needle in text and "Bode plot" in text and "Nyquist plot" in text and "Not linearised" not in text
    assert "paper analysis cached in" in capsys.readouterr().out


def test_paper_analysis_is_cached_not_recomputed(monkeypatch):
    import blockrc.paper.analysis.stability_report as report_module

    first = report_module.stability_report(seeds=[0], progress=False)
    assert first.cache_file is not None and first.cache_file.is_file()

    def recompute(*args, **kwargs):
        raise AssertionError("the cached paper analysis was recomputed")

    monkeypatch.setattr(report_module, "compare_rates", recompute)
    monkeypatch.setattr(report_module, "run_case", recompute)
    again = report_module.stability_report(seeds=[0], progress=False)
    assert again.cache_file == first.cache_file
    assert [row.max_abs_L_minus_1 for row in again.table] == [row.max_abs_L_minus_1 for row in first.table]
    assert again.rates[0].simulated_rate == first.rates[0].simulated_rate
    with pytest.raises(AssertionError, match="recomputed"):
        report_module.stability_report(seeds=[0], progress=False, use_cache=False)


@pytest.mark.needs_program("chromium")
def test_report_renders_in_headless_chromium_with_visible_figures(report, tmp_path):
    from PIL import Image
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1200,900"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    try:
        driver.get(report.as_uri())
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.naturalHeight,"
            " i.getBoundingClientRect().width, i.getBoundingClientRect().height, i.alt])"
        )
        assert len(images) >= 6  # divergence, Nyquist, decay, eigenvalues, Bode, Nyquist of the model
        for complete, nw, nh, w, h, alt in images:
            assert complete and nw > 0 and nh > 0 and w > 100 and h > 100, alt
        alts = [alt for *_, alt in images]
        assert "Bode plot of the model" in alts and "Nyquist plot of the model" in alts
        elements = driver.find_elements("tag name", "img")
        model_figures = [elements[alts.index(a)].screenshot_as_png
                         for a in ("Bode plot of the model", "Nyquist plot of the model")]
        assert driver.title == "blockrc stability report"
        height = driver.execute_script("return document.body.scrollHeight")
        driver.set_window_size(1200, height)
        png = driver.get_screenshot_as_png()
        (tmp_path / "report.png").write_bytes(png)
        # screenshot of the first figure alone must show a plot, not a blank box
        first = driver.find_elements("tag name", "img")[1]
        figure_png = first.screenshot_as_png
    finally:
        driver.quit()
    page = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)
    assert page.shape[0] > 2000 and page.std() > 20
    assert (page < 128).mean() > 0.01  # dark text and lines, not an empty page
    for shot in [figure_png] + model_figures:
        fig = np.asarray(Image.open(io.BytesIO(shot)).convert("RGB"), dtype=int)
        colours = {tuple(c) for c in fig.reshape(-1, 3)[:: 7]}
        assert len(colours) > 30 and fig.std() > 20
