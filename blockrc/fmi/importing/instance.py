"""One FMU instance on top of FMPy, with every failure turned into an FmuError.

:class:`FmuInstance` wraps FMPy's ``FMU2Model``, ``FMU2Slave``, ``FMU3Model`` and
``FMU3Slave`` behind one small interface (set/get reals, initialise, step,
derivatives). Every FMI call goes through :meth:`FmuInstance.call`: FMPy raises
``FMICallException`` for a status worse than warning, which becomes a
:class:`~blockrc.fmi.importing.errors.FmuRunError` naming the FMU, the FMI
function, the status and the simulation time -- after the instance is released
as the standard allows (after error or discard: ``freeInstance``; after fatal:
no further call, the instance is abandoned). A normal release calls
``terminate`` then ``freeInstance``.
"""

from __future__ import annotations

import ctypes
import itertools
import weakref
from typing import Any, Callable, Optional, Sequence

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi2 import calloc as fmi2_calloc
from fmpy.fmi2 import free as fmi2_free
from fmpy.fmi3 import FMU3Model, FMU3Slave

from .archive import FmuArchive
from .errors import STATUS_NAMES, FmuError, FmuRunError, status_name
from .variables import VariableGroup

_CLASSES = {(2, "me"): FMU2Model, (2, "cs"): FMU2Slave, (3, "me"): FMU3Model, (3, "cs"): FMU3Slave}
_FMI2_SETTERS = {"Real": "setReal", "Integer": "setInteger", "Enumeration": "setInteger", "Boolean": "setBoolean", "String": "setString"}
_DOUBLE_P = ctypes.POINTER(ctypes.c_double)

#: Instances created and not yet released (for diagnostics and tests).
_LIVE: set[int] = set()
_NUMBERS = itertools.count(1)
#: Open instances per (FMU file, interface), for ``canBeInstantiatedOnlyOncePerProcess``.
_OPEN_BY_FILE: dict[tuple[str, str], int] = {}


def live_instances() -> int:
    """How many FMU instances exist that were not yet released."""
    return len(_LIVE)


class _Handle:
    """The FMPy object and what may still be called on it (kept out of FmuInstance
    so that a weakref finalizer can release it without keeping the wrapper alive)."""

    def __init__(self, fmu: Any, number: int, key: tuple[str, str]) -> None:
        self.fmu = fmu
        self.number = number
        self.key = key
        _OPEN_BY_FILE[key] = _OPEN_BY_FILE.get(key, 0) + 1
        self.instantiated = False
        self.initialized = False
        self.released = False
        self.keep: Any = None

    def release(self, terminate: bool = True, free: bool = True) -> None:
        if self.released:
            return
        self.released = True
        _LIVE.discard(self.number)
        _OPEN_BY_FILE[self.key] -= 1
        if not self.instantiated:
            return
        try:
            if terminate and self.initialized:
                self.fmu.terminate()
        except Exception:  # noqa: BLE001 - releasing must not raise; the FMU is dropped anyway
            pass
        if free:
            try:
                self.fmu.freeInstance()
            except Exception:  # noqa: BLE001
                pass


class FmuInstance:
    """An instantiated FMU of one interface (``"me"`` or ``"cs"``).

    Parameters
    ----------
    archive : FmuArchive
        The checked FMU.
    kind : {"me", "cs"}
        Model Exchange or Co-Simulation.
    block : str
        Name of the block that owns the instance (for messages).
    """

    def __init__(self, archive: FmuArchive, kind: str, block: str) -> None:
        self.archive = archive
        self.kind = kind
        self.block = block
        self.major = archive.fmi_major
        md = archive.model_description
        unzip = archive.extract_for(kind)
        interface = getattr(md, "modelExchange" if kind == "me" else "coSimulation")
        key = (str(archive.path), kind)
        if getattr(interface, "canBeInstantiatedOnlyOncePerProcess", False) and _OPEN_BY_FILE.get(key):
            raise FmuError(
                "the FMU can be instantiated only once per process and an instance is open", block=block,
                fmu=archive.label, hint="let the other run finish (or call block.close()) first",
            )
        number = next(_NUMBERS)
        try:
            fmu = _CLASSES[(self.major, kind)](
                guid=md.guid if self.major == 2 else md.instantiationToken,
                unzipDirectory=unzip,
                modelIdentifier=archive.model_identifier(kind),
                instanceName=f"{block}_{number}",
            )
        except Exception as exc:  # noqa: BLE001 - FMPy raises plain exceptions when loading
            raise FmuError(
                "the FMU's binary could not be loaded", block=block, fmu=archive.label, found=str(exc)[:300],
            ) from exc
        self._h = _Handle(fmu, number, key)
        weakref.finalize(self, self._h.release)
        _LIVE.add(number)
        self.time = float("nan")
        #: Per-instance memo of the values last set (used by the Model Exchange block).
        self.cache: dict[Any, Any] = {}
        #: The FMU's log messages (status label, text), most recent last.
        self.log: list[tuple[str, str]] = []
        try:
            if self.major == 2:
                fmu.instantiate(callbacks=self._fmi2_callbacks())
            elif kind == "cs":
                fmu.instantiate(eventModeUsed=False, earlyReturnAllowed=False, logMessage=self._fmi3_logger())
            else:
                fmu.instantiate(logMessage=self._fmi3_logger())
        except Exception as exc:  # noqa: BLE001
            self._h.release(terminate=False, free=False)
            raise FmuError(
                "the FMU could not be instantiated", block=block, fmu=archive.label,
                function=f"fmi{self.major}Instantiate" + ("" if self.major == 2 else ("ModelExchange" if kind == "me" else "CoSimulation")),
                found=str(exc)[:300], log=self.last_messages(),  # the FMU's own reason ("wrong GUID ...")
            ) from exc
        self._h.instantiated = True

    # ------------------------------------------------------------ logging
    def _record(self, status: int, message: bytes) -> None:
        label = STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else str(status)
        self.log.append((label, message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)))
        del self.log[:-20]

    def _fmi2_callbacks(self) -> Any:
        """FMPy's callback struct with a logger that keeps the messages (FMPy's proxy formats them)."""
        log = weakref.WeakMethod(self._record)

        def logger(env: Any, name: Any, status: int, category: Any, message: bytes) -> None:
            record = log()
            if record is not None:
                record(status, message)

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmi2_calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmi2_free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(callbacks))
        except Exception:  # noqa: BLE001 - without the proxy, messages arrive unformatted
            pass
        self._h.keep = callbacks  # the FMU holds pointers into it until freeInstance
        return callbacks

    def _fmi3_logger(self) -> Callable[..., None]:
        log = weakref.WeakMethod(self._record)

        def logger(env: Any, status: int, category: Any, message: bytes) -> None:
            record = log()
            if record is not None:
                record(status, message)

        return logger

    def last_messages(self) -> Optional[str]:
        """The FMU's last log messages of status warning or worse, for error messages."""
        bad = [f"[{label}] {text}" for label, text in self.log if label not in ("OK",)]
        return " | ".join(bad[-3:]) if bad else None

    # ------------------------------------------------------------ calls
    @property
    def fmu(self) -> Any:
        return self._h.fmu

    @property
    def released(self) -> bool:
        return self._h.released

    def call(self, method: Callable[..., Any], *args: Any, time: Optional[float] = None, step: Optional[str] = None) -> Any:
        """Call an FMPy method; an FMI error status becomes an :class:`FmuRunError`."""
        if self._h.released:
            raise FmuError("the FMU instance was already released", block=self.block, fmu=self.archive.label, time=time)
        try:
            return method(*args)
        except FMICallException as exc:
            fatal = exc.status >= 4
            self._h.release(terminate=False, free=not fatal)
            raise FmuRunError(
                f"the FMU returned {status_name(self.major, exc.status).split(' ')[0]} from {exc.function}",
                block=self.block, fmu=self.archive.label, function=exc.function,
                status=status_name(self.major, exc.status), time=self.time if time is None else time,
                step=step, log=self.last_messages(),
                hint="the instance was freed" if not fatal else "fatal: the instance was abandoned without further calls",
            ) from exc

    def fail_non_finite(self, function: str, values: np.ndarray, what: str, time: float) -> None:
        """Release the instance and raise if ``values`` has NaN or infinity."""
        if np.all(np.isfinite(values)):
            return
        self._h.release()
        raise FmuRunError(
            f"the FMU returned a non-finite {what}", block=self.block, fmu=self.archive.label, function=function,
            status=f"fmi{self.major}OK with NaN/inf values", time=time, found=values,
        )

    def release(self) -> None:
        """``terminate`` and ``freeInstance`` (idempotent)."""
        self._h.release()

    # ------------------------------------------------------------ values
    def set_group(self, group: VariableGroup, values: Sequence[Any]) -> None:
        """Set the values of a variable group (any type)."""
        fmu, vrs = self.fmu, group.value_references
        values = list(np.asarray(values).reshape(-1)) if group.type_name != "String" else list(values)
        if self.major == 2:
            name = _FMI2_SETTERS[group.type_name]
            conv = {"setReal": float, "setInteger": int, "setBoolean": bool, "setString": str}[name]
            self.call(getattr(fmu, name), vrs, [conv(v) for v in values])
        else:
            name = "set" + ("Int64" if group.type_name == "Enumeration" else group.type_name)
            conv = float if group.type_name.startswith("Float") else (bool if group.type_name == "Boolean" else (str if group.type_name == "String" else int))
            self.call(getattr(fmu, name), vrs, [conv(v) for v in values])

    def set_real(self, vrs: list[int], values: np.ndarray) -> None:
        if self.major == 2:
            self.call(self.fmu.setReal, vrs, values.tolist())
        else:
            self.call(self.fmu.setFloat64, vrs, values.tolist())

    def get_real(self, vrs: list[int], n_values: int) -> np.ndarray:
        if self.major == 2:
            return np.asarray(self.call(self.fmu.getReal, vrs), dtype=float)
        return np.asarray(self.call(self.fmu.getFloat64, vrs, n_values), dtype=float)

    # ------------------------------------------------------------ life cycle
    def initialize(self, start_time: float, settings: Sequence[tuple[VariableGroup, Any]]) -> None:
        """Set start values, parameters and inputs, then run the initialisation.

        Model Exchange FMUs then run the event iteration and enter continuous-time
        mode; a time event announced at initialisation raises (not supported).
        """
        fmu = self.fmu
        self.time = float(start_time)
        if self.major == 2:
            self.call(fmu.setupExperiment, None, start_time)
        for group, values in settings:
            self.set_group(group, values)
        if self.major == 2:
            self.call(fmu.enterInitializationMode)
        else:
            self.call(fmu.enterInitializationMode, None, start_time)
        self.call(fmu.exitInitializationMode)
        self._h.initialized = True
        if self.kind == "me":
            self.event_iteration()
            self.call(fmu.enterContinuousTimeMode)

    def event_iteration(self) -> None:
        """Run ``newDiscreteStates`` / ``updateDiscreteStates`` to a fixed point."""
        fmu = self.fmu
        update = fmu.newDiscreteStates if self.major == 2 else fmu.updateDiscreteStates
        for _ in range(1000):
            need, terminate, _, _, next_defined, next_time = self.call(update)
            if terminate:
                self.release()
                raise FmuRunError(
                    "the FMU asked to terminate the simulation", block=self.block, fmu=self.archive.label,
                    function=update.__name__, status="terminateSimulation = true", time=self.time,
                )
            if next_defined:
                self.release()
                raise FmuError(
                    "the Model Exchange FMU announces a time event, which blockrc cannot schedule yet",
                    block=self.block, fmu=self.archive.label, function=f"fmi{self.major}{'NewDiscreteStates' if self.major == 2 else 'UpdateDiscreteStates'}",
                    found=f"next event time {next_time!r} s",
                    hint="use the FMU's Co-Simulation interface, or see docs/fmi-import.md (needed scheduler hook)",
                )
            if not need:
                return
        raise FmuRunError("the FMU's event iteration does not converge", block=self.block, fmu=self.archive.label, time=self.time)

    def do_step(self, t: float, h: float) -> None:
        """``doStep(t, h)``; the instance's time becomes ``t + h``."""
        self.time = t
        if self.major == 2:
            self.call(self.fmu.doStep, t, h, True, time=t, step=f"doStep from {t!r} s to {t + h!r} s")
        else:
            _, terminate, _, _ = self.call(self.fmu.doStep, t, h, True, time=t, step=f"doStep from {t!r} s to {t + h!r} s")
            if terminate:
                self.release()
                raise FmuRunError(
                    "the FMU asked to terminate the simulation", block=self.block, fmu=self.archive.label,
                    function="fmi3DoStep", status="terminateSimulation = true", time=t,
                )
        self.time = t + h

    # Model Exchange
    def set_time(self, t: float) -> None:
        self.time = t
        self.call(self.fmu.setTime, t)

    def set_states(self, x: np.ndarray) -> None:
        x = np.ascontiguousarray(x, dtype=float)
        self.call(self.fmu.setContinuousStates, x.ctypes.data_as(_DOUBLE_P), x.size)

    def get_states(self, n: int) -> np.ndarray:
        x = np.empty(n)
        self.call(self.fmu.getContinuousStates, x.ctypes.data_as(_DOUBLE_P), n)
        return x

    def get_derivatives(self, n: int) -> np.ndarray:
        dx = np.empty(n)
        method = self.fmu.getDerivatives if self.major == 2 else self.fmu.getContinuousStateDerivatives
        self.call(method, dx.ctypes.data_as(_DOUBLE_P), n)
        return dx

    @property
    def derivatives_function(self) -> str:
        return "fmi2GetDerivatives" if self.major == 2 else "fmi3GetContinuousStateDerivatives"

    @property
    def get_real_function(self) -> str:
        return "fmi2GetReal" if self.major == 2 else "fmi3GetFloat64"


__all__ = ["FmuInstance", "live_instances"]
