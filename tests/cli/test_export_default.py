"""`blockrc export` picks Co-Simulation for diagrams that read delayed inputs."""

from pathlib import Path

from fmpy import read_model_description

from blockrc.cli.export import default_fmi_type
from blockrc.cli.main import main
from blockrc.model_file import load_model

MODELS = Path(__file__).resolve().parents[2] / "models"

DELAYED = '''
from blockrc import DiagramBuilder, Sine
from blockrc.blocks import MovingAverage

STOP_TIME = 1.0


def build():
    b = DiagramBuilder("averaged")
    s = b.add(Sine("s", 1.0, 2.0))
    ma = b.add(MovingAverage("ma", 0.25))
    b.connect(s.output("y"), ma.input("u"))
    b.export_output(ma.output("y"), "y")
    return b.build()
'''


def test_default_type_follows_the_delayed_reads():
    assert default_fmi_type(load_model(MODELS / "fig2_rc.py").build({})) == "cs"
    assert default_fmi_type(load_model(MODELS / "fig4_arm_inverse_dynamics.py").build({})) == "cs"
    assert default_fmi_type(load_model(MODELS / "demo_multirate.py").build({})) == "me"


def test_export_without_a_type_writes_a_checked_co_simulation_fmu(tmp_path, capsys):
    model = tmp_path / "averaged.py"
    model.write_text(DELAYED)
    target = tmp_path / "averaged.fmu"
    assert main(["export", str(model), "-o", str(target)]) == 0
    out = capsys.readouterr().out
    assert "FMU type  Co-Simulation (it reads delayed inputs; --fmi-type chooses)" in out
    md = read_model_description(str(target))
    assert md.coSimulation is not None and md.modelExchange is None
