"""One FMU instance on top of FMPy, with every failure turned into an FmuError.

:class:`FmuInstance` wraps FMPy's ``FMU2Model``, ``FMU2Slave``, ``FMU3Model`` and
``FMU3Slave`` behind one small interface (set/get values, initialise, step,
derivatives). Every FMI call goes through :meth:`FmuInstance.call`: FMPy raises
``FMICallException`` for a status worse than warning, which becomes a
:class:`~blockrc.fmi.importing.errors.FmuRunError` naming the FMU, the FMI
function, the status and the simulation time -- after the instance is released
as the standard allows (after error or discard: ``freeInstance``; after fatal:
no further call, the instance is abandoned). A normal release calls
``terminate`` then ``freeInstance``.

Values that are set or read at every step go through a :class:`Channel`: the
value references, one ``ctypes`` buffer and a numpy view on it are prepared
once, and FMPy's low-level functions (``fmi2SetReal(component, vr, nvr,
value)``, ...) are called with them, so a step builds no new arrays. The
conversion between blockrc's floats and the FMU's types happens there
(:func:`~blockrc.fmi.importing.variables.to_fmu`).
"""

from __future__ import annotations

import ctypes
import itertools
import threading
import weakref
from typing import Any, Callable, Optional, Sequence

import numpy as np
from fmpy import fmi2 as _fmi2_types
from fmpy import fmi3 as _fmi3_types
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
from .variables import VariableGroup, integer_range, to_fmu

_CLASSES = {(2, "me"): FMU2Model, (2, "cs"): FMU2Slave, (3, "me"): FMU3Model, (3, "cs"): FMU3Slave}
_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
#: Returned by :meth:`FmuInstance.call` for fmiDiscard when the caller accepts it.
DISCARD = object()
_FMI2_DISCARD = 2

#: Instances created and not yet released (for diagnostics and tests).
_LIVE: set[int] = set()
_NUMBERS = itertools.count(1)
#: Open instances per (FMU file, interface), for ``canBeInstantiatedOnlyOncePerProcess``.
_OPEN_BY_FILE: dict[tuple[str, str], int] = {}


#: FMPy objects whose instance was freed, with their library still loaded, per
#: (extracted folder, interface, model identifier): loading a library and its
#: functions costs FMPy a few milliseconds, and each run makes its own instances.
_IDLE: dict[tuple[str, str, str], list[Any]] = {}
_IDLE_LOCK = threading.Lock()
#: The most idle FMPy objects kept per FMU and interface.
MAX_IDLE_LIBRARIES = 4


def _loaded_fmu(major: int, kind: str, key: tuple[str, str, str], **arguments: Any) -> Any:
    """An FMPy object for a new instance: an idle one of this FMU (its library loaded), or a new one."""
    with _IDLE_LOCK:
        idle = _IDLE.get(key)
        fmu = idle.pop() if idle else None
    if fmu is not None:
        fmu.instanceName = arguments["instanceName"]
        return fmu
    return _CLASSES[(major, kind)](**arguments)


_WATCHED: set[tuple[str, str, str]] = set()


def _watch_archive(archive: Any, key: tuple[str, str, str]) -> None:
    """Unload the idle libraries of ``key`` when ``archive`` (which owns the extracted folder) goes."""
    with _IDLE_LOCK:
        if key in _WATCHED:
            return
        _WATCHED.add(key)
    weakref.finalize(archive, _drop_idle, key)


def _drop_idle(key: tuple[str, str, str]) -> None:
    with _IDLE_LOCK:
        idle = _IDLE.pop(key, [])
        _WATCHED.discard(key)
    for fmu in idle:
        try:
            fmu.freeLibrary()
        except Exception:  # noqa: BLE001 - unloading must not raise
            pass


def _free_keeping_library(fmu: Any, major: int, key: tuple[str, str, str]) -> None:
    """``freeInstance`` with the library left loaded for the next instance (up to
    :data:`MAX_IDLE_LIBRARIES` per FMU; beyond that it is unloaded, as FMPy does)."""
    (fmu.fmi2FreeInstance if major == 2 else fmu.fmi3FreeInstance)(fmu.component)
    fmu.component = None
    with _IDLE_LOCK:
        idle = _IDLE.setdefault(key, [])
        if len(idle) < MAX_IDLE_LIBRARIES:
            idle.append(fmu)
            return
    fmu.freeLibrary()


#: Instance number -> WeakMethod recording its log messages (FMI 2).
_FMI2_LOG_TARGETS: dict[int, Any] = {}


def _fmi2_dispatch(env: Any, name: Any, status: int, category: Any, message: bytes) -> None:
    target = _FMI2_LOG_TARGETS.get(env) if env else None
    record = target() if target is not None else None
    if record is None:
        _fmi2_types.printLogMessage(env, name, status, category, message)
    else:
        record(status, message)


#: The one FMI 2 logger of blockrc's instances; never freed (FMPy's proxy may call it at any time).
_FMI2_LOGGER = fmi2CallbackLoggerTYPE(_fmi2_dispatch)
_CLAIM: list[Any] = []


def claim_fmi2_log_proxy() -> None:
    """Make :data:`_FMI2_LOGGER` the target of FMPy's FMI 2 logger proxy.

    FMPy's proxy forwards every formatted FMI 2 message to the logger last
    registered with it. ``fmpy.simulate_fmu(..., logger=f)`` registers a logger
    that is freed when the call returns, and the next FMU message through the
    proxy then jumps into freed memory. Claiming the proxy for blockrc's
    process-long dispatcher (which passes other FMUs' messages to FMPy's
    ``printLogMessage``) closes that hole; blockrc claims it at every FMI 2
    instantiation.
    """
    try:
        from fmpy.logging import addLoggerProxy
    except Exception:  # noqa: BLE001 - no proxy library: nothing to claim
        return
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _FMI2_LOGGER
    addLoggerProxy(ctypes.byref(callbacks))
    _CLAIM[:] = [callbacks]


def live_instances() -> int:
    """How many FMU instances exist that were not yet released."""
    return len(_LIVE)


def idle_libraries() -> int:
    """How many FMU libraries are kept loaded with no instance, ready for the next
    one (at most :data:`MAX_IDLE_LIBRARIES` per FMU and interface; unloaded when
    the FMU's archive is freed)."""
    with _IDLE_LOCK:
        return sum(len(v) for v in _IDLE.values())


class _Handle:
    """The FMPy object and what may still be called on it (kept out of FmuInstance
    so that a weakref finalizer can release it without keeping the wrapper alive)."""

    def __init__(self, fmu: Any, number: int, key: tuple[str, str], major: int, library: tuple[str, str, str]) -> None:
        self.fmu = fmu
        self.number = number
        self.key = key
        self.major = major
        self.library = library  # where the FMPy object goes when its instance is freed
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
        _FMI2_LOG_TARGETS.pop(self.number, None)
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
                _free_keeping_library(self.fmu, self.major, self.library)
            except Exception:  # noqa: BLE001
                pass


def _step_text(t: float, h: float) -> str:
    return f"doStep from {t!r} s to {t + h!r} s"


def api_type(type_name: str, fmi_major: int) -> str:
    """The type in the name of the FMI function that sets/gets ``type_name``
    (``Enumeration``: FMI 2 ``Integer``, FMI 3 ``Int64``)."""
    if type_name == "Enumeration":
        return "Integer" if fmi_major == 2 else "Int64"
    return type_name


class Channel:
    """Set or read the values of variable groups of one FMI type, with buffers prepared once.

    Parameters
    ----------
    inst : FmuInstance
        The instance whose FMPy object is called.
    groups : sequence of VariableGroup
        Numeric groups, all of one FMI type; their values are concatenated in order.

    Notes
    -----
    Holds no reference to ``inst`` (it is passed to :meth:`set` and :meth:`get`),
    so an instance's cache may keep its channels.
    """

    __slots__ = ("type_name", "kind", "width", "names", "_major", "_view", "_args", "_setter", "_getter", "_keep")

    def __init__(self, inst: "FmuInstance", groups: Sequence[VariableGroup]) -> None:
        self.type_name = groups[0].type_name
        self.kind = groups[0].kind
        self._major = major = inst.major
        vrs = [vr for g in groups for vr in g.value_references]
        self.width = sum(g.width for g in groups)
        self.names = [n if g.width == len(g.variables) else f"{n}[{i}]" for g in groups for n in g.variable_names
                      for i in range(1, (g.width // len(g.variables)) + 1)]
        api = api_type(self.type_name, major)
        types = _fmi2_types if major == 2 else _fmi3_types
        ctype = getattr(types, f"fmi{major}{'Real' if api == 'Real' else api}")
        vr_array = (ctypes.c_uint32 * len(vrs))(*vrs)
        buffer = (ctype * self.width)()
        self._view = np.ctypeslib.as_array(buffer)
        self._keep = (vr_array, buffer)
        fmu = inst.fmu
        self._args = (fmu.component, vr_array, len(vrs), buffer) + ((self.width,) if major == 3 else ())
        self._setter = getattr(fmu, f"fmi{major}Set{api}")
        self._getter = getattr(fmu, f"fmi{major}Get{api}")

    def set(self, inst: "FmuInstance", values: np.ndarray, port: Optional[str] = None) -> None:
        """Set float ``values`` (converted to the FMU's type; see ``docs/fmi-import.md``)."""
        if self.kind == "real":
            self._view[:] = values
        else:
            converted, bad = to_fmu(self.type_name, np.asarray(values, dtype=float), self._major)
            if bad is not None:
                low, high = integer_range(self.type_name, self._major) if self.kind != "boolean" else (0, 1)
                raise FmuRunError(
                    f"a value cannot be set into the FMU's {self.type_name} variable", block=inst.block,
                    fmu=inst.archive.label, port=port, variable=self.names[bad], time=inst.time,
                    expected=f"a number in [{low}, {high}] (rounded to the nearest integer)",
                    found=float(np.asarray(values, dtype=float).reshape(-1)[bad]),
                )
            self._view[:] = converted
        inst.call(self._setter, *self._args)

    def get(self, inst: "FmuInstance") -> np.ndarray:
        """The current values, as floats (booleans 0.0 / 1.0)."""
        inst.call(self._getter, *self._args)
        return self._view.astype(float)

    def read_into(self, inst: "FmuInstance", out: np.ndarray, where: Any) -> None:
        """Read the current values into ``out[where]`` (converted to float)."""
        inst.call(self._getter, *self._args)
        out[where] = self._view


class OutputReader:
    """Read several numeric groups (possibly of different types) into one float vector."""

    __slots__ = ("width", "_parts", "_same")

    def __init__(self, inst: "FmuInstance", groups: Sequence[VariableGroup]) -> None:
        by_type: dict[str, list[tuple[int, VariableGroup]]] = {}
        offsets, k = [], 0
        for g in groups:
            offsets.append(k)
            k += g.width
        self.width = k
        for off, g in zip(offsets, groups):
            by_type.setdefault(g.type_name, []).append((off, g))
        self._parts = []
        for items in by_type.values():
            index = np.concatenate([np.arange(off, off + g.width) for off, g in items]) if items else np.zeros(0, int)
            self._parts.append((Channel(inst, [g for _, g in items]), index))
        # one channel holding every output in order: no scatter needed
        self._same = len(self._parts) == 1 and np.array_equal(self._parts[0][1], np.arange(k))

    def get(self, inst: "FmuInstance", lead: int = 0) -> np.ndarray:
        """The values as one float vector, after ``lead`` unset leading slots."""
        out = np.empty(lead + self.width)
        if self._same:
            self._parts[0][0].read_into(inst, out, slice(lead, None))
            return out
        for channel, index in self._parts:
            channel.read_into(inst, out, index + lead)
        return out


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
        library = (str(unzip), kind, archive.model_identifier(kind))
        _watch_archive(archive, library)
        try:
            fmu = _loaded_fmu(
                self.major, kind, library,
                guid=md.guid if self.major == 2 else md.instantiationToken,
                unzipDirectory=unzip,
                modelIdentifier=archive.model_identifier(kind),
                instanceName=f"{block}_{number}",
            )
        except Exception as exc:  # noqa: BLE001 - FMPy raises plain exceptions when loading
            raise FmuError(
                "the FMU's binary could not be loaded", block=block, fmu=archive.label, found=str(exc)[:300],
            ) from exc
        self._h = _Handle(fmu, number, key, self.major, library)
        weakref.finalize(self, self._h.release)
        _LIVE.add(number)
        self.time = float("nan")
        #: Model Exchange: the next time event the FMU announced (inf: none).
        self.next_event_time = float("inf")
        self._step: Optional[tuple[Any, ...]] = None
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
        """FMPy's callback struct with the module's logger, which keeps this instance's messages.

        FMPy's logger proxy (which formats the variadic message) forwards to one
        process-wide target, the logger last registered with it; that target is
        :data:`_FMI2_LOGGER`, which lives as long as the process and finds the
        instance by ``componentEnvironment`` (messages of other FMUs go to FMPy's
        own ``printLogMessage``, as without blockrc).
        """
        _FMI2_LOG_TARGETS[self._h.number] = weakref.WeakMethod(self._record)
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = _FMI2_LOGGER
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmi2_calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmi2_free)
        callbacks.componentEnvironment = ctypes.c_void_p(self._h.number)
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

    def call(self, method: Callable[..., Any], *args: Any, time: Optional[float] = None,
             step: Optional[tuple[float, float]] = None, discard_ok: bool = False) -> Any:
        """Call an FMPy method; an FMI error status becomes an :class:`FmuRunError`.

        ``step`` is the ``(t, h)`` of a ``doStep``, for the message. With
        ``discard_ok``, fmiDiscard returns :data:`DISCARD` instead (the caller
        decides, e.g. whether the FMU asked to terminate).
        """
        if self._h.released:
            raise FmuError("the FMU instance was already released", block=self.block, fmu=self.archive.label, time=time)
        try:
            return method(*args)
        except FMICallException as exc:
            if discard_ok and exc.status == _FMI2_DISCARD:
                return DISCARD
            fatal = exc.status >= 4
            self._h.release(terminate=False, free=not fatal)
            raise FmuRunError(
                f"the FMU returned {status_name(self.major, exc.status).split(' ')[0]} from {exc.function}",
                block=self.block, fmu=self.archive.label, function=exc.function,
                status=status_name(self.major, exc.status), time=self.time if time is None else time,
                step=_step_text(*step) if step else None, log=self.last_messages(),
                hint="the instance was freed" if not fatal else "fatal: the instance was abandoned without further calls",
            ) from exc

    def fail_non_finite(self, function: str, values: np.ndarray, what: str, time: float) -> None:
        """Release the instance and raise if ``values`` has NaN or infinity."""
        total = sum(values.ravel().tolist()) if values.size <= 32 else float(values.sum())  # (Python's sum: quicker for a few)
        if total - total == 0.0 or np.isfinite(values).all():  # a finite sum: every value is finite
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
    def set_group(self, group: VariableGroup, values: Any) -> None:
        """Set the values of a variable group of any settable type (initialisation).

        Numeric groups take floats (converted as in :class:`Channel`); ``String``
        groups a list of ``str``; ``Binary`` groups a list of ``bytes``.
        """
        if group.is_numeric:
            Channel(self, [group]).set(self, np.asarray(values, dtype=float).reshape(-1), group.name)
        elif group.kind == "string":
            self.call(self.fmu.setString, group.value_references, [str(v) for v in values])
        elif group.kind == "binary" and self.major == 3:
            self.call(self.fmu.setBinary, group.value_references, [bytes(v) for v in values])
        else:
            raise FmuError(
                f"blockrc cannot set a {group.type_name} variable", block=self.block, fmu=self.archive.label,
                variable=group.variable_names, expected="a Real, Integer, Boolean, Enumeration, String or Binary variable",
            )

    def set_real_input_derivatives(self, groups: Sequence[VariableGroup], values: np.ndarray) -> None:
        """``fmi2SetRealInputDerivatives``: first derivatives of the real input ``groups``, buffers prepared once."""
        prepared = self.cache.get(("input derivatives", tuple(g.name for g in groups)))
        if prepared is None:
            vrs = [vr for g in groups for vr in g.value_references]
            arrays = ((ctypes.c_uint32 * len(vrs))(*vrs), (ctypes.c_int * len(vrs))(*([1] * len(vrs))),
                      (ctypes.c_double * len(vrs))())
            prepared = self.cache[("input derivatives", tuple(g.name for g in groups))] = (
                arrays, np.ctypeslib.as_array(arrays[2]))
        (vr_array, order, buffer), view = prepared
        view[:] = values
        self.call(self.fmu.fmi2SetRealInputDerivatives, self.fmu.component, vr_array, len(view), order, buffer)

    def channel(self, groups: Sequence[VariableGroup]) -> Channel:
        """A :class:`Channel` for ``groups`` (numeric, one FMI type)."""
        return Channel(self, groups)

    # ------------------------------------------------------------ life cycle
    def initialize(self, start_time: float, settings: Sequence[tuple[VariableGroup, Any]]) -> None:
        """Set start values, parameters and inputs, then run the initialisation.

        Model Exchange FMUs then run the event iteration (the next time event it
        announces is kept in ``next_event_time``) and enter continuous-time mode.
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
            next_time, terminate = self.event_iteration()
            if terminate:
                self.release()
                raise FmuRunError(
                    "the FMU asked to terminate the simulation during its initialisation", block=self.block,
                    fmu=self.archive.label, status="terminateSimulation = true", time=self.time,
                )
            self.next_event_time = next_time
            self.call(fmu.enterContinuousTimeMode)

    def event_iteration(self) -> tuple[float, bool]:
        """Run ``newDiscreteStates`` / ``updateDiscreteStates`` to a fixed point.

        Returns ``(next_time, terminate)``: the next time event the FMU announces
        (``inf`` for none) and whether it asks to end the simulation.
        """
        fmu = self.fmu
        update = fmu.newDiscreteStates if self.major == 2 else fmu.updateDiscreteStates
        for _ in range(1000):
            need, terminate, _, _, next_defined, next_time = self.call(update)
            if terminate:
                return float("inf"), True
            if not need:
                return (float(next_time) if next_defined else float("inf")), False
        raise FmuRunError("the FMU's event iteration does not converge", block=self.block, fmu=self.archive.label, time=self.time)

    def enter_event_mode(self) -> None:
        """Model Exchange: from continuous-time mode into event mode."""
        fmu = self.fmu
        if self.major == 2:
            self.call(fmu.enterEventMode)
        else:
            self.call(fmu.enterEventMode)

    def enter_continuous_time_mode(self) -> None:
        self.call(self.fmu.enterContinuousTimeMode)

    def get_event_indicators(self, n: int) -> np.ndarray:
        z = np.empty(n)
        self.call(self.fmu.getEventIndicators, z.ctypes.data_as(_DOUBLE_P), n)
        return z

    def do_step(self, t: float, h: float) -> Optional[float]:
        """``doStep(t, h)``; the instance's time becomes ``t + h``.

        Returns None, or the time the FMU reached when it asks to end the
        simulation (FMI 2: ``fmi2Discard`` with ``fmi2Terminated``, the time from
        ``fmi2LastSuccessfulTime``; FMI 3: ``terminateSimulation``, the time from
        ``lastSuccessfulTime``); the instance is then in a state where only
        reading values, ``terminate`` and ``freeInstance`` are allowed.
        """
        self.time = t
        step = self._step
        if step is None:
            step = self._step = self._prepare_step()
        if self.major == 2:
            status = self.call(step[0], step[1], t, h, 1, time=t, step=(t, h), discard_ok=True)
            if status is DISCARD:
                return self._discarded(t, h)
            self.time = t + h
            return None
        self.call(step[0], step[1], t, h, True, *step[2], time=t, step=(t, h))
        if step[3][1].value:  # terminateSimulation
            self.time = float(step[3][3].value)
            return self.time
        self.time = t + h
        return None

    def _prepare_step(self) -> tuple[Any, ...]:
        """FMPy's low-level doStep with its out-arguments allocated once."""
        fmu = self.fmu
        if self.major == 2:
            return (fmu.fmi2DoStep, fmu.component)
        outs = (_fmi3_types.fmi3Boolean(), _fmi3_types.fmi3Boolean(), _fmi3_types.fmi3Boolean(), _fmi3_types.fmi3Float64())
        return (fmu.fmi3DoStep, fmu.component, tuple(ctypes.pointer(o) for o in outs), outs)

    def _discarded(self, t: float, h: float) -> float:
        """FMI 2 doStep returned fmi2Discard: the time reached if the FMU asks to terminate, else raise."""
        from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

        def discard() -> FmuRunError:
            return FmuRunError(
                "the FMU returned fmi2Discard from fmi2DoStep", block=self.block, fmu=self.archive.label,
                function="fmi2DoStep", status=status_name(2, _FMI2_DISCARD), time=t,
                step=_step_text(t, h), log=self.last_messages(), hint="the instance was freed",
            )

        try:  # an FMU without fmi2GetBooleanStatus: the call fails, frees the instance, and it is a plain discard
            terminated = self.call(self.fmu.getBooleanStatus, fmi2Terminated, time=t)
        except FmuRunError as exc:
            raise discard() from exc
        if not terminated:
            self._h.release(terminate=False, free=True)
            raise discard()
        self.time = float(self.call(self.fmu.getRealStatus, fmi2LastSuccessfulTime, time=t))
        return self.time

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


__all__ = ["Channel", "FmuInstance", "OutputReader", "claim_fmi2_log_proxy", "live_instances"]
