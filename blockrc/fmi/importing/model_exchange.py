"""A Model Exchange FMU as a continuous block integrated by blockrc's solver."""

from __future__ import annotations

import warnings
from typing import Any, Mapping, Optional

import numpy as np

from ...errors import SimulationTerminated, SimulationWarning
from .base import FmuBlockBase, feedthrough_ports
from .errors import FmuError
from .instance import FmuInstance, OutputReader
from .variables import PortMap


class ModelExchangeFmu(FmuBlockBase):
    """An FMU's Model Exchange interface as a continuous block (FMI 2 and 3).

    Ports
    -----
    one input per numeric input group, one output per numeric output group (see
    :mod:`~blockrc.fmi.importing.variables`). An output feeds an input through
    directly when the model description's ``ModelStructure`` says so (no
    dependency list: all inputs).

    Equations
    ---------
    ``x' = f(t, x, u, p)`` and ``y = g(t, x, u, p)``, evaluated by the FMU:
    every call sets time, continuous states and the inputs it needs, then reads
    ``getDerivatives`` / ``getContinuousStateDerivatives`` or the outputs. The
    state ``x`` lives in blockrc's context and is integrated by blockrc's solver
    (the interpreted path: the block is not symbolic).

    Timing: continuous; state ``x`` of the FMU's ``numberOfContinuousStates``,
    initial value from the FMU after initialisation (with the constructor's
    parameters and start values).

    Parameters
    ----------
    name : str
        Block name.
    fmu : str, Path or FmuArchive
        The FMU file.
    parameters, start_values, port_map, build_from_sources
        See :class:`~blockrc.fmi.importing.base.FmuBlockBase`.
    ignore_event_indicators : bool
        ``True`` leaves the FMU's event indicators unwatched (faster, and right
        only if they never cross). Default False.

    Events
    ------
    The FMU's event indicators are the block's witness ``event_indicators`` (every
    element, both directions): the scheduler locates their crossings (rule E1).
    The ``nextEventTime`` the FMU announces after initialisation and after each
    event is the block's time event ``next_event_time``. At either, the block
    enters event mode, runs ``newDiscreteStates`` / ``updateDiscreteStates`` to a
    fixed point, returns to continuous-time mode and reads the new states (the
    reset). An FMU that asks to terminate ends the run there with a
    :class:`~blockrc.errors.SimulationWarning`.

    Notes
    -----
    ``completedIntegratorStep`` is not called (the solver has no per-step hook);
    FMUs that need it are not supported. Each run (Simulator) gets its own instance per parameter set,
    freed with the run; since every call sets the whole input of the model
    (t, x, u), the instance holds no state of the run besides its parameters.
    Changing a parameter in the context does not recompute the initial state:
    set it with ``context.set_continuous_state`` or give ``start_values``.
    """

    def __init__(
        self, name: str, fmu: Any, *, parameters: Optional[Mapping[str, Any]] = None,
        start_values: Optional[Mapping[str, Any]] = None, port_map: Optional[PortMap] = None,
        ignore_event_indicators: bool = False, build_from_sources: bool = False,
    ) -> None:
        super().__init__(
            name, fmu, "me", parameters=parameters, start_values=start_values, port_map=port_map,
            build_from_sources=build_from_sources,
        )
        md = self.archive.model_description
        self.n_indicators = 0 if ignore_event_indicators else int(md.numberOfEventIndicators or 0)
        self.n_states = int(md.numberOfContinuousStates)
        for g in self.input_groups:
            self.declare_input(g.name, g.width)
        self._out_slices = {}
        k = 0
        for g in self.output_groups:
            self._out_slices[g.name] = slice(k, k + g.width)
            k += g.width
        self._n_out = k
        probe = self.new_instance()
        try:
            probe.initialize(0.0, self.run_settings(self.parameters))
            x0 = probe.get_states(self.n_states) if self.n_states else np.zeros(0)
            probe.fail_non_finite("fmi%dGetContinuousStates" % probe.major, x0, "initial state", 0.0)
        finally:
            probe.release()
        if self.n_states:
            self.declare_continuous_state(x0, self._fmu_derivative)
        else:
            from ...framework.sample_time import Continuous

            self.declare_sample_time(Continuous())
        if self.n_indicators:  # state events: the FMU's event indicators, located by the scheduler
            self.declare_witness("event_indicators", self._fmu_indicators, "both", width=self.n_indicators,
                                 reset=self._fmu_event)
        self.declare_time_event("next_event_time", self._fmu_next_time, reset=self._fmu_event)
        names = [g.name for g in self.input_groups]
        for g in self.output_groups:
            deps = feedthrough_ports(md, g, self.input_groups)
            self.declare_output(g.name, self._output_callback(g.name, [names.index(d) for d in deps]), width=g.width, depends_on=deps)

    # ------------------------------------------------------------ callbacks
    def _fmu_derivative(self, t: float, x: Any, u: Any, p: Mapping[str, Any]) -> np.ndarray:
        inst = self._instance(t, p, x.resource)
        try:
            self._sync(inst, t, x.continuous, u, range(len(self.input_groups)))
            dx = inst.get_derivatives(self.n_states)
            inst.fail_non_finite(inst.derivatives_function, dx, "state derivative", t)
        except FmuError:
            self._forget(inst, x.resource)
            raise
        return dx

    def _fmu_indicators(self, t: float, x: Any, u: Any, p: Mapping[str, Any]) -> np.ndarray:
        inst = self._instance(t, p, x.resource)
        try:
            self._sync(inst, t, x.continuous, u, range(len(self.input_groups)))
            z = inst.get_event_indicators(self.n_indicators)
            inst.fail_non_finite("fmi%dGetEventIndicators" % inst.major, z, "event indicator", t)
        except FmuError:
            self._forget(inst, x.resource)
            raise
        return z

    def _fmu_next_time(self, t: float, x: Any, p: Mapping[str, Any]) -> float:
        return self._instance(t, p, x.resource).next_event_time

    def _fmu_event(self, t: float, x: Any, u: Any, p: Mapping[str, Any]) -> np.ndarray:
        """An event of the FMU (a crossing or its time event): event mode, iteration, new states."""
        inst = self._instance(t, p, x.resource)
        try:
            self._sync(inst, t, x.continuous, u, range(len(self.input_groups)))
            inst.enter_event_mode()
            next_time, terminate = inst.event_iteration()
            if terminate:
                message = f"the FMU asked to end the simulation at t = {t!r} s"
                warnings.warn(SimulationWarning(f"{message} (block {self.name!r}, FMU {self.archive.label})"), stacklevel=2)
                raise SimulationTerminated(message, block=self.name, fmu=self.archive.label, time=t)
            inst.enter_continuous_time_mode()
            inst.next_event_time = next_time
            x_new = inst.get_states(self.n_states) if self.n_states else np.zeros(0)
            inst.fail_non_finite("fmi%dGetContinuousStates" % inst.major, x_new, "state after an event", t)
            inst.cache["x"] = x_new.tobytes()
            inst.cache["generation"] += 1
        except FmuError:
            self._forget(inst, x.resource)
            raise
        return x_new

    def _output_callback(self, port: str, feed: list[int]) -> Any:
        sl = self._out_slices[port]

        def output(t: float, x: Any, u: Any, p: Mapping[str, Any]) -> np.ndarray:
            inst = self._instance(t, p, x.resource)
            try:
                self._sync(inst, t, x.continuous, u, feed)
                cache = inst.cache
                if cache.get("y_generation") != cache["generation"]:
                    y = cache["outputs"].get(inst)
                    inst.fail_non_finite(inst.get_real_function, y, "output", t)
                    cache["y"], cache["y_generation"] = y, cache["generation"]
            except FmuError:
                self._forget(inst, x.resource)
                raise
            return inst.cache["y"][sl]

        return output

    # ------------------------------------------------------------ instances
    def _instance(self, t: float, p: Mapping[str, Any], resource: Any) -> FmuInstance:
        """The run's instance for the parameters ``p`` (created on first use)."""
        runs = self._runs.of(resource)
        key = self.parameter_key(p)
        inst = runs.get(key)
        if inst is None:
            inst = runs.add(key, lambda: self._start(t, p))
            inst.cache = {"generation": 0, "key": key, "inputs": [inst.channel([g]) for g in self.input_groups],
                          "outputs": OutputReader(inst, self.output_groups)}
        return inst

    def _start(self, t: float, p: Mapping[str, Any]) -> FmuInstance:
        inst = self.new_instance()
        inst.initialize(t, self.run_settings(p))
        return inst

    def _forget(self, inst: FmuInstance, resource: Any) -> None:
        self._runs.of(resource).release(inst.cache["key"])

    def _sync(self, inst: FmuInstance, t: float, x: np.ndarray, u: Any, ports: Any) -> None:
        """Set time, states and the inputs ``ports`` where they changed."""
        cache = inst.cache
        changed = False
        if cache.get("t") != t:
            inst.set_time(t)
            cache["t"] = t
            changed = True
        if self.n_states:
            xb = np.asarray(x, dtype=float).tobytes()
            if cache.get("x") != xb:
                inst.set_states(np.asarray(x, dtype=float))
                cache["x"] = xb
                changed = True
        for j in ports:
            ub = np.asarray(u[j], dtype=float).tobytes()
            if cache.get(("u", j)) != ub:
                cache["inputs"][j].set(inst, np.asarray(u[j], dtype=float).reshape(-1), self.input_groups[j].name)
                cache[("u", j)] = ub
                changed = True
        if changed:
            cache["generation"] += 1


__all__ = ["ModelExchangeFmu"]
