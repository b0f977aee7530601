"""Attacks on FMU states and handles as a careless or hostile master makes them (issue 15), one
scenario per child process so a crash or hang shows as the child's exit signal or timeout.

    python state_attacks.py SCENARIO FMU [OTHER_FMU]

Scenarios (exit 0: the FMU survived and every refusal came with fmi2Error and a message):
  crafted     every byte offset of the serialized state (after instantiate, default
              initialisation and 20 steps of 0.05 s) overwritten with 8 bytes of NaN, of 0x00
              and of 0xff, the checksum recomputed; each blob must be refused with fmi2Error
              and a message, or restore to a state whose next fmi2DoStep is not Fatal and whose
              Real variables are all finite whenever fmi2GetReal says fmi2OK.
  header      the header's time, startTime and lastSuccessfulTime set to NaN / +inf / -inf
              (checksum fixed): refused.
  double-free GetFMUstate(&s); p = s; FreeFMUstate(&s); FreeFMUstate(&p): the second is
              refused; so is SetFMUstate(p).
  foreign     the first 256 bytes of OTHER_FMU's instance and of one of its states, copied to
              the end of a page followed by an unreadable page, passed to this FMU as an
              instance and as a state: refused, no segfault.
"""

from __future__ import annotations

import atexit
import ctypes as C
import math
import mmap
import struct
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hardening.fmi2c import CS, ERROR, FATAL, OK, STATUS_NAMES, WARNING, Fmu, Recorder  # noqa: E402

HEADER = 8 + 4 + 8 + 1 + 1  # magic, version, GUID hash, FMU type, state
TIME, START_TIME, LAST_SUCCESSFUL_TIME = HEADER, HEADER + 8, HEADER + 16
# After the three times: stop, tolerance, first step (flag + value each), then the model
# bytes' u64 length.
MODEL_BYTES = HEADER + 24 + 3 * 9 + 8


def fnv1a(data: bytes) -> int:
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def with_checksum(blob: bytearray) -> bytes:
    blob[-8:] = struct.pack("<Q", fnv1a(bytes(blob[:-8])))
    return bytes(blob)


def fail(msg: str):
    print(f"FAIL: {msg}", flush=True)
    sys.exit(1)


class Session:
    def __init__(self, path: str):
        self.rec = Recorder()
        self.fmu = Fmu(Path(path))
        atexit.register(self.fmu.cleanup)
        self.c = self.fmu.instantiate(self.rec, b"attack")
        if not self.c:
            fail(f"instantiate: {[m.text for m in self.rec.take()]}")
        f = self.fmu
        for call, args in (("SetupExperiment", (0, 0.0, 0.0, 0, 0.0)), ("EnterInitializationMode", ()),
                           ("ExitInitializationMode", ())):
            s = getattr(f, call)(self.c, *args)
            if s > WARNING:
                fail(f"{call} -> {STATUS_NAMES[s]}: {[m.text for m in self.rec.take()]}")
        self.t = 0.0
        for _ in range(20):
            if f.DoStep(self.c, self.t, 0.05, 1) > WARNING:
                fail(f"DoStep -> {[m.text for m in self.rec.take()]}")
            self.t += 0.05
        self.good = C.c_void_p()
        assert f.GetFMUstate(self.c, C.byref(self.good)) == OK
        s, self.blob = f.serialize(self.c, self.good)
        assert s == OK
        self.reals = [v.vr for v in f.info.of("Real")]
        self.rec.take()
        # The genuine bytes restore (else every refusal below would prove nothing).
        if self.try_blob(self.blob, "the unmodified state") != "restored":
            fail("the unmodified serialized state is refused")

    def refused(self, s: int, what: str):
        if what == "the unmodified state":
            fail(f"the unmodified serialized state is refused: {[m.text for m in self.rec.take()]}")
        msgs = self.rec.take()
        if s != ERROR:
            fail(f"{what}: status {STATUS_NAMES[s]}, expected fmi2Error; log {[m.text for m in msgs]}")
        if not any(m.status >= ERROR and m.text for m in msgs):
            fail(f"{what}: fmi2Error without a message")

    def try_blob(self, blob: bytes, what: str) -> str:
        """'refused' or 'restored' (then stepped and read)."""
        f, c = self.fmu, self.c
        st = C.c_void_p()
        s = f.DeSerializeFMUstate(c, blob, len(blob), C.byref(st))
        if s != OK:
            self.refused(s, what)
            # The instance is unchanged: the saved state goes back in and steps.
            return "refused"
        try:
            s = f.SetFMUstate(c, st)
            if s != OK:
                fail(f"{what}: SetFMUstate of a state DeSerialize accepted -> {STATUS_NAMES[s]}")
            t = C.c_double()
            f.GetRealStatus(c, 2, C.byref(t))  # fmi2LastSuccessfulTime
            s = f.DoStep(c, t.value, 0.05, 1)
            if s == FATAL:
                fail(f"{what}: DoStep after restoring -> fmi2Fatal: {[m.text for m in self.rec.take()]}")
            for vr in self.reals:
                s, (x,) = f.get_reals(c, [vr])
                if s == OK and not math.isfinite(x):
                    fail(f"{what}: GetReal(vr {vr}) = {x} with fmi2OK")
                if s == FATAL:
                    fail(f"{what}: GetReal(vr {vr}) -> fmi2Fatal")
            self.rec.take()
            return "restored"
        finally:
            f.FreeFMUstate(c, C.byref(st))
            if f.SetFMUstate(c, self.good) != OK:
                fail(f"{what}: the saved state no longer restores")


def crafted(path: str):
    s = Session(path)
    n = len(s.blob)
    counts = {"refused": 0, "restored": 0}
    patterns = {"NaN": struct.pack("<d", math.nan), "zeros": b"\0" * 8, "0xff": b"\xff" * 8}
    for offset in range(HEADER, n - 8 - 7):
        for name, pattern in patterns.items():
            b = bytearray(s.blob)
            b[offset:offset + 8] = pattern
            if bytes(b) == s.blob:
                continue
            counts[s.try_blob(with_checksum(b), f"{name} at offset {offset} of {n}")] += 1
    print(f"crafted: {n} bytes, {counts['refused']} refused, {counts['restored']} restored safely", flush=True)


def header(path: str):
    s = Session(path)
    for offset, name in ((TIME, "time"), (START_TIME, "startTime"), (LAST_SUCCESSFUL_TIME, "lastSuccessfulTime")):
        for x in (math.nan, math.inf, -math.inf):
            b = bytearray(s.blob)
            b[offset:offset + 8] = struct.pack("<d", x)
            if s.try_blob(with_checksum(b), f"{name} = {x}") != "refused":
                fail(f"{name} = {x} in the header was accepted")
    print("header: ok", flush=True)


def double_free(path: str):
    s = Session(path)
    f, c = s.fmu, s.c
    st = C.c_void_p()
    assert f.GetFMUstate(c, C.byref(st)) == OK
    p = C.c_void_p(st.value)
    assert f.FreeFMUstate(c, C.byref(st)) == OK and not st.value
    s.refused(f.FreeFMUstate(c, C.byref(p)), "second FreeFMUstate")
    s.refused(f.SetFMUstate(c, p), "SetFMUstate of a freed state")
    # Still usable.
    if f.DoStep(c, s.t, 0.05, 1) > WARNING:
        fail("DoStep after the refused double free")
    print("double-free: ok", flush=True)


def foreign(path: str, other: str):
    s = Session(path)
    f = s.fmu
    o = Fmu(Path(other))
    atexit.register(o.cleanup)
    oc = o.instantiate(s.rec, b"foreign")
    assert oc
    ost = C.c_void_p()
    o.SetupExperiment(oc, 0, 0.0, 0.0, 0, 0.0)
    o.EnterInitializationMode(oc)
    o.ExitInitializationMode(oc)
    assert o.GetFMUstate(oc, C.byref(ost)) == OK
    page = mmap.PAGESIZE
    region = mmap.mmap(-1, 2 * page, prot=mmap.PROT_READ | mmap.PROT_WRITE)
    base = C.addressof(C.c_char.from_buffer(region))
    libc = C.CDLL(None, use_errno=True)
    libc.mprotect.argtypes = [C.c_void_p, C.c_size_t, C.c_int]
    if libc.mprotect(base + page, page, 0) != 0:
        fail("mprotect failed")
    k = 256
    for what, src in (("instance", oc), ("state", ost.value)):
        C.memmove(base + page - k, src, k)
        fake = C.c_void_p(base + page - k)
        if what == "instance":
            for call, args in (("DoStep", (0.0, 0.05, 1)), ("SetFMUstate", (s.good,)),
                               ("Reset", ()), ("Terminate", ())):
                st = getattr(f, call)(fake, *args)
                if st != ERROR:
                    fail(f"{call} with another FMU's instance -> {STATUS_NAMES[st]}")
            f.FreeInstance(fake)  # ignored
        else:
            s.refused(f.SetFMUstate(s.c, fake), "SetFMUstate with another FMU's state")
            s.refused(f.FreeFMUstate(s.c, C.byref(fake)), "FreeFMUstate with another FMU's state")
            size = C.c_size_t()
            s.refused(f.SerializedFMUstateSize(s.c, fake, C.byref(size)), "SerializedFMUstateSize")
    s.rec.take()
    if f.DoStep(s.c, s.t, 0.05, 1) > WARNING:
        fail("DoStep after the foreign handles")
    o.FreeFMUstate(oc, C.byref(ost))
    o.FreeInstance(oc)
    print("foreign: ok", flush=True)


if __name__ == "__main__":
    scenario, fmu = sys.argv[1], sys.argv[2]
    {"crafted": crafted, "header": header, "double-free": double_free,
     "foreign": lambda p: foreign(p, sys.argv[3])}[scenario](fmu)
