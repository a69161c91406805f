"""``blockrc report``: the HTML renders in headless Chromium with its figures visible."""

import io
import shutil
from pathlib import Path

import numpy as np
import pytest

from blockrc.cli.main import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
MODEL = Path(__file__).parent / "data" / "discrete_pi.py"


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "report.html"
    assert main(["report", str(MODEL), "-o", str(path), "--seeds", "1", "--no-progress"]) == 0
    return path


def test_report_is_self_contained(report):
    text = report.read_text()
    assert "data:image/png;base64," in text
    assert "http://" not in text and "https://" not in text and "<script" not in text
    for needle in ("Condition (13)", "d=3, r=8", "d=3, exact", "VIOLATED", "Range of Kp", "1.992481", "Bode"):
        assert needle in text, needle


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
    fig = np.asarray(Image.open(io.BytesIO(figure_png)).convert("RGB"), dtype=int)
    colours = {tuple(c) for c in fig.reshape(-1, 3)[:: 7]}
    assert len(colours) > 30 and fig.std() > 20
