"""A Co-Simulation FMU as a periodic block stepped at its communication period."""

from __future__ import annotations

import itertools
from fractions import Fraction
from typing import Any, Mapping, Optional

import numpy as np

from ...errors import SampleTimeError
from ...framework.sample_time import TimeLike, to_fraction
from .base import FmuBlockBase
from .errors import FmuError
from .instance import FmuInstance
from .lifetime import current_run
from .variables import PortMap

_RUN_IDS = itertools.count(1)


class CoSimulationFmu(FmuBlockBase):
    """An FMU's Co-Simulation interface as a periodic block (FMI 2 and 3).

    Ports
    -----
    one input per input group of the model description (``u[1]``, ``u[2]`` ->
    ``u``, width 2; FMI 3 arrays keep their size), one output per real output
    group. Outputs have no direct feedthrough.

    Equations
    ---------
    At each hit ``t_k = offset + k h`` (``h`` the communication period):

    * the outputs are ``y_k = y(t_k)``, the FMU's outputs at the end of the step
      that ended at ``t_k`` (at the first hit: after initialisation);
    * then the inputs are sampled, ``u_k = u(t_k)`` (after every upstream block
      was evaluated at ``t_k``), set, and ``doStep(t_k, h)`` advances the FMU to
      ``t_{k+1}``.

    Between hits the outputs are held (``y(t) = y_k`` for ``t_k <= t < t_{k+1}``).
    So the FMU sees its inputs as a zero-order hold of period ``h`` and blockrc
    sees its outputs delayed by nothing and held for one period -- the standard
    Jacobi co-simulation step. An input that changes inside a communication step
    is seen only at the next hit: that is the communication-step error, of
    order ``h`` for a continuous input.

    Timing: periodic(``communication_period_s``, ``offset_s``). The FMU's start
    time is its first hit.

    Parameters
    ----------
    name : str
        Block name.
    fmu : str, Path or FmuArchive
        The FMU file.
    communication_period_s : float or Fraction
        The communication step ``h`` [s]; a sample time of the diagram. Default:
        the model description's ``DefaultExperiment stepSize``.
    offset_s : float or Fraction
        Offset of the first hit [s].
    parameters, start_values, port_map, build_from_sources
        See :class:`~blockrc.fmi.importing.base.FmuBlockBase`.

    Notes
    -----
    The discrete state is ``[run, y]``: ``run`` numbers the run's FMU instance
    (0 before the first step), ``y`` the outputs after the last step. Each run
    (each Simulator) instantiates the FMU at its first hit and frees it when the
    run ends or the FMU fails, so two contexts of one diagram never share an
    instance.
    """

    def __init__(
        self, name: str, fmu: Any, communication_period_s: Optional[TimeLike] = None, offset_s: TimeLike = 0, *,
        parameters: Optional[Mapping[str, Any]] = None, start_values: Optional[Mapping[str, Any]] = None,
        port_map: Optional[PortMap] = None, build_from_sources: bool = False,
    ) -> None:
        super().__init__(
            name, fmu, "cs", parameters=parameters, start_values=start_values, port_map=port_map,
            build_from_sources=build_from_sources,
        )
        if communication_period_s is None:
            de = self.archive.model_description.defaultExperiment
            if de is None or de.stepSize is None:
                raise FmuError(
                    "no communication period given and the FMU has no default step size", block=name,
                    fmu=self.archive.label, parameter="communication_period_s", expected="a period in seconds",
                )
            communication_period_s = str(de.stepSize)
        try:
            self.period = to_fraction(communication_period_s, "communication period")
            self.offset = to_fraction(offset_s, "offset")
        except SampleTimeError as exc:  # name the block first, as for every sample time
            raise SampleTimeError(exc.message, block=name, fmu=self.archive.label, **exc.context) from None
        for g in self.input_groups:
            self.declare_input(g.name, g.width)
        self._out_slices = {}
        k = 1
        self._out_vrs: list[int] = []
        for g in self.output_groups:
            self._out_slices[g.name] = slice(k, k + g.width)
            self._out_vrs += g.value_references
            k += g.width
        self._n_out = k - 1
        self._initial: dict[bytes, np.ndarray] = {}
        y0 = self._initial_outputs(self.parameters)
        self.declare_discrete_state(np.concatenate([[0.0], y0]))
        for g in self.output_groups:
            self.declare_output(g.name, self._output_callback(g.name), width=g.width, depends_on=())
        self.declare_periodic_update(self.period, self.offset, self._fmu_update)

    # ------------------------------------------------------------ callbacks
    def _output_callback(self, port: str) -> Any:
        sl = self._out_slices[port]

        def output(t: float, x: Any, u: Any, p: Mapping[str, Any]) -> np.ndarray:
            xd = x.discrete
            if xd[0] == 0.0:
                return self._initial_outputs(p)[sl.start - 1: sl.stop - 1]
            return xd[sl]

        return output

    def _fmu_update(self, t: float, x: Any, u: Any, p: Mapping[str, Any]) -> np.ndarray:
        xd = x.discrete
        run = int(xd[0])
        if run == 0:
            run = next(_RUN_IDS)
            inst = self._runs.add(run, lambda: self._start(t, u, p), current_run())
        else:
            inst = self._runs.get(run)
            if inst is None:
                raise FmuError(
                    "the FMU instance of this run was already freed", block=self.name, fmu=self.archive.label, time=t,
                    hint="a run cannot continue after its FMU failed or after block.close()",
                )
            self._set_inputs(inst, u)
        h = self._next_hit(t) - t
        try:
            inst.do_step(t, h)
            y = inst.get_real(self._out_vrs, self._n_out)
            inst.fail_non_finite(inst.get_real_function, y, "output after doStep", t + h)
        except FmuError:
            self._runs.release(run)
            raise
        return np.concatenate([[float(run)], y])

    # ------------------------------------------------------------ helpers
    def _start(self, t: float, u: Any, p: Mapping[str, Any]) -> FmuInstance:
        inst = self.new_instance()
        settings = self.run_settings(p) + [(g, np.asarray(v, float)) for g, v in zip(self.input_groups, u)]
        inst.initialize(t, settings)
        return inst

    def _set_inputs(self, inst: FmuInstance, u: Any) -> None:
        for g, value in zip(self.input_groups, u):
            inst.set_real(g.value_references, np.asarray(value, dtype=float).reshape(-1))

    def _next_hit(self, t: float) -> float:
        k = round((Fraction(t) - self.offset) / self.period)
        return float(self.offset + (k + 1) * self.period)

    def _initial_outputs(self, p: Mapping[str, Any]) -> np.ndarray:
        """Outputs after initialisation (inputs at their start values), per parameter set."""
        key = self.parameter_key(p)
        if key not in self._initial:
            inst = self.new_instance()
            try:
                inst.initialize(float(self.offset), self.run_settings(p))
                y = inst.get_real(self._out_vrs, self._n_out)
                inst.fail_non_finite(inst.get_real_function, y, "initial output", float(self.offset))
            finally:
                inst.release()
            if len(self._initial) > 16:
                self._initial.clear()
            self._initial[key] = y
        return self._initial[key]


__all__ = ["CoSimulationFmu"]
