"""``blockrc analyze``: printed summary, JSON fields, errors."""

import json

import pytest

from blockrc.cli.main import main

FIELDS = {"degree", "r", "kp", "T", "max_abs_L_minus_1", "omega_at_max", "certified", "method"}
LIFTED = {"spectral_radius", "norm2", "predicted_rate", "simulated_rate"}


def test_analyze_writes_the_condition_13_fields(tmp_path, capsys):
    out = tmp_path / "a.json"
    assert main(["analyze", "--degree", "3", "--r", "4", "--kp", "1", "--T", "0.5", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert FIELDS <= set(data)
    assert data["certified"] is True and data["r"] == 4
    assert data["max_abs_L_minus_1"] == pytest.approx(0.0037735580382, abs=1e-12)
    assert 1.99 < data["kp_range"][1] < 2.0
    assert "holds" in capsys.readouterr().out


def test_analyze_exact_and_violating_gain(tmp_path, capsys):
    out = tmp_path / "b.json"
    assert main(["analyze", "--exact", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["r"] is None
    assert main(["analyze", "--kp", "2.5"]) == 0
    assert "VIOLATED" in capsys.readouterr().out


def test_analyze_lifted_adds_the_rates(tmp_path):
    out = tmp_path / "c.json"
    assert main(["analyze", "--lifted", "--gamma", "0.5", "--seed", "3", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert FIELDS | LIFTED <= set(data)
    assert abs(data["predicted_rate"] - data["simulated_rate"]) < 0.1 * data["simulated_rate"]


def test_analyze_errors_exit_with_2(capsys):
    assert main(["analyze", "--degree", "4"]) == 2
    assert "odd spline degree" in capsys.readouterr().err
    assert main(["analyze", "--lifted", "--exact"]) == 2
    assert main(["analyze", "--r", "3", "--exact"]) == 2
