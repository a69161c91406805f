"""``blockrc bench``: the command finds the checkout's benchmarks and runs them for real."""

from __future__ import annotations

import json

from blockrc.cli.main import main


def test_help_lists_the_sub_benchmarks(capsys):
    assert main(["bench", "--help"]) == 0
    out = capsys.readouterr().out
    for suite in ("paper", "build", "chain", "profile"):
        assert suite in out
    assert "--profile" in out and "--rows" in out


def test_floor_and_scipy_rows_meet_the_accuracy_and_write_json(tmp_path, capsys):
    path = tmp_path / "rows.json"
    code = main(["bench", "paper", "--rows", "floor,scipy", "--repeats", "1", "--no-progress",
                 "--json", str(path), "--results-dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0, out
    doc = json.loads(path.read_text())
    names = [row["name"] for row in doc["rows"]]
    assert len(names) == 2 and "floor" in names[0]
    for row in doc["rows"]:
        assert set(("name", "median_s", "max_error", "ratio_to_floor")) <= set(row)
        assert 0.0 < row["max_error"] <= 1e-8
        assert row["median_s"] > 0.0
    assert doc["rows"][0]["ratio_to_floor"] == 1.0
    # the independent equations of the benchmark agree with blockrc at tight tolerances
    assert doc["reference"]["blockrc_rtol_1e-12_vs_reference"] < 1e-9
    assert "accuracy check passed" in out


def test_unknown_row_is_a_usage_error(tmp_path):
    code = main(["bench", "paper", "--rows", "nonesuch", "--no-progress", "--results-dir", str(tmp_path)])
    assert code != 0
