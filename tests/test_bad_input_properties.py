"""Bad input never escapes as a raw exception: a property-based test (Hypothesis).

Each entry point in :data:`ENTRY_POINTS` is called with valid arguments except one,
which Hypothesis replaces by a random value of the wrong type, sign or size
(:func:`bad_values`). The call may succeed (some random values are valid) or raise,
but every exception it raises must be a ``BlockrcError``; it may not warn of a
numeric problem either (a ``RuntimeWarning`` such as numpy's complex-to-real cast
means a bad value was taken in silently), and no call may take longer than
:data:`CALL_DEADLINE_S` (Hypothesis' deadline; pytest-timeout stops a call that
never returns).

Every public block of ``blockrc.blocks`` is an entry point (a block added to the
package without an entry in :data:`VALID_BLOCK_ARGUMENTS` fails
``test_every_public_block_is_covered``). Adding another entry point is one line in
:data:`ENTRY_POINTS`, e.g.::

    EntryPoint("simulate", simulate, lambda r: {"diagram": r.diagram, "stop_time_s": 1.0}),

See docs/guarantees.md (G1).
"""

from __future__ import annotations

import inspect
import sys
import warnings
from dataclasses import dataclass, field
from datetime import timedelta
from pathlib import Path
from typing import Any, Callable

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import blockrc.blocks as blocks
from blockrc import DiagramBuilder, SimulationOptions, simulate, simulate_batch
from blockrc.errors import BlockrcError
from blockrc.fmi.export import export_fmu
from blockrc.fmi.importing import fmu_block

#: Longest a single call may take [s].
CALL_DEADLINE_S = 10
#: Random calls per entry point.
EXAMPLES = 60
#: Longest the calls of one entry point may take together [s]: a call that hangs fails the test here.
ITEM_TIMEOUT_S = 180


@dataclass(frozen=True)
class Resources:
    """What valid calls need: a small diagram, an FMU file, a folder to write into."""

    diagram: Any
    fmu: Path
    folder: Path


@dataclass(frozen=True)
class EntryPoint:
    """A public callable, a valid call of it, and the arguments the test may spoil.

    Attributes
    ----------
    name : str
        For the test id.
    call : callable
        The function or class.
    valid : callable
        ``Resources -> dict``: keyword arguments of a call that succeeds.
    extra : tuple of str
        Further keyword arguments taken through ``**options`` (not in the signature).
    """

    name: str
    call: Callable[..., Any]
    valid: Callable[[Resources], dict[str, Any]]
    extra: tuple[str, ...] = field(default=())

    def arguments(self) -> list[str]:
        """The names of the arguments that may be spoiled: the signature's, then ``extra``."""
        target = self.call.__init__ if inspect.isclass(self.call) else self.call
        names = [p.name for p in inspect.signature(target).parameters.values()
                 if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
        return names + list(self.extra)


def _casadi_block_arguments(_: Resources) -> dict[str, Any]:
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    return {"name": "blk", "outputs": {"y": x}, "inputs": u, "state": x, "derivative": u - x}


#: A valid call of every public block (keyword arguments besides ``name``).
VALID_BLOCK_ARGUMENTS: dict[str, Callable[[Resources], dict[str, Any]]] = {
    "CasadiBlock": _casadi_block_arguments,
    "Clock": lambda r: {},
    "Constant": lambda r: {"value": 1.0},
    "Delay": lambda r: {"n": 2, "period_s": 0.1},
    "Demux": lambda r: {"widths": [1, 2]},
    "DiscreteStateSpace": lambda r: {"A": 0.5, "B": 1.0, "C": 1.0, "D": 0.0, "period_s": 0.1},
    "DiscreteTransferFunction": lambda r: {"num": [1.0], "den": [1.0, -0.5], "period_s": 0.1},
    "Enable": lambda r: {"period_s": 0.1, "on_time_s": 0.5},
    "FIR": lambda r: {"coefficients": [0.5, 0.5], "period_s": 0.1},
    "Gain": lambda r: {"gain": 2.0},
    "Integrator": lambda r: {},
    "InternalModel": lambda r: {"N": 4, "period_s": 0.1},
    "LagDifference": lambda r: {"lag_s": 0.1},
    "MovingAverage": lambda r: {"window_s": 0.1},
    "Mux": lambda r: {"widths": 2},
    "Product": lambda r: {},
    "PythonFunction": lambda r: {"function": lambda t, u: u},
    "Saturation": lambda r: {},
    "Selector": lambda r: {"indices": [0], "width": 2},
    "SequenceSource": lambda r: {"values": [1.0, 2.0], "period_s": 0.1},
    "Sine": lambda r: {"frequency_hz": 1.0},
    "StateSpace": lambda r: {"A": -1.0, "B": 1.0, "C": 1.0, "D": 0.0},
    "Step": lambda r: {},
    "Sum": lambda r: {},
    "TransferFunction": lambda r: {"num": [1.0], "den": [1.0, 1.0]},
    "TransportDelay": lambda r: {"delay_s": 0.1},
    "UnitDelay": lambda r: {"period_s": 0.1},
    "ZeroOrderHold": lambda r: {"period_s": 0.1},
    "CoulombFriction": lambda r: {"coulomb": 1.0, "viscous": 0.1},
    "DeadZone": lambda r: {"lower": -0.5, "upper": 0.5},
    "HitCrossing": lambda r: {"level": 0.0, "direction": "both"},
    "PulseTrain": lambda r: {"period_s": 1.0, "width_s": 0.5},
    "Relay": lambda r: {"on_point": 0.5, "off_point": -0.5},
    "Sign": lambda r: {},
}


def _fed(diagram: Any) -> Any:
    """A context of the tiny diagram with its input fixed."""
    ctx = diagram.create_context()
    ctx.fix_input("u", 1.0)
    return ctx


def _block_entry(name: str) -> EntryPoint:
    valid = VALID_BLOCK_ARGUMENTS[name]
    return EntryPoint(name, getattr(blocks, name), lambda r: {"name": "blk", **valid(r)})


ENTRY_POINTS: list[EntryPoint] = [_block_entry(name) for name in sorted(VALID_BLOCK_ARGUMENTS)] + [
    EntryPoint("fmu_block", fmu_block, lambda r: {"name": "plant", "path": r.fmu, "kind": "cs",
                                                  "communication_period_s": 0.01},
               extra=("parameters", "start_values", "port_map", "offset_s", "build_from_sources")),
    EntryPoint("export_fmu", export_fmu, lambda r: {"diagram": r.diagram, "path": r.folder / "tiny.fmu",
                                                    "validate": False}),
    # (no bound on the interval: a valid but large random stop time is then one interval, not a long run)
    EntryPoint("simulate", simulate, lambda r: {"diagram": r.diagram, "stop_time_s": 0.5, "context": _fed(r.diagram),
                                                "max_interval_s": 1e300},
               extra=("rtol", "atol", "engine", "whole_run", "method", "nodes", "max_interval_s", "event_tol_s", "zeno_events")),
    EntryPoint("simulate_batch", simulate_batch, lambda r: {"diagram": r.diagram, "stop_time_s": 0.5,
                                                            "contexts": [_fed(r.diagram)],
                                                            "options": SimulationOptions(max_interval_s=1e300)}),
]


# ------------------------------------------------------------ the bad values
_ODD_OBJECTS = [object(), print, type, Ellipsis, slice(1, 2), {1, 2}, frozenset(), b"\x00", bytearray(b"ab")]
_EDGE_NUMBERS = [0, -1, 0.0, -0.0, -1e-300, 1e-300, float("nan"), float("inf"), -float("inf"), 10**400, -10**400,
                 2**63, 1e308, -1e308, 1j, 1 + 2j, np.float64("nan"), np.int64(-5), np.bool_(True)]


def bad_values() -> st.SearchStrategy[Any]:
    """Values of the wrong type (text, None, objects, complex), sign (negative, zero,
    NaN, infinite) and size (lists of any length, ragged nesting, arrays of any shape,
    huge numbers)."""
    scalars = st.one_of(
        st.none(), st.booleans(), st.integers(min_value=-10**6, max_value=10**6),
        st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(_EDGE_NUMBERS),
        st.text(max_size=6), st.sampled_from(_ODD_OBJECTS),
    )
    sized = st.one_of(
        st.lists(scalars, max_size=6),
        st.tuples(scalars, scalars),
        st.lists(st.lists(st.floats(-1e3, 1e3), max_size=4), max_size=4),  # ragged
        hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=4, min_side=0, max_side=4)),
        hnp.arrays(np.complex128, hnp.array_shapes(max_dims=2, max_side=3)),
        st.dictionaries(st.text(max_size=4), scalars, max_size=3),
    )
    return st.one_of(scalars, sized)


# ------------------------------------------------------------ the tests
@pytest.fixture(scope="module")
def resources(tmp_path_factory: pytest.TempPathFactory) -> Resources:
    lag_fmus = _lag_fmus_module()
    b = DiagramBuilder("tiny")
    gain = b.add(blocks.Gain("g", 2.0, width=1))
    state = b.add(blocks.Integrator("x"))
    b.connect(gain.output("y"), state.input("u"))
    b.export_input(gain.input("u"), "u")
    b.export_output(state.output("y"), "y")
    return Resources(b.build(), lag_fmus.build_lag_fmus()["lag_fmi2"], tmp_path_factory.mktemp("exports"))


def _lag_fmus_module() -> Any:
    """The FMI tests' builder of the lag FMUs (gcc), under the name their conftest gives it."""
    import importlib.util

    name = "blockrc_test_lag_fmus"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, Path(__file__).parent / "fmi" / "fixtures" / "lag_fmus.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def test_every_public_block_is_covered():
    public = {name for name in blocks.__all__ if inspect.isclass(getattr(blocks, name))}
    assert public == set(VALID_BLOCK_ARGUMENTS)


@pytest.mark.parametrize("entry", ENTRY_POINTS, ids=lambda e: e.name)
def test_the_valid_call_succeeds(entry, resources):
    entry.call(**entry.valid(resources))


@pytest.mark.timeout(ITEM_TIMEOUT_S)
@pytest.mark.parametrize("entry", ENTRY_POINTS, ids=lambda e: e.name)
def test_a_bad_argument_raises_only_blockrc_errors(entry, resources):
    names = entry.arguments()

    @settings(max_examples=EXAMPLES, deadline=timedelta(seconds=CALL_DEADLINE_S), database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(data=st.data())
    def check(data: st.DataObject) -> None:
        arguments = entry.valid(resources)
        spoiled = data.draw(st.sampled_from(names), label="argument")
        arguments[spoiled] = data.draw(bad_values(), label="value")
        try:
            with warnings.catch_warnings():  # a numeric warning means a bad value was taken in silently
                warnings.simplefilter("error", RuntimeWarning)
                entry.call(**arguments)
        except BlockrcError:
            pass
        except Exception as exc:  # noqa: BLE001 - the property under test
            pytest.fail(f"{entry.name}({spoiled}={arguments[spoiled]!r}) raised {type(exc).__name__}: {exc}",
                        pytrace=False)

    check()
