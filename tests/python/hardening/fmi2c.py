"""The FMI 2.0 C functions of an FMU's shared library through ctypes, with nothing in between.

Unlike fmpy's wrappers this passes exactly what it is given (NULL arrays, NULL callbacks,
wrong lengths, odd strings) and returns the raw status, so tests and the fuzz driver can make
calls a polite master never makes. Messages are captured through fmpy's native logger proxy
(the FMI logger is variadic; ctypes cannot define a variadic callback, the proxy formats the
message with vsnprintf in C and calls ours with the finished text).
"""

from __future__ import annotations

import ctypes as C
import math
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from fmpy.logging import addLoggerProxy

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
STATUS_NAMES = ["fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"]
ME, CS = 0, 1

c_vr_p = C.POINTER(C.c_uint)
c_dbl_p = C.POINTER(C.c_double)
c_int_p = C.POINTER(C.c_int)
c_str_p = C.POINTER(C.c_char_p)

LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p)
ALLOC = C.CFUNCTYPE(C.c_void_p, C.c_size_t, C.c_size_t)
FREE = C.CFUNCTYPE(None, C.c_void_p)
STEP_FINISHED = C.CFUNCTYPE(None, C.c_void_p, C.c_int)


class CallbackFunctions(C.Structure):
    _fields_ = [
        ("logger", C.c_void_p),
        ("allocateMemory", C.c_void_p),
        ("freeMemory", C.c_void_p),
        ("stepFinished", C.c_void_p),
        ("componentEnvironment", C.c_void_p),
    ]


class EventInfo(C.Structure):
    _fields_ = [
        ("newDiscreteStatesNeeded", C.c_int),
        ("terminateSimulation", C.c_int),
        ("nominalsOfContinuousStatesChanged", C.c_int),
        ("valuesOfContinuousStatesChanged", C.c_int),
        ("nextEventTimeDefined", C.c_int),
        ("nextEventTime", C.c_double),
    ]


V, P = C.c_void_p, C.c_void_p  # component, generic pointer
SZ = C.c_size_t
SIGNATURES = {
    "fmi2GetTypesPlatform": (C.c_char_p, []),
    "fmi2GetVersion": (C.c_char_p, []),
    "fmi2SetDebugLogging": (C.c_int, [V, C.c_int, SZ, c_str_p]),
    "fmi2Instantiate": (C.c_void_p, [C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.POINTER(CallbackFunctions),
                                     C.c_int, C.c_int]),
    "fmi2FreeInstance": (None, [V]),
    "fmi2SetupExperiment": (C.c_int, [V, C.c_int, C.c_double, C.c_double, C.c_int, C.c_double]),
    "fmi2EnterInitializationMode": (C.c_int, [V]),
    "fmi2ExitInitializationMode": (C.c_int, [V]),
    "fmi2Terminate": (C.c_int, [V]),
    "fmi2Reset": (C.c_int, [V]),
    "fmi2GetReal": (C.c_int, [V, c_vr_p, SZ, c_dbl_p]),
    "fmi2GetInteger": (C.c_int, [V, c_vr_p, SZ, c_int_p]),
    "fmi2GetBoolean": (C.c_int, [V, c_vr_p, SZ, c_int_p]),
    "fmi2GetString": (C.c_int, [V, c_vr_p, SZ, c_str_p]),
    "fmi2SetReal": (C.c_int, [V, c_vr_p, SZ, c_dbl_p]),
    "fmi2SetInteger": (C.c_int, [V, c_vr_p, SZ, c_int_p]),
    "fmi2SetBoolean": (C.c_int, [V, c_vr_p, SZ, c_int_p]),
    "fmi2SetString": (C.c_int, [V, c_vr_p, SZ, c_str_p]),
    "fmi2GetFMUstate": (C.c_int, [V, C.POINTER(C.c_void_p)]),
    "fmi2SetFMUstate": (C.c_int, [V, C.c_void_p]),
    "fmi2FreeFMUstate": (C.c_int, [V, C.POINTER(C.c_void_p)]),
    "fmi2SerializedFMUstateSize": (C.c_int, [V, C.c_void_p, C.POINTER(SZ)]),
    "fmi2SerializeFMUstate": (C.c_int, [V, C.c_void_p, C.c_char_p, SZ]),
    "fmi2DeSerializeFMUstate": (C.c_int, [V, C.c_char_p, SZ, C.POINTER(C.c_void_p)]),
    "fmi2GetDirectionalDerivative": (C.c_int, [V, c_vr_p, SZ, c_vr_p, SZ, c_dbl_p, c_dbl_p]),
    "fmi2EnterEventMode": (C.c_int, [V]),
    "fmi2NewDiscreteStates": (C.c_int, [V, C.POINTER(EventInfo)]),
    "fmi2EnterContinuousTimeMode": (C.c_int, [V]),
    "fmi2CompletedIntegratorStep": (C.c_int, [V, C.c_int, c_int_p, c_int_p]),
    "fmi2SetTime": (C.c_int, [V, C.c_double]),
    "fmi2SetContinuousStates": (C.c_int, [V, c_dbl_p, SZ]),
    "fmi2GetDerivatives": (C.c_int, [V, c_dbl_p, SZ]),
    "fmi2GetEventIndicators": (C.c_int, [V, c_dbl_p, SZ]),
    "fmi2GetContinuousStates": (C.c_int, [V, c_dbl_p, SZ]),
    "fmi2GetNominalsOfContinuousStates": (C.c_int, [V, c_dbl_p, SZ]),
    "fmi2SetRealInputDerivatives": (C.c_int, [V, c_vr_p, SZ, c_int_p, c_dbl_p]),
    "fmi2GetRealOutputDerivatives": (C.c_int, [V, c_vr_p, SZ, c_int_p, c_dbl_p]),
    "fmi2DoStep": (C.c_int, [V, C.c_double, C.c_double, C.c_int]),
    "fmi2CancelStep": (C.c_int, [V]),
    "fmi2GetStatus": (C.c_int, [V, C.c_int, c_int_p]),
    "fmi2GetRealStatus": (C.c_int, [V, C.c_int, c_dbl_p]),
    "fmi2GetIntegerStatus": (C.c_int, [V, C.c_int, c_int_p]),
    "fmi2GetBooleanStatus": (C.c_int, [V, C.c_int, c_int_p]),
    "fmi2GetStringStatus": (C.c_int, [V, C.c_int, c_str_p]),
}


@dataclass
class Variable:
    name: str
    vr: int
    type: str  # Real, Integer, Enumeration, Boolean, String
    causality: str
    variability: str
    start: str | None
    min: float | None
    max: float | None


@dataclass
class ModelInfo:
    model_identifier: str
    guid: str
    cs: bool
    me: bool
    variables: list
    n_states: int
    n_event_indicators: int

    def by_name(self, name: str) -> Variable:
        return next(v for v in self.variables if v.name == name)

    def of(self, type_: str, causality: str | None = None) -> list:
        types = {"Integer": ("Integer", "Enumeration")}.get(type_, (type_,))
        return [v for v in self.variables if v.type in types and (causality is None or v.causality == causality)]


def read_model_info(xml: bytes) -> ModelInfo:
    root = ET.fromstring(xml)
    cs, me = root.find("CoSimulation"), root.find("ModelExchange")
    ident = (cs if cs is not None else me).get("modelIdentifier")
    variables = []
    for sv in root.find("ModelVariables"):
        kind = sv[0]
        f = lambda k: float(kind.get(k)) if kind.get(k) is not None else None  # noqa: E731
        variables.append(Variable(sv.get("name"), int(sv.get("valueReference")), kind.tag,
                                  sv.get("causality", "local"), sv.get("variability", "continuous"),
                                  kind.get("start"), f("min"), f("max")))
    structure = root.find("ModelStructure")
    derivatives = structure.find("Derivatives")
    n_states = 0 if derivatives is None else len(derivatives)
    return ModelInfo(ident, root.get("guid"), cs is not None, me is not None, variables, n_states,
                     int(root.get("numberOfEventIndicators", "0")))


@dataclass
class Message:
    instance: str
    status: int
    category: str
    text: str


class Recorder:
    """Callback functions whose logger records every message (fmpy's proxy formats it).

    fmpy's proxy keeps the Python logger in one process-wide slot, so one Recorder per
    process: keep it alive as long as any instance uses its callbacks."""

    def __init__(self):
        self.messages: list[Message] = []

        def log(env, name, status, category, text):
            self.messages.append(Message((name or b"").decode("utf-8", "replace"), status,
                                         (category or b"").decode("utf-8", "replace"),
                                         (text or b"").decode("utf-8", "replace")))

        self._log = LOGGER(log)
        self._calloc = ALLOC(C.CDLL(None).calloc)  # noqa: keep C's allocator alive (never used)
        self._free = FREE(C.CDLL(None).free)
        self.callbacks = CallbackFunctions()
        self.callbacks.logger = C.cast(self._log, C.c_void_p)
        self.callbacks.allocateMemory = C.cast(self._calloc, C.c_void_p)
        self.callbacks.freeMemory = C.cast(self._free, C.c_void_p)
        addLoggerProxy(C.byref(self.callbacks))
        # The same callbacks without a logger.
        self.no_logger = CallbackFunctions()
        self.no_logger.allocateMemory = self.callbacks.allocateMemory
        self.no_logger.freeMemory = self.callbacks.freeMemory

    def take(self) -> list[Message]:
        out, self.messages = self.messages, []
        return out


class Fmu:
    """An FMU file unpacked into a temporary directory, its library loaded with ctypes."""

    def __init__(self, fmu_path: Path, unzip_dir: Path | None = None):
        self.path = Path(fmu_path)
        with zipfile.ZipFile(self.path) as zf:
            self.info = read_model_info(zf.read("modelDescription.xml"))
            self.dir = Path(unzip_dir) if unzip_dir else Path(tempfile.mkdtemp(prefix=f"{self.path.stem}-"))
            zf.extractall(self.dir)
        self.so_path = self.dir / "binaries" / "linux64" / f"{self.info.model_identifier}.so"
        self.lib = C.CDLL(str(self.so_path))
        for name, (restype, argtypes) in SIGNATURES.items():
            fn = getattr(self.lib, name)
            fn.restype, fn.argtypes = restype, argtypes
            setattr(self, name[4:], fn)  # self.DoStep, self.GetReal, ...
        self.resource_uri = (self.dir / "resources").as_uri() + "/"

    def cleanup(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    # --- conveniences for well-formed calls ----------------------------------------------
    def instantiate(self, rec: Recorder, name: bytes = b"inst", fmu_type: int = CS, guid: bytes | None = None,
                    resource: bytes | None = None, logging_on: int = 1):
        guid = self.info.guid.encode() if guid is None else guid
        resource = self.resource_uri.encode() if resource is None else resource
        return self.Instantiate(name, fmu_type, guid, resource, C.byref(rec.callbacks), 0, logging_on)

    def get_reals(self, c, vrs) -> tuple[int, list[float]]:
        n = len(vrs)
        out = (C.c_double * n)()
        s = self.GetReal(c, (C.c_uint * n)(*vrs), n, out)
        return s, list(out)

    def set_reals(self, c, vrs, values) -> int:
        n = len(vrs)
        return self.SetReal(c, (C.c_uint * n)(*vrs), n, (C.c_double * n)(*values))

    def outputs(self) -> list[int]:
        return [v.vr for v in self.info.of("Real", "output")]

    def well_formed_session(self, c, fmu_type: int, steps: int = 3, h: float = 0.01) -> tuple[bool, str]:
        """After fmi2Reset (or on a fresh instance): set up, initialise, a few steps; all outputs
        finite. Returns (ok, what failed)."""
        s = self.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)
        if s != OK:
            return False, f"fmi2SetupExperiment -> {STATUS_NAMES[s]}"
        for name in ("EnterInitializationMode", "ExitInitializationMode"):
            s = getattr(self, name)(c)
            if s > WARNING:
                return False, f"fmi2{name} -> {STATUS_NAMES[s]}"
        if fmu_type == CS:
            for k in range(steps):
                s = self.DoStep(c, k * h, h, 1)
                if s > WARNING:
                    return False, f"fmi2DoStep({k * h}, {h}) -> {STATUS_NAMES[s]}"
        else:
            s = self.EnterContinuousTimeMode(c)
            if s != OK:
                return False, f"fmi2EnterContinuousTimeMode -> {STATUS_NAMES[s]}"
            nx = self.info.n_states
            dx = (C.c_double * max(nx, 1))()
            s = self.GetDerivatives(c, dx, nx)
            if s != OK or not all(math.isfinite(v) for v in dx[:nx]):
                return False, f"fmi2GetDerivatives -> {STATUS_NAMES[s]} {list(dx[:nx])}"
        s, values = self.get_reals(c, self.outputs())
        if s != OK or not all(math.isfinite(v) for v in values):
            return False, f"fmi2GetReal(outputs) -> {STATUS_NAMES[s]} {values}"
        return True, ""

    def serialize(self, c, state) -> tuple[int, bytes]:
        size = C.c_size_t(0)
        s = self.SerializedFMUstateSize(c, state, C.byref(size))
        if s != OK:
            return s, b""
        buf = C.create_string_buffer(size.value)
        s = self.SerializeFMUstate(c, state, buf, size.value)
        return s, buf.raw


def dist_fmus(dist_dir: Path) -> list[Path]:
    """Every FMU in dist (so a new FMU is covered without touching the tests)."""
    return sorted(Path(dist_dir).glob("*.fmu"))
