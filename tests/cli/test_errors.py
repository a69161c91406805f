"""Failures of the command line: exit code 2, `error: ...` naming the file, block and port."""

import textwrap

import pytest

from blockrc.cli.main import main

GOOD = """
from blockrc import Constant, DiagramBuilder, Integrator

STOP_TIME = 1.0

def build():
    b = DiagramBuilder("good")
    c = b.add(Constant("c", 1.0))
    x = b.add(Integrator("x"))
    b.connect(c.output("y"), x.input("u"))
    b.export_output(x.output("y"), "y")
    return b.build()
"""


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_missing_model_file(tmp_path, capsys):
    missing = tmp_path / "nowhere.py"
    code, out, err = run(capsys, "simulate", str(missing))
    assert code == 2
    assert err.startswith("error: model file not found")
    assert f"model: {missing}" in err
    assert "Traceback" not in err


def test_model_file_without_build(tmp_path, capsys):
    path = write(tmp_path, "nobuild.py", "X = 1\n")
    code, _, err = run(capsys, "simulate", str(path))
    assert code == 2
    assert "error: model file defines no build() function" in err
    assert f"model: {path}" in err


def test_build_returning_something_else(tmp_path, capsys):
    path = write(tmp_path, "notdiagram.py", "def build():\n    return 42\n")
    code, _, err = run(capsys, "draw", str(path), "-o", str(tmp_path / "d.svg"))
    assert code == 2
    assert "error: build() did not return a Diagram" in err
    assert f"model: {path}" in err and "found: int" in err


def test_build_returning_the_builder(tmp_path, capsys):
    path = write(tmp_path, "builder.py", "from blockrc import DiagramBuilder\ndef build():\n    return DiagramBuilder('d')\n")
    code, _, err = run(capsys, "simulate", str(path))
    assert code == 2
    assert "returned a DiagramBuilder" in err and "hint: return builder.build()" in err


def test_model_file_that_fails_to_import(tmp_path, capsys):
    path = write(tmp_path, "broken.py", "import no_such_module_for_blockrc\n")
    code, _, err = run(capsys, "simulate", str(path))
    assert code == 2
    assert "error: model file raised an exception while loading" in err
    assert "ModuleNotFoundError" in err and f"model: {path}" in err


def test_not_a_python_file(tmp_path, capsys):
    path = write(tmp_path, "model.txt", "def build(): pass\n")
    code, _, err = run(capsys, "simulate", str(path))
    assert code == 2 and "must be a Python file" in err


UNCONNECTED = """
from blockrc import Constant, DiagramBuilder, Gain, Integrator

def build():
    b = DiagramBuilder("bad")
    b.add(Constant("c", 1.0))
    g = b.add(Gain("g", 2.0))
    x = b.add(Integrator("x"))
    b.connect(g.output("y"), x.input("u"))
    return b.build()
"""


def test_unconnected_input_names_block_and_port(tmp_path, capsys):
    path = write(tmp_path, "unconnected.py", UNCONNECTED)
    code, out, err = run(capsys, "simulate", str(path), "--out", str(tmp_path / "out"))
    assert code == 2
    assert err.startswith("error: input port is not connected\n")
    assert "  block: bad/g\n" in err
    assert "  port: u\n" in err
    assert f"  model: {path}" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_debug_shows_the_traceback(tmp_path, capsys):
    path = write(tmp_path, "unconnected.py", UNCONNECTED)
    code, _, err = run(capsys, "simulate", str(path), "--debug")
    assert code == 2
    assert "Traceback (most recent call last)" in err and "UnconnectedInputError" in err
    assert "error: input port is not connected" in err
    code, _, err = run(capsys, "--debug", "draw", str(path))
    assert code == 2 and "Traceback" in err


def test_unknown_signal(tmp_path, capsys):
    path = write(tmp_path, "good.py", GOOD)
    code, _, err = run(capsys, "simulate", str(path), "--signals", "y,nope.y", "--out", str(tmp_path))
    assert code == 2
    assert "error: unknown signal" in err and "signal: nope.y" in err and "outputs: y" in err


def test_nonpositive_stop_time(tmp_path, capsys):
    path = write(tmp_path, "good.py", GOOD)
    code, _, err = run(capsys, "simulate", str(path), "--stop-time", "-1")
    assert code == 2 and "stop time must be a positive number" in err


def test_invalid_stop_time_in_the_model(tmp_path, capsys):
    path = write(tmp_path, "badstop.py", GOOD.replace("STOP_TIME = 1.0", "STOP_TIME = 'soon'"))
    code, _, err = run(capsys, "simulate", str(path))
    assert code == 2 and "STOP_TIME of the model file must be a positive number" in err and "'soon'" in err


def test_simulation_option_errors_are_blockrc_errors(tmp_path, capsys):
    path = write(tmp_path, "good.py", GOOD)
    code, _, err = run(capsys, "simulate", str(path), "--rtol", "0", "--out", str(tmp_path))
    assert code == 2 and "error: tolerances must be positive" in err


def test_usage_errors_exit_2(capsys):
    assert main([]) == 2
    assert main(["frobnicate"]) == 2
    assert main(["simulate"]) == 2
    assert "usage: blockrc" in capsys.readouterr().err


def test_version_and_help(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("blockrc ")
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "simulate" in out and "draw" in out


def test_unknown_drawing_format(tmp_path, capsys):
    path = write(tmp_path, "good.py", GOOD)
    code, _, err = run(capsys, "draw", str(path), "-o", str(tmp_path / "d.bmp"))
    assert code == 2 and "error: unknown drawing format" in err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--gain", "abc"], "model option has the wrong type"),
        (["--colour", "red"], "unknown option"),
        (["stray"], "unexpected argument"),
        (["--gain"], "model option needs a value"),
        (["--on", "maybe"], "expects true or false"),
    ],
)
def test_bad_model_options(tmp_path, capsys, argv, message):
    path = write(tmp_path, "opts.py", OPTIONS_MODEL)
    code, _, err = run(capsys, "simulate", str(path), *argv)
    assert code == 2
    assert message in err


OPTIONS_MODEL = """
from blockrc import Constant, DiagramBuilder, Integrator

STOP_TIME = 2.0

def build(gain: float = 1.0, on=True):
    b = DiagramBuilder("opts")
    c = b.add(Constant("c", gain if on else 0.0))
    x = b.add(Integrator("x"))
    b.connect(c.output("y"), x.input("u"))
    b.export_output(x.output("y"), "y")
    return b.build()
"""
