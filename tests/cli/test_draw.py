"""`blockrc draw`: a thin command over blockrc.drawing."""

from pathlib import Path

import pytest

from blockrc.cli.main import main

pytestmark = pytest.mark.needs_program("dot")

DEMO = Path(__file__).resolve().parents[2] / "models" / "demo_multirate.py"


def test_draw_demo_as_svg(tmp_path, capsys):
    target = tmp_path / "demo.svg"
    assert main(["draw", str(DEMO), "-o", str(target)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {target}"
    svg = target.read_text()
    for name in ("reference", "controller", "error", "sampler", "pi", "plant", "monitor"):
        assert f">{name}</text>" in svg
    assert "periodic 0.25 s, offset 0.05 s" in svg


def test_draw_png_with_model_options_and_no_edge_labels(tmp_path):
    target = tmp_path / "demo.png"
    assert main(["draw", str(DEMO), "--output", str(target), "--period-s", "0.2", "--no-edge-labels"]) == 0
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_draw_default_output(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["draw", str(DEMO)]) == 0
    assert (tmp_path / "results" / "demo_multirate" / "diagram.svg").is_file()
