"""A Co-Simulation FMU as a periodic block stepped at its communication period."""

from __future__ import annotations

import warnings
from math import gcd
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from ...errors import SampleTimeError, SimulationTerminated, SimulationWarning
from ...framework.sample_time import TimeLike, to_fraction
from .base import FmuBlockBase, feedthrough_ports
from .errors import FmuError
from .instance import FmuInstance, OutputReader
from .run_instances import RunInstances
from .variables import PortMap

#: The key of the run's instance in its RunInstances.
_INSTANCE = "cs"


class CoSimulationFmu(FmuBlockBase):
    """An FMU's Co-Simulation interface as a periodic block (FMI 2 and 3).

    Ports
    -----
    one input per numeric input group of the model description (``u[1]``,
    ``u[2]`` -> ``u``, width 2; FMI 3 arrays keep their size), one output per
    numeric output group. An output feeds through the inputs its
    ``ModelStructure`` entry lists (none listed: all), unless
    ``direct_feedthrough=False``.

    Equations
    ---------
    At each hit ``t_k = offset + k h`` (``h`` the communication period):

    * the outputs are ``y_k``: an output with feedthrough is read after setting
      ``u_k = u(t_k)``, ``y_k = g(x_k, u_k)``; an output without feedthrough is
      the FMU's output after the step that ended at ``t_k``;
    * then the inputs are sampled, ``u_k`` (after every upstream block was
      evaluated at ``t_k``), set, and ``doStep(t_k, h)`` advances the FMU to
      ``t_{k+1}``.

    At the first hit the run's own instance is initialised with the actual
    inputs ``u(t_0)`` and the outputs are read from it. Between hits the outputs
    are held (``y(t) = y_k`` for ``t_k <= t < t_{k+1}``). An input that changes
    inside a communication step is seen only at the next hit: that is the
    communication-step error, of order ``h`` for a continuous input (order
    ``h^2`` with ``interpolate_inputs``).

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
    direct_feedthrough : bool, optional
        ``False`` declares every output without feedthrough (each output at
        ``t_k`` is then the FMU's output after the previous step; breaks loops
        through FMUs that over-declare dependencies). Default: from the
        ``ModelStructure``.
    interpolate_inputs : bool
        Set the first derivative of every real input before each step
        (``fmi2SetRealInputDerivatives``, estimated from the last two samples),
        so the FMU extrapolates its inputs linearly over the step. Needs an
        FMI 2 FMU that declares ``canInterpolateInputs``.

    Notes
    -----
    The discrete state is ``[run, y]``: ``run`` numbers the run's FMU instance
    (0 before the first step, negative once the FMU has asked to end the run),
    ``y`` the outputs after the last step. Each run (each Simulator) has its
    own instance, created at its first hit and freed when the run ends or the
    FMU fails, so two contexts of one diagram never share an instance. When the
    FMU asks to terminate, the block issues a
    :class:`~blockrc.errors.SimulationWarning` and raises
    :class:`~blockrc.errors.SimulationTerminated` with the time reached.
    """

    def __init__(
        self, name: str, fmu: Any, communication_period_s: Optional[TimeLike] = None, offset_s: TimeLike = 0, *,
        parameters: Optional[Mapping[str, Any]] = None, start_values: Optional[Mapping[str, Any]] = None,
        port_map: Optional[PortMap] = None, build_from_sources: bool = False,
        direct_feedthrough: Optional[bool] = None, interpolate_inputs: bool = False,
    ) -> None:
        super().__init__(
            name, fmu, "cs", parameters=parameters, start_values=start_values, port_map=port_map,
            build_from_sources=build_from_sources,
        )
        md = self.archive.model_description
        if communication_period_s is None:
            de = md.defaultExperiment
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
        den = self.period.denominator * self.offset.denominator // gcd(self.period.denominator, self.offset.denominator)
        self._hit_grid = (self.offset.numerator * (den // self.offset.denominator),
                          self.period.numerator * (den // self.period.denominator), den)
        self.interpolate_inputs = bool(interpolate_inputs)
        if self.interpolate_inputs and not (self.archive.fmi_major == 2 and md.coSimulation.canInterpolateInputs):
            raise FmuError(
                "the FMU cannot interpolate its inputs", block=name, fmu=self.archive.label, parameter="interpolate_inputs",
                expected="an FMI 2 Co-Simulation FMU with canInterpolateInputs=\"true\"",
                found=f"FMI {self.archive.fmi_major}, canInterpolateInputs={md.coSimulation.canInterpolateInputs}",
            )
        for g in self.input_groups:
            self.declare_input(g.name, g.width)
        self._all_inputs = range(len(self.input_groups))
        self._out_slices = {}
        k = 1
        for g in self.output_groups:
            self._out_slices[g.name] = slice(k, k + g.width)
            k += g.width
        self._n_out = k - 1
        names = [g.name for g in self.input_groups]
        self._feed: dict[str, list[int]] = {}
        for g in self.output_groups:
            deps = feedthrough_ports(md, g, self.input_groups) if direct_feedthrough is not False else ()
            self._feed[g.name] = [names.index(d) for d in deps]
        self._start_inputs = [g.start() for g in self.input_groups]
        self._initial: dict[bytes, np.ndarray] = {}
        y0 = self._initial_outputs(self.parameters)
        self.declare_discrete_state(np.concatenate([[0.0], y0]))
        for g in self.output_groups:
            feed = self._feed[g.name]
            # without feedthrough an output is, after the first step, the values read after it (in the state)
            self.declare_output(g.name, self._output_callback(g.name, feed), width=g.width,
                                depends_on=tuple(names[j] for j in feed),
                                state_slice=None if feed else self._out_slices[g.name])
        self.declare_periodic_update(self.period, self.offset, self._fmu_update)

    # ------------------------------------------------------------ callbacks
    # The discrete state is [phase, outputs...]: phase 0 before the run's first
    # step, 1 while its instance steps, -1 once the FMU asked to end. The instance
    # itself lives in the run's resource (``x.resource``, a RunInstances).

    def _output_callback(self, port: str, feed: list[int]) -> Any:
        sl = self._out_slices[port]
        group = next(g for g in self.output_groups if g.name == port)

        def output(t: float, x: Any, u: Any, p: Mapping[str, Any]) -> np.ndarray:
            xd = x.discrete
            phase = xd[0]
            runs = self._runs.of(x.resource)
            if phase == 0.0:
                return self._first_outputs(t, u, p, runs)[sl.start - 1: sl.stop - 1]
            if phase < 0.0 or not feed:
                return xd[sl]
            inst = self._instance_of(runs, t)
            try:
                self._set_inputs(inst, u, feed)
                channel = inst.cache.get(port)
                if channel is None:
                    channel = inst.cache[port] = OutputReader(inst, [group])
                y = channel.get(inst)
                inst.fail_non_finite(inst.get_real_function, y, "output", t)
            except FmuError:
                runs.release(_INSTANCE)
                raise
            return y

        return output

    def _fmu_update(self, t: float, x: Any, u: Any, p: Mapping[str, Any]) -> np.ndarray:
        xd = x.discrete
        phase = xd[0]
        runs = self._runs.of(x.resource)
        if phase > 0:
            inst = self._instance_of(runs, t)
        elif phase < 0:
            self._end_run(t, t)
        else:
            inst = self._adopt_first_instance(t, u, p, runs)
        h = self._next_hit(t) - t
        try:
            self._set_inputs(inst, u, self._all_inputs)
            if self.interpolate_inputs:
                self._set_input_derivatives(inst, t, u)
            reached = inst.do_step(t, h)
            if self.interpolate_inputs:  # the FMU extrapolated its inputs: set them again at the next hit
                for j in self._all_inputs:
                    inst.cache[("u", j)] = b""
            xd_next = inst.cache["outputs"].get(inst, lead=1)
            inst.fail_non_finite(inst.get_real_function, xd_next[1:], "output after doStep",
                                 t + h if reached is None else reached)
        except FmuError:
            runs.release(_INSTANCE)
            raise
        if reached is None:
            xd_next[0] = 1.0
            return xd_next
        runs.release(_INSTANCE)  # terminate + freeInstance: the FMU asked to end
        if reached < t + h - 1e-9 * max(h, abs(t)):
            self._end_run(t, reached)  # it stopped inside the step: the run ends there
        xd_next[0] = -1.0  # shown at the next hit, where the run ends
        return xd_next

    # ------------------------------------------------------------ instances
    def _first_inputs(self, u: Sequence[Any]) -> list[np.ndarray]:
        """The inputs to initialise with: the actual ones, a not-yet-evaluated (NaN) port at its start value."""
        out = []
        for j, g in enumerate(self.input_groups):
            value = np.asarray(u[j], dtype=float).reshape(-1) if j < len(u) else np.full(g.width, np.nan)
            start = self._start_inputs[j]
            if not np.isfinite(value).all() and start is not None:
                value = start
            out.append(value)
        return out

    @staticmethod
    def _signature(t: float, inputs: Sequence[np.ndarray]) -> bytes:
        return np.asarray([t], dtype=float).tobytes() + b"".join(np.asarray(v, dtype=float).tobytes() for v in inputs)

    def _first_outputs(self, t: float, u: Sequence[Any], p: Mapping[str, Any], runs: RunInstances) -> np.ndarray:
        """Outputs at the first hit, from the run's instance initialised with the inputs at ``t``.

        Before the first hit (``t`` is not a hit: offset > 0, S4) they are the
        outputs after initialisation with the inputs' start values.
        """
        if not self._is_hit(t):
            return self._initial_outputs(p)
        inputs = self._first_inputs(u)
        signature = self._signature(t, inputs)
        inst = runs.get(_INSTANCE)
        if inst is not None and inst.cache["initialised_with"] == signature:
            return inst.cache["first_outputs"]
        if inst is not None:
            runs.release(_INSTANCE)  # initialised with other inputs: start again with these
        try:
            inst = runs.add(_INSTANCE, lambda: self._start(t, inputs, p))
        except FmuError:
            if any(np.any(v != 0.0) for v in inputs):
                raise
            # inputs all zero: the scheduler's values before the first hit (S4); an FMU that refuses
            # zero inputs shows its outputs after initialisation with their start values instead
            return self._initial_outputs(p)
        if runs is self._runs.outside:  # outside a run: a throwaway instance
            try:
                return inst.cache["first_outputs"]
            finally:
                runs.release(_INSTANCE)
        return inst.cache["first_outputs"]

    def _adopt_first_instance(self, t: float, u: Sequence[Any], p: Mapping[str, Any], runs: RunInstances) -> FmuInstance:
        """The run's instance at its first step: the one the outputs came from, if initialised with these inputs."""
        inputs = self._first_inputs(u)
        inst = runs.get(_INSTANCE)
        if inst is not None and inst.cache["initialised_with"] == self._signature(t, inputs):
            return inst
        if inst is not None:
            runs.release(_INSTANCE)
        return runs.add(_INSTANCE, lambda: self._start(t, inputs, p))

    def _instance_of(self, runs: RunInstances, t: float) -> FmuInstance:
        inst = runs.get(_INSTANCE)
        if inst is None:
            raise FmuError(
                "the FMU instance of this run was already freed", block=self.name, fmu=self.archive.label, time=t,
                hint="a run cannot continue after its FMU failed or after block.close()",
            )
        return inst

    def _start(self, t: float, inputs: Sequence[np.ndarray], p: Mapping[str, Any]) -> FmuInstance:
        """A new instance, initialised at ``t`` with the parameters ``p`` and ``inputs``; outputs read."""
        inst = self.new_instance()
        try:
            settings = self.run_settings(p) + list(zip(self.input_groups, inputs))
            inst.initialize(t, settings)
            cache = inst.cache
            cache["inputs"] = [inst.channel([g]) for g in self.input_groups]
            cache["outputs"] = OutputReader(inst, self.output_groups)
            for j, value in enumerate(inputs):
                cache[("u", j)] = np.asarray(value, dtype=float).tobytes()
            y = cache["outputs"].get(inst)
            inst.fail_non_finite(inst.get_real_function, y, "output after initialisation", t)
        except BaseException:
            inst.release()
            raise
        cache["first_outputs"] = y
        cache["initialised_with"] = self._signature(t, inputs)
        return inst

    # ------------------------------------------------------------ helpers
    def _set_inputs(self, inst: FmuInstance, u: Sequence[Any], ports: Any) -> None:
        """Set the inputs ``ports`` that changed since they were last set."""
        cache = inst.cache
        channels = cache["inputs"]
        for j in ports:
            value = u[j]
            raw = value.tobytes() if isinstance(value, np.ndarray) else np.asarray(value, dtype=float).tobytes()
            if cache[("u", j)] != raw:
                channels[j].set(inst, np.asarray(value, dtype=float).reshape(-1), self.input_groups[j].name)
                cache[("u", j)] = raw

    def _set_input_derivatives(self, inst: FmuInstance, t: float, u: Sequence[Any]) -> None:
        """First derivatives of the real inputs from the last two samples (0 at the first step), set in the FMU."""
        cache = inst.cache
        real = [j for j, g in enumerate(self.input_groups) if g.kind == "real"]
        if not real:
            return
        now = np.concatenate([np.asarray(u[j], dtype=float).reshape(-1) for j in real])
        t_last, last = cache.get("last_sample", (t, now))
        cache["last_sample"] = (t, now)
        derivatives = (now - last) / (t - t_last) if t > t_last else np.zeros_like(now)
        inst.set_real_input_derivatives([self.input_groups[j] for j in real], derivatives)

    def _end_run(self, t: float, reached: float) -> None:
        """Warn and raise :class:`SimulationTerminated`: the FMU asked to end the run at ``reached``."""
        message = f"the FMU asked to end the simulation at t = {reached!r} s"
        warnings.warn(SimulationWarning(f"{message} (block {self.name!r}, FMU {self.archive.label}); the run ends there"),
                      stacklevel=2)
        raise SimulationTerminated(message, block=self.name, fmu=self.archive.label, time=reached)

    def _hit_index(self, t: float) -> int:
        """The k of the hit nearest to ``t`` (hits are ``(N0 + k P) / D`` in exact integers)."""
        n0, step, den = self._hit_grid
        return round((t * den - n0) / step)

    def _is_hit(self, t: float) -> bool:
        n0, step, den = self._hit_grid
        k = self._hit_index(t)
        return k >= 0 and (n0 + k * step) / den == t

    def _next_hit(self, t: float) -> float:
        """The hit after the one at ``t``, correctly rounded like the scheduler's (integer true division)."""
        n0, step, den = self._hit_grid
        return (n0 + (self._hit_index(t) + 1) * step) / den

    def _initial_outputs(self, p: Mapping[str, Any]) -> np.ndarray:
        """Outputs after initialisation with the inputs' start values, per parameter set (before the first hit)."""
        key = self.parameter_key(p)
        if key not in self._initial:
            inputs = [s if s is not None else np.zeros(g.width) for s, g in zip(self._start_inputs, self.input_groups)]
            inst = self._start(float(self.offset), inputs, p)
            try:
                y = inst.cache["first_outputs"]
            finally:
                inst.release()
            if len(self._initial) > 16:
                self._initial.clear()
            self._initial[key] = y
        return self._initial[key]


__all__ = ["CoSimulationFmu"]
