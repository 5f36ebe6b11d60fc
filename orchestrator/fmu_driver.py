"""FMI 2.0 co-simulation driver on FMPy's low-level API (``fmpy.fmi2.FMU2Slave``).

Per-call cost dominates a co-simulation step (fmi.md: setReal(10) + doStep + getReal(10) costs
~65 µs through FMPy's convenience wrappers, ~46 µs with raw ctypes and preallocated buffers), so:
value references are resolved once into a :class:`RealGroup` holding preallocated ctypes arrays
with numpy views on them, and one ``fmi2GetReal`` / ``fmi2SetReal`` call moves a whole group.
FMU state get/set (rollback) is exposed for event localisation.
"""
from __future__ import annotations

import atexit
import collections
import ctypes
import shutil
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, calloc, free, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2FMUstate, fmi2Real, fmi2ValueReference)

from vbi_common import InputError

_FMI2_OK, _FMI2_WARNING, _FMI2_DISCARD, _FMI2_ERROR, _FMI2_FATAL = 0, 1, 2, 3, 4
_STATUS_NAMES = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}


_EXTRACTED_DIRS = []


@atexit.register
def _remove_extracted_dirs():
    # Kept until the interpreter exits: pythonfmu FMUs import their bundled packages into the one
    # sys.modules of the process, and those modules may still read files from their resources.
    for path in _EXTRACTED_DIRS:
        shutil.rmtree(path, ignore_errors=True)


class FmuError(RuntimeError):
    """An FMU call returned Discard, Error or Fatal (or the FMU could not be loaded)."""

    def __init__(self, fmu_name, function, status, time=None, detail=""):
        self.fmu_name, self.function, self.status, self.time = fmu_name, function, status, time
        at = f" at t = {time:.6g} s" if time is not None else ""
        super().__init__(f"{fmu_name}: {function} returned {_STATUS_NAMES.get(status, status)}{at}"
                         + (f" ({detail})" if detail else ""))


REBUILD = "rebuild it with: python -m orchestrator build-fmus"


def check_fmu_file(path):
    """The model description of the co-simulation FMU ``path``; InputError naming the file if it is
    missing, not a zip, has no or a malformed ``modelDescription.xml``, or is no co-simulation FMU."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"FMU not found: {path}")
    try:
        description = read_model_description(str(path))
    except Exception as exc:    # not a zip, no or malformed modelDescription.xml, ...
        raise InputError(f"{path} is not a readable FMU ({type(exc).__name__}: {exc}); {REBUILD}") from None
    if description.coSimulation is None:
        raise InputError(f"{path} is not a co-simulation FMU")
    return description


class RealGroup:
    """Real variables of one FMU moved together: value references and a reusable value buffer.

    ``values`` is a numpy view on the ctypes buffer: after :meth:`FmuInstance.get_real` it holds the
    outputs (copy it if you keep it past the next call); fill it before :meth:`FmuInstance.set_real`.
    """

    def __init__(self, names, value_references):
        self.names = list(names)
        self.size = len(self.names)
        self._vr = (fmi2ValueReference * self.size)(*value_references)
        self._buffer = (fmi2Real * self.size)()
        self.values = np.ctypeslib.as_array(self._buffer) if self.size else np.zeros(0)


class FmuInstance:
    """One instantiated, initialised co-simulation FMU.

    ``start_values``: {variable name: value} set before initialisation (parameters and inputs);
    an unknown name raises InputError naming the FMU and listing near names.

    The FMU's log messages are collected (the last :data:`LOG_KEPT`, in :attr:`log_messages`;
    printed too with ``logging=True``): an FMU that rejects a parameter at initialisation (the
    project's facades log ``invalid parameter: ...``) raises InputError with that message, and the
    FmuError of a failed call carries the FMU's last error message.
    """

    LOG_KEPT = 20

    def __init__(self, fmu_path, instance_name=None, start_values=None, start_time=0.0, logging=False):
        self.path = Path(fmu_path)
        if not self.path.is_file():
            raise InputError(f"FMU not found: {self.path}")
        self.name = instance_name or self.path.stem
        rebuild = REBUILD
        self.model_description = check_fmu_file(self.path)
        self.variables = {v.name: v for v in self.model_description.modelVariables}
        cs = self.model_description.coSimulation
        self.can_get_set_state = bool(cs.canGetAndSetFMUstate)
        try:
            self._unzip_dir = extract(str(self.path))
        except Exception as exc:
            raise InputError(f"{self.path}: cannot unpack the FMU ({type(exc).__name__}: {exc}); {rebuild}") from None
        _EXTRACTED_DIRS.append(self._unzip_dir)
        try:
            self._fmu = FMU2Slave(guid=self.model_description.guid, unzipDirectory=self._unzip_dir,
                                  modelIdentifier=cs.modelIdentifier, instanceName=self.name)
        except Exception as exc:    # binary missing for this platform, or not loadable
            raise InputError(f"{self.path}: cannot load the FMU's binary ({type(exc).__name__}: {exc}); "
                             f"{rebuild}") from None
        self.log_messages = collections.deque(maxlen=self.LOG_KEPT)   # (status, category, message)
        self._callbacks = self._make_callbacks(print_log=logging)
        # loggingOn so that the FMU sends its messages (pythonfmu drops them otherwise); they are
        # only collected unless ``logging``
        try:
            self._fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        except Exception as exc:    # fmi2Instantiate returned NULL
            raise FmuError(self.name, "fmi2Instantiate", _FMI2_ERROR, detail=self.last_error() or str(exc)) from None
        self._component = self._fmu.component
        self._get_real = self._fmu._functions["fmi2GetReal"]
        self._set_real = self._fmu._functions["fmi2SetReal"]
        self._do_step = self._fmu._functions["fmi2DoStep"]
        # raw ctypes functions for the rollback calls of every coupling step (FMPy's wrappers add a
        # Python call and logging checks per call)
        self._get_state = self._fmu._functions["fmi2GetFMUstate"]
        self._set_state = self._fmu._functions["fmi2SetFMUstate"]
        self._free_state = self._fmu._functions["fmi2FreeFMUstate"]
        self.time = float(start_time)
        self._states = []
        self._closed = False
        self._fatal = False
        try:
            self._fmu.setupExperiment(startTime=self.time)
            if start_values:
                self.set_start_values(start_values)
            self._fmu.enterInitializationMode()
            self._fmu.exitInitializationMode()
        except InputError:
            self.close()
            raise
        except Exception as exc:
            self.close()
            reason = self.last_error()
            if reason.startswith("invalid parameter: "):
                raise InputError(f"{self.name} FMU: {reason}") from None
            raise FmuError(self.name, "initialisation", _FMI2_ERROR, detail=reason or str(exc)) from exc

    def _make_callbacks(self, print_log):
        messages = self.log_messages

        def logger(component, instance_name, status, category, message):
            text = message.decode("utf-8", errors="replace") if message else ""
            messages.append((int(status), category.decode("utf-8", errors="replace") if category else "", text))
            if print_log:
                print(f"[{_STATUS_NAMES.get(status, status)}] {self.name}: {text}")

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        return callbacks

    def last_error(self) -> str:
        """The FMU's first Error/Fatal/Discard message since the last Warning-or-better one, or "":
        the cause, before pythonfmu's own follow-up ("Fatal py exception encountered ...")."""
        found = ""
        for status, _, text in reversed(self.log_messages):
            if status < _FMI2_DISCARD:
                break
            if text and not text.startswith("Fatal py exception encountered"):
                found = text
        return found

    # -- variables -------------------------------------------------------------------------------
    def has(self, name) -> bool:
        return name in self.variables

    def _variable(self, name):
        try:
            return self.variables[name]
        except KeyError:
            stem = name.split("[", 1)[0]
            near = sorted({v.split("[", 1)[0] for v in self.variables if stem[:4] in v})[:8]
            raise InputError(f"{self.name}: no variable named {name!r}"
                             + (f" (similar: {', '.join(near)})" if near else "")) from None

    def real_group(self, names) -> RealGroup:
        names = list(names)
        vrs = []
        for n in names:
            v = self._variable(n)
            if v.type != "Real":
                raise InputError(f"{self.name}: variable {n!r} is {v.type}, not Real")
            vrs.append(v.valueReference)
        return RealGroup(names, vrs)

    def array_names(self, base, count=None) -> list:
        """``base[1]``, ``base[2]``, ... (all that exist, or exactly ``count``)."""
        if count is None:
            count = 0
            while f"{base}[{count + 1}]" in self.variables:
                count += 1
        return [f"{base}[{i}]" for i in range(1, count + 1)]

    def set_start_values(self, values: dict):
        for name, value in values.items():
            v = self._variable(name)
            if v.causality not in ("parameter", "input"):
                raise InputError(f"{self.name}: {name!r} is an {v.causality}, not a parameter or input")
            if v.type == "Real":
                self._fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                self._fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self._fmu.setBoolean([v.valueReference], [bool(value)])
            elif v.type == "String":
                self._fmu.setString([v.valueReference], [str(value)])

    def get_real(self, group: RealGroup) -> np.ndarray:
        status = self._get_real(self._component, group._vr, group.size, group._buffer)
        if status > _FMI2_WARNING:
            self._fatal |= status >= _FMI2_FATAL
            raise FmuError(self.name, "fmi2GetReal", status, self.time)
        return group.values

    def set_real(self, group: RealGroup, values=None) -> None:
        if values is not None:
            group.values[:] = values
        status = self._set_real(self._component, group._vr, group.size, group._buffer)
        if status > _FMI2_WARNING:
            self._fatal |= status >= _FMI2_FATAL
            raise FmuError(self.name, "fmi2SetReal", status, self.time)

    def get_value(self, name) -> float:
        """One variable by name (slow path, for setup and tests)."""
        v = self._variable(name)
        if v.type == "Real":
            return self._fmu.getReal([v.valueReference])[0]
        if v.type == "Boolean":
            return self._fmu.getBoolean([v.valueReference])[0]
        return self._fmu.getInteger([v.valueReference])[0]

    # -- stepping and rollback -------------------------------------------------------------------
    def do_step(self, step_size: float) -> None:
        """Advance from :attr:`time` by ``step_size`` (s). Discard/Error/Fatal raise FmuError."""
        status = self._do_step(self._component, self.time, step_size, 0)
        if status > _FMI2_WARNING:
            self._fatal |= status >= _FMI2_FATAL
            raise FmuError(self.name, "fmi2DoStep", status, self.time, detail=self.last_error())
        self.time += step_size

    def get_state(self):
        """Snapshot (FMU state and the driver's time); release with :meth:`free_state`."""
        if not self.can_get_set_state:
            raise InputError(f"{self.name}: the FMU cannot get and set its state (canGetAndSetFMUstate)")
        state = fmi2FMUstate()
        status = self._get_state(self._component, ctypes.byref(state))
        if status > _FMI2_WARNING:
            self._fatal |= status >= _FMI2_FATAL
            raise FmuError(self.name, "fmi2GetFMUstate", status, self.time)
        return (state, self.time)

    def set_state(self, snapshot) -> None:
        state, t = snapshot
        status = self._set_state(self._component, state)
        if status > _FMI2_WARNING:
            self._fatal |= status >= _FMI2_FATAL
            raise FmuError(self.name, "fmi2SetFMUstate", status, self.time)
        self.time = t

    def free_state(self, snapshot) -> None:
        state, _ = snapshot
        self._free_state(self._component, ctypes.byref(state))

    # -- end ------------------------------------------------------------------------------------
    def close(self) -> None:
        """Terminate and free the instance. The shared library stays loaded: FMPy's freeInstance
        also unloads it (dlclose), which crashes the interpreter later while Python objects created
        by a pythonfmu FMU are still alive. After a Fatal status no FMI call is allowed at all."""
        if self._closed:
            return
        self._closed = True
        if self._fatal:
            return
        try:
            self._fmu.terminate()
        except Exception:
            pass
        try:
            self._fmu.fmi2FreeInstance(self._component)
        except Exception:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
