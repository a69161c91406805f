"""Names kept one release: each warns with a DeprecationWarning naming its replacement, and still works."""

import pytest

import blockrc
from blockrc import Constant, DiagramBuilder, Integrator, Simulator, simulate, simulate_batch
from blockrc.sweep import ModelFileTarget


def _ramp():
    b = DiagramBuilder("ramp")
    c = b.add(Constant("c", 2.0))
    i = b.add(Integrator("i"))
    b.connect(c.output("y"), i.input("u"))
    b.export_output(i.output("y"), "y")
    return b.build()


def test_stop_time_without_unit_warns_and_runs_to_the_same_end():
    d = _ramp()
    new = simulate(d, stop_time_s=1.5)
    with pytest.warns(DeprecationWarning, match=r"simulate\(stop_time=\.\.\.\).*simulate\(stop_time_s=\.\.\.\)"):
        old = simulate(d, stop_time=1.5)
    assert old["y"][-1, 0] == new["y"][-1, 0] == pytest.approx(3.0)
    with pytest.raises(TypeError, match="give only 'stop_time_s'"), pytest.warns(DeprecationWarning):
        simulate(d, 1.5, stop_time=1.5)
    with pytest.warns(DeprecationWarning, match=r"simulate_batch\(stop_time=\.\.\.\)"):
        (batch,) = simulate_batch(d, stop_time=1.5, contexts=[d.create_context()])
    assert batch["y"][-1, 0] == pytest.approx(3.0)
    with pytest.warns(DeprecationWarning, match=r"advance_to\(stop_time=\.\.\.\)"):
        assert Simulator(d).advance_to(stop_time=0.5)["y"][-1, 0] == pytest.approx(1.0)
    with pytest.raises(TypeError, match="unexpected keyword argument 'stop'"):
        Simulator(d).advance_to(stop=0.5)


def test_path_keyword_of_simulate_warns_and_picks_the_engine():
    with pytest.warns(DeprecationWarning, match=r"simulate\(path=\.\.\.\).*simulate\(engine=\.\.\.\)"):
        result = simulate(_ramp(), 1.0, path="interpreted")
    assert result.engine == simulate(_ramp(), 1.0, engine="interpreted").engine


def test_constant_sample_time_has_its_own_name():
    import blockrc.framework
    import blockrc.framework.sample_time as sample_time

    assert blockrc.ConstantSampleTime is sample_time.ConstantSampleTime
    with pytest.warns(DeprecationWarning, match=r"blockrc\.framework\.Constant .*ConstantSampleTime"):
        assert blockrc.framework.Constant is sample_time.ConstantSampleTime
    with pytest.warns(DeprecationWarning, match=r"sample_time\.Constant .*ConstantSampleTime"):
        assert sample_time.Constant is sample_time.ConstantSampleTime
    assert blockrc.Constant is not sample_time.ConstantSampleTime  # the block keeps the name


def test_the_export_time_keywords_without_unit_warn():
    from blockrc.fmi.export import ValidationSpec

    with pytest.warns(DeprecationWarning) as caught:
        spec = ValidationSpec(stop_time=2.0, step_size=0.05, input_period=0.5)
    assert [str(w.message).split(" is ")[0] for w in caught] == [
        "ValidationSpec(stop_time=...)", "ValidationSpec(step_size=...)", "ValidationSpec(input_period=...)"]
    assert spec == ValidationSpec(stop_time_s=2.0, step_size_s=0.05, input_period_s=0.5)
    with pytest.warns(DeprecationWarning, match=r"ValidationSpec\.step_size\b"):
        assert spec.step_size == 0.05
    with pytest.raises(TypeError, match="unexpected keyword argument 'stop'"):
        ValidationSpec(stop=1.0)


def test_a_model_file_target_keeps_its_old_stop_time_keyword(tmp_path):
    model = tmp_path / "ramp.py"
    model.write_text("from blockrc import Constant, DiagramBuilder, Integrator\n\n"
                     "def build():\n    b = DiagramBuilder('ramp')\n    c = b.add(Constant('c', 2.0))\n"
                     "    i = b.add(Integrator('i'))\n    b.connect(c.output('y'), i.input('u'))\n"
                     "    b.export_output(i.output('y'), 'y')\n    return b.build()\n")
    with pytest.warns(DeprecationWarning, match=r"ModelFileTarget\(stop_time=\.\.\.\)"):
        target = ModelFileTarget(model, ["final:y"], stop_time=2.5)
    assert target.stop_time_s == 2.5 == ModelFileTarget(model, ["final:y"], stop_time_s=2.5).stop_time_s


def test_names_that_moved_to_the_paper_warn_and_resolve():
    import blockrc.fmi
    import blockrc.sweep
    from blockrc.paper import PaperTarget, fig9_cells
    from blockrc.paper.arm_fmu import arm_plant_from_fmu
    from blockrc.paper.dask_runner import dask_runner
    from blockrc.paper.sweep import run_cell

    for package, name, new in [(blockrc.sweep, "PaperTarget", PaperTarget), (blockrc.sweep, "fig9_cells", fig9_cells),
                               (blockrc.sweep, "dask_runner", dask_runner), (blockrc.sweep, "run_paper_cell", run_cell),
                               (blockrc.fmi, "arm_plant_from_fmu", arm_plant_from_fmu)]:
        with pytest.warns(DeprecationWarning, match=rf"{package.__name__}\.{name} is deprecated"):
            assert getattr(package, name) is new
    with pytest.raises(AttributeError, match="no attribute 'nonesuch'"):
        blockrc.sweep.nonesuch  # noqa: B018
    assert blockrc.__version__
