"""`blockrc simulate`: the demo model against the exact discrete-time solution, outputs, options."""

import csv
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from blockrc.cli.main import COMMANDS, main

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "models" / "demo_multirate.py"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

# The demo's defaults (models/demo_multirate.py).
K, TAU, T, KP, KI, R = 2.0, 0.5, 0.1, 1.0, 2.0, 1.0


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    data = np.array(rows[1:], dtype=float)
    return header, {name: data[:, i] for i, name in enumerate(header)}


def exact_samples(n, kp=KP, ki=KI):
    """y_k and u_k of the sampled loop, from the exact ZOH discretisation of K / (tau s + 1)."""
    a = np.exp(-T / TAU)
    y = x = 0.0
    ys, us = [], []
    for _ in range(n):
        e = R - y
        u = ki * x + (kp + ki * T) * e
        x += T * e
        ys.append(y)
        us.append(u)
        y = a * y + K * (1 - a) * u
    return np.array(ys), np.array(us)


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    code = main(["simulate", str(DEMO), "--out", str(out), "--no-progress"])
    return code, out


def test_demo_exits_0_and_writes_csv_and_png(demo_run):
    code, out = demo_run
    assert code == 0
    assert (out / "plot.png").read_bytes()[:8] == PNG_MAGIC
    header, cols = read_csv(out / "results.csv")
    assert header[:4] == ["time", "y", "u", "y_monitor"]
    assert "demo_multirate/controller/pi.y" in header and "demo_multirate/plant.y" in header
    assert cols["time"][0] == 0.0 and cols["time"][-1] == pytest.approx(3.0)
    assert np.all(np.diff(cols["time"]) >= 0)


def test_demo_matches_the_exact_sampled_data_solution(demo_run):
    _, out = demo_run
    _, cols = read_csv(out / "results.csv")
    t, y, u = cols["time"], cols["y"], cols["u"]
    ys, us = exact_samples(31)
    for k in range(31):
        at = np.isclose(t, k * T, rtol=0, atol=1e-12)
        assert at.any()
        assert np.max(np.abs(y[at] - ys[k])) < 1e-6, f"y at t = {k * T:g}"
        # u jumps at t_k: the last recorded value at t_k is u_k
        assert abs(u[at][-1] - us[k]) < 1e-6, f"u at t = {k * T:g}"


def test_demo_monitor_holds_y_at_its_own_instants(demo_run):
    _, out = demo_run
    _, cols = read_csv(out / "results.csv")
    t, ym = cols["time"], cols["y_monitor"]
    assert np.all(ym[t < 0.05 - 1e-12] == 0.0)  # before the first hit: zero
    first = ym[(t > 0.05 + 1e-9) & (t < 0.3 - 1e-9)]
    assert np.allclose(first, K * (KP + KI * T) * R * (1 - np.exp(-0.05 / TAU)), rtol=0, atol=1e-9)


def test_summary_names_blocks_timing_engine_and_final_values(tmp_path, capsys):
    assert main(["simulate", str(DEMO), "--out", str(tmp_path), "--stop-time", "1", "--signals", "y,plant.y"]) == 0
    out = capsys.readouterr().out
    assert "6 leaf blocks in 1 subsystem" in out
    assert "1 continuous; 2 periodic 0.1 s; 1 periodic 0.25 s, offset 0.05 s; 1 inherited; 1 constant" in out
    assert "engine    compiled" in out and "wall time" in out
    ys, _ = exact_samples(11)
    final = {line.split()[0]: float(line.split()[1]) for line in out.splitlines() if line.startswith("  ")}
    assert final["y"] == pytest.approx(ys[10], abs=1e-6)
    assert final["plant.y"] == final["y"]
    assert f"wrote     {tmp_path / 'results.csv'}" in out


def test_interpreted_path_agrees(tmp_path, demo_run, capsys):
    _, compiled = demo_run
    assert main(["simulate", str(DEMO), "--out", str(tmp_path), "--path", "interpreted", "--rtol", "1e-10"]) == 0
    assert "engine    interpreted (rtol 1e-10" in capsys.readouterr().out
    _, ci = read_csv(compiled / "results.csv")
    _, ii = read_csv(tmp_path / "results.csv")
    assert np.array_equal(ci["time"], ii["time"])
    assert np.max(np.abs(ci["y"] - ii["y"])) < 1e-6


def test_progress_bar_does_not_change_the_result(tmp_path, demo_run, capsys):
    _, plain = demo_run
    assert main(["simulate", str(DEMO), "--out", str(tmp_path), "--progress"]) == 0
    assert (tmp_path / "results.csv").read_text() == (plain / "results.csv").read_text()


def test_progress_lines_without_a_terminal_do_not_change_the_result(tmp_path, demo_run, capsys, monkeypatch):
    """stderr is not a terminal under capsys: progress comes as plain lines (here one per piece)."""
    from blockrc.cli import simulate as command

    monkeypatch.setattr(command, "PROGRESS_LINE_EVERY_S", 0.0)
    _, plain = demo_run
    assert main(["simulate", str(DEMO), "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("progress  t = ")]
    assert len(lines) > 10 and "of 3 s" in lines[0] and "elapsed" in lines[0], err
    assert (tmp_path / "results.csv").read_text() == (plain / "results.csv").read_text()


def test_a_large_csv_is_announced_with_its_size(tmp_path, demo_run, capsys, monkeypatch):
    from blockrc.cli import simulate as command

    _, plain = demo_run
    monkeypatch.setattr(command, "LARGE_CSV_BYTES", 1000)
    assert main(["simulate", str(DEMO), "--out", str(tmp_path), "--no-progress"]) == 0
    err = capsys.readouterr().err
    size = (tmp_path / "results.csv").stat().st_size
    assert "warning: " in err and "results.csv will be about" in err, err
    estimated_mb = float(err.split("will be about ")[1].split(" MB")[0])
    assert abs(estimated_mb - size / 1e6) <= max(0.05 * size / 1e6, 0.5), (estimated_mb, size)


def test_the_csv_size_estimate_is_close(demo_run):
    from blockrc.cli.simulate import _csv_columns, estimated_csv_bytes
    from blockrc.model_file import load_model
    from blockrc import simulate

    _, plain = demo_run
    diagram = load_model(DEMO).build({})
    result = simulate(diagram, 3.0)
    actual = (plain / "results.csv").stat().st_size
    assert abs(estimated_csv_bytes(result, _csv_columns(diagram.flat)) - actual) < 0.05 * actual


def test_model_options_reach_build(tmp_path, capsys):
    assert main(["simulate", str(DEMO), "--out", str(tmp_path), "--kp", "0.5", "--ki=1", "--stop-time", "0.5"]) == 0
    assert "build(kp=0.5, ki=1.0)" in capsys.readouterr().out
    _, cols = read_csv(tmp_path / "results.csv")
    ys, _ = exact_samples(6, kp=0.5, ki=1.0)
    at = np.isclose(cols["time"], 0.5, rtol=0, atol=1e-12)
    assert np.max(np.abs(cols["y"][at] - ys[5])) < 1e-6


def test_model_with_var_keyword_build_gets_strings(tmp_path, capsys):
    model = tmp_path / "anything.py"
    model.write_text(textwrap.dedent("""
        from blockrc import Constant, DiagramBuilder, Integrator
        SIGNALS = "x.y"
        def build(**options):
            b = DiagramBuilder("anything")
            c = b.add(Constant("c", float(options.get("rate", "1"))))
            x = b.add(Integrator("x"))
            b.connect(c.output("y"), x.input("u"))
            return b.build()
    """))
    assert main(["simulate", str(model), "--rate", "4", "--stop-time", "0.5", "--out", str(tmp_path / "r")]) == 0
    out = capsys.readouterr().out
    assert "build(rate='4')" in out and "0 subsystems" in out
    assert [line.split() for line in out.splitlines() if line.startswith("  ")] == [["x.y", "2"]]


def test_default_output_folder_is_results_model_stem(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", str(DEMO), "--stop-time", "0.2"]) == 0
    assert (tmp_path / "results" / "demo_multirate" / "results.csv").is_file()
    assert (tmp_path / "results" / "demo_multirate" / "plot.png").is_file()


def test_console_script_in_a_subprocess(tmp_path):
    exe = shutil.which("blockrc")
    assert exe is not None, "the blockrc console script is not installed (pip install -e .)"
    proc = subprocess.run(
        [exe, "simulate", "models/demo_multirate.py", "--out", str(tmp_path)],
        cwd=REPO, capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "final values" in proc.stdout and proc.stderr == ""
    header, cols = read_csv(tmp_path / "results.csv")
    assert header[:4] == ["time", "y", "u", "y_monitor"]
    assert cols["y"][-1] == pytest.approx(exact_samples(31)[0][30], abs=1e-6)
    assert (tmp_path / "plot.png").read_bytes()[:8] == PNG_MAGIC


def test_python_dash_m_and_error_exit_code_in_a_subprocess(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "blockrc.cli", "simulate", str(tmp_path / "missing.py")],
        capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: model file not found") and "Traceback" not in proc.stderr


def test_every_registered_command_module_follows_the_protocol():
    import importlib

    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        assert isinstance(module.HELP, str) and module.HELP, name
        assert callable(module.add_arguments) and callable(module.run), name
        assert isinstance(module.MODEL_OPTIONS, bool), name


def test_output_interval_writes_results_on_a_uniform_grid(tmp_path, demo_run, capsys):
    _, every = demo_run
    _, all_rows = read_csv(every / "results.csv")
    assert main(["simulate", str(DEMO), "--out", str(tmp_path), "--output-interval-s", "0.5"]) == 0
    _, grid = read_csv(tmp_path / "results.csv")
    assert np.array_equal(grid["time"], np.arange(7) * 0.5)  # 0, 0.5, ..., 3 (the stop time)
    # each row holds the value just after any hit there: the last recorded sample at that instant
    for t, y in zip(grid["time"], grid["y"]):
        assert y == all_rows["y"][np.flatnonzero(all_rows["time"] == t)[-1]]
    assert main(["simulate", str(DEMO), "--out", str(tmp_path), "--output-interval-s", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--output-interval-s" in err and "-1" in err
