"""Random FMI 2.0 call sequences against one FMU, in this process (run as a child).

    python fuzz_driver.py FMU.fmu --seed S --calls N [--foreign OTHER.fmu ...] [--trace]

Makes N random calls (any function, any state, random but well-formed arguments: known and
unknown value references, NaN/Inf/huge values, huge/zero/negative step sizes, wrong
communication points, NULL arrays with n = 0, FMU states got/set/freed/serialised and
deserialised from valid, truncated, bit-flipped, random and foreign bytes, Instantiate and
FreeInstance with odd arguments). After every call it checks:

- the status is a valid fmi2Status and not fmi2Fatal (a well-formed call never warrants it;
  Fatal means a panic or an internal failure in the model);
- a non-OK status on a live instance came with a logged message of at least that status
  (Warning/Discard only while the instance logs them: loggingOn and no category change);
- values returned with fmi2OK by fmi2GetReal/GetDerivatives/GetContinuousStates are never NaN;
- after an fmi2Error, fmi2Reset works and a short well-formed session gives finite outputs.

A violation prints the seed, the call number and the last calls, and exits 1. A crash kills
the process (the parent sees the signal); a hang is the parent's timeout. With --trace every
call is written to stderr before it is made (the parent replays a crash that way).
"""

from __future__ import annotations

import argparse
import collections
import ctypes as C
import math
import os
import random
import struct
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from hardening.fmi2c import (CS, DISCARD, ERROR, FATAL, ME, OK, STATUS_NAMES, WARNING,  # noqa: E402
                             EventInfo, Fmu, Recorder)

REALS = [0.0, -0.0, 1.0, -1.0, 0.5, 0.01, 2.0, 100.0, 1500.0, -1500.0, 1e-300, 5e-324, 1e300, -1e300,
         1.7976931348623157e308, float("nan"), float("inf"), float("-inf"), 0.3, -0.3, 3.14159]
INTS = [0, 1, 2, 3, -1, 2**31 - 1, -2**31, 7, 42]
STEPS = [0.01, 0.01, 0.01, 0.05, 0.1, 0.1, 0.5, 1.0, 0.0, -0.0, -0.1, -1e300, 1e-12, 5e-324, 3e-3,
         float("nan"), float("inf"), float("-inf"), 10.0, 1e300, 1e12]
STRINGS = [b"", b"x", b"file:///", b"\xff\xfe", b"a" * 300]


class Violation(Exception):
    pass


class Driver:
    def __init__(self, fmu: Fmu, rng: random.Random, foreign: list[bytes], trace: bool):
        self.fmu, self.rng, self.trace = fmu, rng, trace
        self.info = fmu.info
        self.rec = Recorder()
        self.types = [t for t, ok in ((CS, self.info.cs), (ME, self.info.me)) if ok]
        self.instances: list[dict] = []  # {c, type, time, warn_log}
        self.states: list[dict] = []  # {ptr, time}
        self.blobs: list[bytes] = list(foreign)
        self.history = collections.deque(maxlen=40)
        self.calls = 0
        self.recoveries = 0
        self.status_counts = collections.Counter()
        self.vars = {t: self.info.of(t) for t in ("Real", "Integer", "Boolean", "String")}
        self.max_vr = max([v.vr for v in self.info.variables] + [0])
        self.keep = []  # ctypes buffers that must outlive a call
        self.max_step = None  # --max-step: diagnosis only (CI uses the full pool)

    # --- argument generators ---------------------------------------------------------------
    def vr(self, type_: str) -> int:
        r = self.rng.random()
        own = self.vars[type_]
        if own and r < 0.75:
            return self.rng.choice(own).vr
        if r < 0.85 and self.info.variables:
            return self.rng.choice(self.info.variables).vr  # possibly of another type
        return self.rng.choice([self.max_vr + 1, self.max_vr + 1000, 2**32 - 1, 2**31, self.rng.getrandbits(32)])

    def real(self, var_type_vr=None) -> float:
        r = self.rng.random()
        if r < 0.5:
            return self.rng.choice(REALS)
        if r < 0.8:
            return self.rng.uniform(-2.0, 2.0)
        return self.rng.uniform(-1, 1) * 10 ** self.rng.randint(-20, 20)

    def n_and_array(self, ctype, values):
        """(pointer, n): mostly a real array; sometimes NULL with n = 0, NULL with n > 0."""
        r = self.rng.random()
        if r < 0.05:
            return None, 0
        if r < 0.07:
            return None, len(values) or 1
        arr = (ctype * max(len(values), 1))(*values)
        self.keep.append(arr)
        return arr, len(values)

    def component(self):
        if not self.instances or self.rng.random() < 0.02:
            return None, None
        inst = self.rng.choice(self.instances)
        return inst["c"], inst

    # --- the call and its checks -----------------------------------------------------------
    def call(self, name: str, inst, *args, describe=None):
        desc = describe or f"{name}({', '.join(self.short(a) for a in args)})"
        self.history.append(desc)
        if self.trace:
            os.write(2, (desc + "\n").encode())
        self.rec.messages.clear()
        result = getattr(self.fmu.lib, name)(*args)
        self.calls += 1
        self.keep.clear() if len(self.keep) > 64 else None
        return result

    @staticmethod
    def short(a) -> str:
        if isinstance(a, float):
            return repr(a)
        if isinstance(a, (bytes, int, type(None))):
            return repr(a)[:40]
        if isinstance(a, C.Array):
            return f"[{', '.join(repr(x)[:12] for x in list(a)[:6])}{'...' if len(a) > 6 else ''}]"
        return type(a).__name__

    def fail(self, why: str):
        raise Violation(why)

    def check_status(self, name: str, status: int, inst):
        self.status_counts[status] += 1
        if status not in (OK, WARNING, DISCARD, ERROR, FATAL):
            self.fail(f"{name} returned {status}, not an fmi2Status")
        if status == FATAL:
            self.fail(f"{name} returned fmi2Fatal: {[m.text for m in self.rec.messages]}")
        if status != OK and inst is not None:
            needed = ERROR if status >= ERROR else status
            if status >= ERROR or inst["warn_log"]:
                if not any(m.status >= needed for m in self.rec.messages):
                    self.fail(f"{name} returned {STATUS_NAMES[status]} without a logged message of that "
                              f"status (logged: {[(m.status, m.text) for m in self.rec.messages]})")
        if status == ERROR and inst is not None:
            self.recover(inst)

    def recover(self, inst):
        """After an fmi2Error: fmi2Reset, then a short well-formed session with finite outputs.
        Mostly the instance's state is saved first and restored after the check, so the random
        sequence goes on where the error left it (deep states stay reachable)."""
        self.recoveries += 1
        lib = self.fmu.lib
        saved = C.c_void_p()
        keep = self.rng.random() < 0.7 and lib.fmi2GetFMUstate(inst["c"], C.byref(saved)) == OK
        self.history.append(f"  -- recovery check of {inst['name']}: fmi2Reset + short session"
                            + (" (state saved and restored)" if keep else ""))
        self.rec.messages.clear()
        s = lib.fmi2Reset(inst["c"])
        if s != OK:
            self.fail(f"fmi2Reset after an error returned {STATUS_NAMES[s]}: {[m.text for m in self.rec.messages]}")
        ok, what = self.fmu.well_formed_session(inst["c"], inst["type"])
        if not ok:
            self.fail(f"well-formed session after fmi2Error + fmi2Reset failed: {what}: "
                      f"{[m.text for m in self.rec.messages]}")
        if keep:
            s = lib.fmi2SetFMUstate(inst["c"], saved)
            if s != OK:
                self.fail(f"fmi2SetFMUstate of the state saved before the recovery check -> {STATUS_NAMES[s]}")
            lib.fmi2FreeFMUstate(inst["c"], C.byref(saved))
        else:
            inst["time"] = 0.03 if inst["type"] == CS else 0.0

    def finite_or_fail(self, name, status, values):
        if status == OK and any(math.isnan(v) for v in values):
            self.fail(f"{name} returned fmi2OK with NaN values {values}")

    # --- the functions -----------------------------------------------------------------------
    def op_instantiate(self):
        if len(self.instances) >= 4:
            self.op_free_instance()
        rng = self.rng
        fmu_type = rng.choice(self.types) if rng.random() < 0.9 else rng.choice([0, 1, 2, -1])
        guid = self.info.guid.encode() if rng.random() < 0.85 else rng.choice([None, b"", b"{wrong}", self.info.guid.encode()[:-1]])
        resource = rng.choice([self.fmu.resource_uri.encode(), None, b"", b"file:///", b"file:/", b"file://",
                               b"file:///tmp/a%20b/c d%zz/", b"http://x/", b"\xff%"])
        cb_kind = rng.random()
        callbacks = C.byref(self.rec.callbacks) if cb_kind < 0.93 else (None if cb_kind < 0.97 else C.byref(self.rec.no_logger))
        name = rng.choice([b"a", b"b", b"", None, b"inst \xff", b"fuzz"]) if rng.random() < 0.3 else b"fuzz"
        logging_on = rng.choice([1, 1, 1, 0, 2])
        c = self.call("fmi2Instantiate", None, name, fmu_type, guid, resource, callbacks, rng.choice([0, 1]), logging_on)
        valid = (fmu_type in self.types and guid == self.info.guid.encode() and cb_kind < 0.93 and name is not None)
        if c:
            if not valid:
                self.fail("fmi2Instantiate accepted invalid arguments "
                          f"(type {fmu_type}, guid {guid!r}, callbacks {cb_kind:.2f}, name {name!r})")
            self.instances.append({"c": c, "type": fmu_type, "time": 0.0, "warn_log": logging_on != 0,
                                   "name": f"instance#{self.calls}"})
        else:
            if valid:
                self.fail(f"fmi2Instantiate returned NULL for valid arguments: {[m.text for m in self.rec.messages]}")
            if cb_kind < 0.93 and not any(m.status >= ERROR for m in self.rec.messages):
                self.fail("fmi2Instantiate returned NULL without logging an error")

    def op_free_instance(self):
        c, inst = self.component()
        self.call("fmi2FreeInstance", inst, c)
        if inst is not None:
            self.instances.remove(inst)

    def simple(self, name):
        c, inst = self.component()
        s = self.call(name, inst, c)
        if name == "fmi2Reset" and s == OK:
            inst["time"] = 0.0
        self.check_status(name, s, inst)

    def op_setup(self):
        c, inst = self.component()
        rng = self.rng
        start = 0.0 if rng.random() < 0.7 else self.real()
        stop = rng.choice([start + 10, start + 1e6, start - 1, self.real()])
        s = self.call("fmi2SetupExperiment", inst, c, rng.choice([0, 1]), self.real() if rng.random() < 0.5 else 1e-6,
                      start, rng.choice([0, 0, 1]), stop)
        if s == OK:
            inst["time"] = start
        self.check_status("fmi2SetupExperiment", s, inst)

    def op_set_debug_logging(self):
        c, inst = self.component()
        names = [self.rng.choice([b"logStatusWarning", b"logStatusError", b"logEvents", b"logAll", b"bogus", None])
                 for _ in range(self.rng.randint(0, 3))]
        arr, n = self.n_and_array(C.c_char_p, names)
        s = self.call("fmi2SetDebugLogging", inst, c, self.rng.choice([0, 1]), n, arr)
        if inst is not None:
            inst["warn_log"] = False  # which categories pass is no longer tracked
        self.check_status("fmi2SetDebugLogging", s, inst)

    def op_get(self, type_):
        c, inst = self.component()
        vrs = [self.vr(type_) for _ in range(self.rng.randint(0, 6))]
        vr_arr, n = self.n_and_array(C.c_uint, vrs)
        ctype = {"Real": C.c_double, "Integer": C.c_int, "Boolean": C.c_int, "String": C.c_char_p}[type_]
        out = (ctype * max(n, 1))() if (vr_arr is not None or self.rng.random() < 0.5) else None
        s = self.call(f"fmi2Get{type_}", inst, c, vr_arr, n, out)
        if type_ == "Real" and out is not None:
            self.finite_or_fail("fmi2GetReal", s, list(out)[:n])
        self.check_status(f"fmi2Get{type_}", s, inst)

    def op_set(self, type_):
        c, inst = self.component()
        vrs = [self.vr(type_) for _ in range(self.rng.randint(0, 4))]
        if type_ == "Real":
            ctype, values = C.c_double, [self.real() for _ in vrs]
        elif type_ in ("Integer", "Boolean"):
            ctype, values = C.c_int, [self.rng.choice(INTS) for _ in vrs]
        else:
            ctype, values = C.c_char_p, [self.rng.choice(STRINGS + [None]) for _ in vrs]
        vr_arr, n = self.n_and_array(C.c_uint, vrs)
        val_arr = (ctype * max(n, 1))(*values[:n]) if n else (None if self.rng.random() < 0.5 else (ctype * 1)())
        s = self.call(f"fmi2Set{type_}", inst, c, vr_arr, n, val_arr)
        self.check_status(f"fmi2Set{type_}", s, inst)

    def op_do_step(self):
        c, inst = self.component()
        rng = self.rng
        t = inst["time"] if inst and rng.random() < 0.8 else rng.choice([0.0, 1.0, -1.0, float("nan"), 1e300,
                                                                          (inst or {}).get("time", 0) + 1e-3])
        h = rng.choice(STEPS)
        if self.max_step is not None and h > self.max_step:
            h = self.max_step
        s = self.call("fmi2DoStep", inst, c, t, h, rng.choice([0, 1]))
        if s in (OK, WARNING) and inst is not None:
            inst["time"] = t + h
        self.check_status("fmi2DoStep", s, inst)

    def op_me(self):
        c, inst = self.component()
        rng = self.rng
        nx = self.info.n_states if rng.random() < 0.8 else rng.choice([0, 1, self.info.n_states + 1, 2])
        which = rng.randrange(8)
        if which == 0:
            s = self.call("fmi2SetTime", inst, c, self.real() if rng.random() < 0.4 else rng.uniform(0, 10))
            name = "fmi2SetTime"
        elif which == 1:
            x = (C.c_double * max(nx, 1))(*[self.real() if rng.random() < 0.3 else rng.uniform(-1, 1) for _ in range(nx)])
            s = self.call("fmi2SetContinuousStates", inst, c, x if nx or rng.random() < 0.5 else None, nx)
            name = "fmi2SetContinuousStates"
        elif which in (2, 3, 4, 5):
            name = ["fmi2GetDerivatives", "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates",
                    "fmi2GetEventIndicators"][which - 2]
            if name == "fmi2GetEventIndicators" and rng.random() < 0.7:
                nx = self.info.n_event_indicators
            out = (C.c_double * max(nx, 1))()
            s = self.call(name, inst, c, out if nx or rng.random() < 0.5 else None, nx)
            if name != "fmi2GetEventIndicators":
                self.finite_or_fail(name, s, list(out)[:nx])
        elif which == 6:
            ev = EventInfo() if rng.random() < 0.9 else None
            s = self.call("fmi2NewDiscreteStates", inst, c, C.byref(ev) if ev is not None else None)
            name = "fmi2NewDiscreteStates"
        else:
            a, b = C.c_int(0), C.c_int(0)
            s = self.call("fmi2CompletedIntegratorStep", inst, c, rng.choice([0, 1]),
                          C.byref(a) if rng.random() < 0.95 else None, C.byref(b) if rng.random() < 0.95 else None)
            name = "fmi2CompletedIntegratorStep"
        self.check_status(name, s, inst)

    def op_directional(self):
        c, inst = self.component()
        unk = [self.vr("Real") for _ in range(self.rng.randint(0, 3))]
        kn = [self.vr("Real") for _ in range(self.rng.randint(0, 3))]
        ua, nu = self.n_and_array(C.c_uint, unk)
        ka, nk = self.n_and_array(C.c_uint, kn)
        dk = (C.c_double * max(nk, 1))(*[self.real() for _ in range(nk)])
        du = (C.c_double * max(nu, 1))()
        s = self.call("fmi2GetDirectionalDerivative", inst, c, ua, nu, ka, nk, dk, du)
        self.check_status("fmi2GetDirectionalDerivative", s, inst)

    def op_status(self):
        c, inst = self.component()
        name, ctype = self.rng.choice([("fmi2GetStatus", C.c_int), ("fmi2GetRealStatus", C.c_double),
                                       ("fmi2GetIntegerStatus", C.c_int), ("fmi2GetBooleanStatus", C.c_int),
                                       ("fmi2GetStringStatus", C.c_char_p)])
        v = ctype()
        s = self.call(name, inst, c, self.rng.choice([0, 1, 2, 3, 4, -1, 99]),
                      C.byref(v) if self.rng.random() < 0.9 else None)
        self.check_status(name, s, inst)

    def op_io_derivatives(self):
        c, inst = self.component()
        name = self.rng.choice(["fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives"])
        vrs = [self.vr("Real") for _ in range(self.rng.randint(0, 2))]
        va, n = self.n_and_array(C.c_uint, vrs)
        order = (C.c_int * max(n, 1))(*([1] * n))
        vals = (C.c_double * max(n, 1))()
        s = self.call(name, inst, c, va, n, order, vals)
        self.check_status(name, s, inst)

    # FMU states
    def op_get_state(self):
        c, inst = self.component()
        overwrite = self.states and self.rng.random() < 0.3
        slot = C.c_void_p(self.rng.choice(self.states)["ptr"] if overwrite else None)
        s = self.call("fmi2GetFMUstate", inst, c, C.byref(slot) if self.rng.random() < 0.97 else None)
        if s == OK and slot.value and not overwrite:
            self.states.append({"ptr": slot.value, "time": inst["time"]})
        elif s == OK and overwrite:
            next(st for st in self.states if st["ptr"] == slot.value)["time"] = inst["time"]
        self.check_status("fmi2GetFMUstate", s, inst)

    def op_set_state(self):
        c, inst = self.component()
        st = self.rng.choice(self.states) if self.states and self.rng.random() < 0.9 else None
        s = self.call("fmi2SetFMUstate", inst, c, st["ptr"] if st else None)
        if s == OK:
            inst["time"] = st["time"]
        self.check_status("fmi2SetFMUstate", s, inst)

    def op_free_state(self):
        c, inst = self.component()
        r = self.rng.random()
        st = self.rng.choice(self.states) if self.states and r < 0.85 else None
        slot = C.c_void_p(st["ptr"] if st else None)
        s = self.call("fmi2FreeFMUstate", inst, c, C.byref(slot) if r < 0.95 else None)
        if s == OK and st is not None:
            if slot.value is not None:
                self.fail("fmi2FreeFMUstate returned fmi2OK but did not set the pointer to NULL")
            self.states.remove(st)
        self.check_status("fmi2FreeFMUstate", s, inst)

    def op_serialize(self):
        c, inst = self.component()
        st = self.rng.choice(self.states) if self.states and self.rng.random() < 0.95 else None
        ptr = st["ptr"] if st else None
        size = C.c_size_t(0)
        s = self.call("fmi2SerializedFMUstateSize", inst, c, ptr, C.byref(size) if self.rng.random() < 0.97 else None)
        self.check_status("fmi2SerializedFMUstateSize", s, inst)
        if s != OK or inst is None or inst not in self.instances:
            return
        n = size.value if self.rng.random() < 0.85 else self.rng.choice([0, max(size.value - 1, 0), size.value + 7])
        buf = C.create_string_buffer(max(n, 1))
        s = self.call("fmi2SerializeFMUstate", inst, c, ptr, buf if n or self.rng.random() < 0.5 else None, n)
        if s == OK:
            self.blobs.append(buf.raw[: size.value])
            self.blobs = self.blobs[-12:]
            # Remember the time of the state with the bytes, for a later comm point.
            self.blob_times = getattr(self, "blob_times", {})
            self.blob_times[self.blobs[-1]] = st["time"]
        self.check_status("fmi2SerializeFMUstate", s, inst)

    def mangled_blob(self) -> bytes:
        rng = self.rng
        if not self.blobs or rng.random() < 0.1:
            return bytes(rng.getrandbits(8) for _ in range(rng.choice([0, 1, 8, 20, 64, 300])))
        b = bytearray(rng.choice(self.blobs))
        kind = rng.randrange(6)
        if kind == 0 or not b:
            return bytes(b)  # intact
        if kind == 1:
            return bytes(b[: rng.randrange(len(b))])  # truncated
        if kind == 2:
            for _ in range(rng.randint(1, 4)):
                b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
            return bytes(b)
        if kind == 3:
            return bytes(b) + bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 9)))
        if kind == 4:  # a header of one, a tail of another
            other = rng.choice(self.blobs)
            cut = rng.randrange(len(b))
            return bytes(b[:cut]) + other[cut:]
        # NaN planted into the body, the checksum left stale (must be refused anyway).
        if len(b) > 60:
            at = rng.randrange(40, len(b) - 16)
            b[at:at + 8] = struct.pack("<d", float("nan"))
        return bytes(b)

    def op_deserialize(self):
        c, inst = self.component()
        blob = self.mangled_blob()
        overwrite = self.states and self.rng.random() < 0.3
        slot = C.c_void_p(self.rng.choice(self.states)["ptr"] if overwrite else None)
        n = len(blob)
        buf = C.create_string_buffer(blob, max(n, 1)) if n or self.rng.random() < 0.5 else None
        s = self.call("fmi2DeSerializeFMUstate", inst, c, buf, n, C.byref(slot) if self.rng.random() < 0.97 else None,
                      describe=f"fmi2DeSerializeFMUstate({n} bytes {blob[:12]!r}..., overwrite={bool(overwrite)})")
        if s == OK and not overwrite and slot.value:
            self.states.append({"ptr": slot.value, "time": getattr(self, "blob_times", {}).get(blob, 0.0)})
        elif s == OK and overwrite:
            next(st for st in self.states if st["ptr"] == slot.value)["time"] = getattr(self, "blob_times", {}).get(blob, 0.0)
        self.check_status("fmi2DeSerializeFMUstate", s, inst)

    def op_platform(self):
        name = self.rng.choice(["fmi2GetTypesPlatform", "fmi2GetVersion"])
        r = self.call(name, None)
        if r not in (b"default", b"2.0"):
            self.fail(f"{name} returned {r!r}")

    def ops(self):
        simple = lambda n: (lambda: self.simple(n))  # noqa: E731
        return [
            (3, self.op_instantiate), (2, self.op_free_instance), (5, self.op_setup),
            (6, simple("fmi2EnterInitializationMode")), (6, simple("fmi2ExitInitializationMode")),
            (2, simple("fmi2Terminate")), (3, simple("fmi2Reset")), (1, simple("fmi2CancelStep")),
            (3, simple("fmi2EnterEventMode")), (3, simple("fmi2EnterContinuousTimeMode")),
            (2, self.op_set_debug_logging),
            (10, lambda: self.op_get("Real")), (2, lambda: self.op_get("Integer")),
            (2, lambda: self.op_get("Boolean")), (1, lambda: self.op_get("String")),
            (10, lambda: self.op_set("Real")), (2, lambda: self.op_set("Integer")),
            (2, lambda: self.op_set("Boolean")), (1, lambda: self.op_set("String")),
            (14, self.op_do_step), (8, self.op_me), (2, self.op_directional), (2, self.op_status),
            (1, self.op_io_derivatives), (3, self.op_get_state), (3, self.op_set_state), (2, self.op_free_state),
            (3, self.op_serialize), (4, self.op_deserialize), (1, self.op_platform),
        ]

    def run(self, n_calls: int):
        ops = self.ops()
        weights = [w for w, _ in ops]
        funcs = [f for _, f in ops]
        # Start with one ready instance so sequences reach deep states often.
        while self.calls < n_calls:
            if not self.instances:
                ty = CS if (self.info.cs and (not self.info.me or self.rng.random() < 0.6)) else ME
                c = self.fmu.instantiate(self.rec, b"fuzz", ty)
                self.instances.append({"c": c, "type": ty, "time": 0.0, "warn_log": True, "name": "ready"})
                if self.rng.random() < 0.7:
                    self.fmu.well_formed_session(c, ty, steps=1)
                    self.instances[-1]["time"] = 0.01 if ty == CS else 0.0
            self.rng.choices(funcs, weights)[0]()

    def close(self):
        for st in list(self.states):
            if self.instances:
                slot = C.c_void_p(st["ptr"])
                self.fmu.FreeFMUstate(self.instances[0]["c"], C.byref(slot))
        for inst in self.instances:
            self.fmu.FreeInstance(inst["c"])


def foreign_blobs(paths: list[str]) -> list[bytes]:
    """One serialised state of each other FMU (a valid state of the wrong FMU)."""
    out = []
    for p in paths:
        f = Fmu(Path(p))
        rec = Recorder()
        ty = CS if f.info.cs else ME
        c = f.instantiate(rec, b"foreign", ty)
        f.well_formed_session(c, ty, steps=2)
        st = C.c_void_p()
        if f.GetFMUstate(c, C.byref(st)) == OK:
            s, blob = f.serialize(c, st)
            if s == OK:
                out.append(blob)
            f.FreeFMUstate(c, C.byref(st))
        f.FreeInstance(c)
        f.cleanup()
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("fmu")
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--calls", type=int, required=True)
    ap.add_argument("--foreign", nargs="*", default=[])
    ap.add_argument("--trace", action="store_true")
    ap.add_argument("--max-step", type=float, default=None,
                    help="diagnosis only: cap communication steps (CI runs without it)")
    args = ap.parse_args()
    foreign = foreign_blobs(args.foreign)
    fmu = Fmu(Path(args.fmu))
    d = Driver(fmu, random.Random(args.seed), foreign, args.trace)
    d.max_step = args.max_step
    try:
        d.run(args.calls)
        d.close()
    except Violation as e:
        print(f"VIOLATION in {fmu.info.model_identifier}, seed {args.seed}, after {d.calls} calls: {e}")
        print("last calls (oldest first):")
        for h in d.history:
            print("   ", h)
        sys.stdout.flush()
        os._exit(1)
    finally:
        fmu.cleanup()
    counts = {STATUS_NAMES[k]: v for k, v in sorted(d.status_counts.items())}
    print(f"OK {fmu.info.model_identifier} seed {args.seed}: {d.calls} calls, {d.recoveries} recovery checks, "
          f"statuses {counts}")
    sys.stdout.flush()
    os._exit(0)  # skip interpreter teardown (the FMU library stays loaded)


if __name__ == "__main__":
    sys.exit(main())
