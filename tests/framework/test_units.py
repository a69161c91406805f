"""Units on ports: declared, derived through holds, sums, differences and subsystems, plotted by unit."""

import importlib.util
from pathlib import Path

import matplotlib
import pytest

from blockrc import Constant, DiagramBuilder, Integrator, ZeroOrderHold, simulate
from blockrc.blocks import Gain, LagDifference, MovingAverage, Sum
from blockrc.framework.units import per_second, signal_units, unit_of

matplotlib.use("Agg")
MODELS = Path(__file__).resolve().parents[2] / "models"


def sub_and_top():
    s = DiagramBuilder("plant")
    k = s.add(Gain("torque", 2.0, unit="N.m"))
    x = s.add(Integrator("angle", unit="rad"))
    s.connect(k.output("y"), x.input("u"))
    s.export_input(k.input("u"), "u")
    s.export_output(x.output("y"), "q")
    plant = s.build()
    b = DiagramBuilder("top")
    c = b.add(Constant("ref", 1.0, unit="rad"))
    sub = b.add(plant)
    hold = b.add(ZeroOrderHold("hold", 0.1))
    err = b.add(Sum("err", "+-"))
    rate = b.add(LagDifference("rate", 0.1))
    ma = b.add(MovingAverage("ma", 0.1, derivative_output=True))
    scaled = b.add(Gain("scaled", 3.0))
    b.connect(c.output("y"), err.input("u0"))
    b.connect(sub.output("q"), hold.input("u"))
    b.connect(hold.output("y"), err.input("u1"))
    b.connect(err.output("y"), sub.input("u"))
    b.connect(hold.output("y"), rate.input("u"))
    b.connect(rate.output("y"), ma.input("u"))
    b.connect(ma.output("dy"), scaled.input("u"))
    b.export_output(sub.output("q"), "q")
    b.export_output(err.output("y"), "e")
    b.export_output(scaled.output("y"), "acc")
    return b.build()


def test_units_follow_the_wires_through_subsystems():
    flat = sub_and_top().flat
    assert unit_of(flat, "q") == "rad"  # an exported output of a subsystem
    assert unit_of(flat, "hold.y") == "rad"  # a hold keeps its input's unit
    assert unit_of(flat, "e") == "rad"  # a sum: the unit its inputs share
    assert unit_of(flat, "plant/torque.y") == "N.m"  # a gain with a unit converts
    assert unit_of(flat, "rate.y") == "rad/s" and unit_of(flat, "ma.y") == "rad/s"
    assert unit_of(flat, "acc") == "rad/s2"  # d/dt of a moving average, through a gain without unit
    units = signal_units(flat)
    assert len(units) == len(flat.signals)


def test_per_second_spelling():
    assert [per_second(u) for u in ("rad", "rad/s", "m/s2", "1")] == ["rad/s", "rad/s2", "m/s3", "1/s"]


def test_paper_models_declare_their_units():
    spec = importlib.util.spec_from_file_location("fig4", MODELS / "fig4_arm_inverse_dynamics.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    flat = module.build().flat
    assert [unit_of(flat, n) for n in ("q", "qd", "q_ref", "tau")] == ["rad", "rad/s", "rad", "N.m"]


def test_plot_puts_each_unit_on_its_own_labelled_axis_with_the_legend_outside(tmp_path):
    result = simulate(sub_and_top(), 1.0)
    axes = result.plot(["q", "e", "plant/torque.y", "acc", "ref.y"], path=tmp_path / "p.png")
    assert [ax.get_ylabel() for ax in axes] == ["[rad]", "[N.m]", "[rad/s2]"]
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["q", "e", "ref.y"]
    for ax in axes:  # the legend sits right of the axes, not over the data
        legend_box = ax.get_legend().get_window_extent()
        assert legend_box.x0 >= ax.get_window_extent().x1
    assert (tmp_path / "p.png").stat().st_size > 10_000
    one = result.plot(["q", "acc"], ax=axes[0].figure.add_subplot(111))
    assert one is not None


def test_unlabelled_signals_share_one_axis():
    b = DiagramBuilder("plain")
    c = b.add(Constant("c", 1.0))
    x = b.add(Integrator("x"))
    b.connect(c.output("y"), x.input("u"))
    b.export_output(x.output("y"), "y")
    ax = simulate(b.build(), 0.5).plot(["y", "c.y"])
    assert ax.get_ylabel() == "(no unit declared)"
