"""Hardening 2: bad input -> the right status and a message, the instance still usable,
nothing emitted as NaN. Calls go straight to the C functions (hardening/fmi2c.py), so NULLs
and odd arguments reach the FMU as a careless master would pass them.

Already covered in test_plant_fmu.py and not repeated here: unknown value references on
AUVPlant, NaN/Inf inputs n_prop/delta_s1, a fixed parameter set after initialisation, a
negative step, a wrong communication point, fmi2ExitInitializationMode out of sequence,
invalid Z_wdot/h/Iyy, an infeasible trim speed, garbage/half/flipped state bytes.
"""

from __future__ import annotations

import ctypes as C
import math
import os
from pathlib import Path

import pytest

from hardening.fmi2c import CS, ERROR, ME, OK, Fmu, Recorder, dist_fmus

NAN, INF = float("nan"), float("inf")


def fmus():
    dist = os.environ.get("AUV_FMU_DIST")
    return dist_fmus(Path(dist)) if dist else []


@pytest.fixture(scope="module")
def rec():
    return Recorder()


@pytest.fixture(params=fmus(), ids=lambda p: p.stem)
def fmu(request):
    f = Fmu(request.param)
    yield f
    f.cleanup()


@pytest.fixture()
def running(fmu, rec):
    """A Co-Simulation instance after one step of 0.01 s."""
    c = fmu.instantiate(rec, b"bad-input")
    assert c
    ok, what = fmu.well_formed_session(c, CS, steps=1)
    assert ok, what
    yield c
    fmu.FreeInstance(c)


def expect(rec, status_got, want, *fragments):
    msgs = rec.take()
    assert status_got == want, f"status {status_got}, expected {want}; log: {[m.text for m in msgs]}"
    if want >= ERROR:
        text = " | ".join(m.text for m in msgs if m.status >= ERROR)
        assert text, "no error message was logged"
        for f in fragments:
            assert f in text, f"{f!r} not in {text!r}"


def still_usable(fmu, c, t, before=None):
    """Outputs unchanged by the rejected call, then a normal step works with finite outputs."""
    s, now = fmu.get_reals(c, fmu.outputs())
    assert s == OK
    assert not any(math.isnan(v) for v in now)
    if before is not None:
        assert now == before, "a rejected call changed the outputs"
    assert fmu.DoStep(c, t, 0.01, 1) <= 1
    s, after = fmu.get_reals(c, fmu.outputs())
    assert s == OK and all(math.isfinite(v) for v in after), after


def test_wrong_type_on_a_real_variable(fmu, rec, running):
    c = running
    taken = {v.vr for v in fmu.info.variables if v.type != "Real"}
    # An input if the FMU has one (AUVMission has none: any Real variable will do).
    reals = fmu.info.of("Real", "input") or fmu.info.of("Real")
    real_vr = next(v.vr for v in reals if v.vr not in {x.vr for x in fmu.info.of("Integer")})
    _, before = fmu.get_reals(c, fmu.outputs())
    vr = (C.c_uint * 1)(real_vr)
    if real_vr not in taken:
        expect(rec, fmu.SetInteger(c, vr, 1, (C.c_int * 1)(1)), ERROR, str(real_vr))
        expect(rec, fmu.GetInteger(c, vr, 1, (C.c_int * 1)()), ERROR, str(real_vr))
    if real_vr not in {v.vr for v in fmu.info.of("Boolean")}:
        expect(rec, fmu.SetBoolean(c, vr, 1, (C.c_int * 1)(1)), ERROR, str(real_vr))
    expect(rec, fmu.SetString(c, vr, 1, (C.c_char_p * 1)(b"1.0")), ERROR)
    still_usable(fmu, c, 0.01, before)


@pytest.mark.parametrize("h", [0.0, -0.0, NAN, INF, -INF, -1e300])
def test_do_step_with_a_step_that_is_not_positive_and_finite(fmu, rec, running, h):
    _, before = fmu.get_reals(running, fmu.outputs())
    expect(rec, fmu.DoStep(running, 0.01, h, 1), ERROR, "communicationStepSize")
    still_usable(fmu, running, 0.01, before)


@pytest.mark.parametrize("t", [NAN, INF, 0.0, 0.02, -0.01])
def test_do_step_at_a_communication_point_that_is_not_the_time(fmu, rec, running, t):
    _, before = fmu.get_reals(running, fmu.outputs())
    expect(rec, fmu.DoStep(running, t, 0.01, 1), ERROR, "currentCommunicationPoint")
    still_usable(fmu, running, 0.01, before)


def test_calls_out_of_sequence(fmu, rec):
    c = fmu.instantiate(rec, b"seq")
    try:
        expect(rec, fmu.DoStep(c, 0.0, 0.01, 1), ERROR, "illegal call sequence in state Instantiated")
        expect(rec, fmu.ExitInitializationMode(c), ERROR, "illegal call sequence")
        expect(rec, fmu.GetReal(c, (C.c_uint * 1)(fmu.outputs()[0]), 1, (C.c_double * 1)()), ERROR,
               "illegal call sequence")
        expect(rec, fmu.Terminate(c), ERROR, "illegal call sequence")
        expect(rec, fmu.EnterContinuousTimeMode(c), ERROR)  # ME function on a CS instance
        ok, what = fmu.well_formed_session(c, CS, steps=1)
        assert ok, what
        expect(rec, fmu.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), ERROR, "illegal call sequence in state StepComplete")
        expect(rec, fmu.EnterInitializationMode(c), ERROR, "illegal call sequence")
        expect(rec, fmu.CancelStep(c), ERROR, "illegal call sequence")
        assert fmu.Terminate(c) == OK
        expect(rec, fmu.DoStep(c, 0.01, 0.01, 1), ERROR, "illegal call sequence in state Terminated")
        assert fmu.Reset(c) == OK
        ok, what = fmu.well_formed_session(c, CS, steps=2)
        assert ok, what
    finally:
        fmu.FreeInstance(c)


@pytest.mark.parametrize("guid", [b"{00000000-0000-0000-0000-000000000000}", b"", None, b"GUID-truncated"])
def test_wrong_guid_is_refused_with_a_message(fmu, rec, guid):
    if guid == b"GUID-truncated":
        guid = fmu.info.guid.encode()[:-2]
    c = fmu.Instantiate(b"g", CS, guid, fmu.resource_uri.encode(), C.byref(rec.callbacks), 0, 1)
    msgs = rec.take()
    assert not c, "a wrong GUID was accepted"
    assert any(m.status >= ERROR and ("GUID" in m.text or "fmuGUID" in m.text) for m in msgs), [m.text for m in msgs]


def test_null_callbacks_and_null_logger_give_null_without_crashing(fmu, rec):
    guid, res = fmu.info.guid.encode(), fmu.resource_uri.encode()
    assert not fmu.Instantiate(b"n", CS, guid, res, None, 0, 1)
    assert not fmu.Instantiate(b"n", CS, guid, res, C.byref(rec.no_logger), 0, 1)
    # NULL component everywhere: fmi2Error (nothing to log through), never a crash.
    assert fmu.DoStep(None, 0.0, 0.01, 1) == ERROR
    assert fmu.Reset(None) == ERROR
    assert fmu.GetReal(None, None, 0, None) == ERROR
    fmu.FreeInstance(None)
    # The FMU still works for a proper master afterwards.
    c = fmu.instantiate(rec)
    ok, what = fmu.well_formed_session(c, CS)
    fmu.FreeInstance(c)
    assert ok, what


@pytest.mark.parametrize("location", [None, b"", b"file:///", b"file:/", b"file://", b"file:/tmp/x",
                                      b"file:///tmp/a%20dir%2Fwith%25percent/res%C3%A9/", b"file:///tmp/a dir/r s/",
                                      b"http://example.invalid/r", b"file://otherhost/share/", b"%zz\xff"])
def test_odd_resource_locations_still_instantiate(fmu, rec, location):
    """Resources are optional for these FMUs: any location string (or NULL) must instantiate
    and run; the URI parser must not crash on malformed escapes or hosts."""
    for ty in [t for t, ok in ((CS, fmu.info.cs), (ME, fmu.info.me)) if ok]:
        c = fmu.Instantiate(b"r", ty, fmu.info.guid.encode(), location, C.byref(rec.callbacks), 0, 1)
        assert c, [m.text for m in rec.take()]
        ok, what = fmu.well_formed_session(c, ty)
        fmu.FreeInstance(c)
        assert ok, what


def serialized(fmu, rec, ty=CS):
    c = fmu.instantiate(rec, b"ser", ty)
    ok, what = fmu.well_formed_session(c, ty, steps=2)
    assert ok, what
    st = C.c_void_p()
    assert fmu.GetFMUstate(c, C.byref(st)) == OK
    s, blob = fmu.serialize(c, st)
    assert s == OK
    assert fmu.FreeFMUstate(c, C.byref(st)) == OK
    fmu.FreeInstance(c)
    return blob


def test_foreign_truncated_and_extended_states_are_rejected(fmu, rec, running, dist_dir):
    blobs = {}
    for other in dist_fmus(dist_dir):
        if other != fmu.path:
            f = Fmu(other)
            blobs[f"state of {other.stem}"] = serialized(f, rec)
            f.cleanup()
    own = serialized(fmu, rec)
    if fmu.info.me:
        blobs["a Model Exchange state into a Co-Simulation instance"] = serialized(fmu, rec, ME)
    blobs["one byte short"] = own[:-1]
    blobs["one byte more"] = own + b"\0"
    blobs["the header only"] = own[:24]
    blobs["wrong format version"] = own[:8] + b"\x09" + own[9:]
    _, before = fmu.get_reals(running, fmu.outputs())
    for what, blob in blobs.items():
        slot = C.c_void_p()
        s = fmu.DeSerializeFMUstate(running, blob, len(blob), C.byref(slot))
        msgs = rec.take()
        assert s == ERROR and not slot.value, what
        assert any(m.status >= ERROR and "serialized FMU state rejected" in m.text for m in msgs), (what, msgs)
    # The valid one still works, and nothing changed meanwhile.
    slot = C.c_void_p()
    assert fmu.DeSerializeFMUstate(running, own, len(own), C.byref(slot)) == OK
    assert fmu.FreeFMUstate(running, C.byref(slot)) == OK
    still_usable(fmu, running, 0.01, before)


# --- AUVPlant: physics ----------------------------------------------------------------------

@pytest.fixture()
def plant(dist_dir):
    path = dist_dir / "AUVPlant.fmu"
    assert path.is_file(), f"{path} missing"
    f = Fmu(path)
    yield f
    f.cleanup()


def init_mode(fmu, rec):
    c = fmu.instantiate(rec, b"phys")
    assert fmu.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
    assert fmu.EnterInitializationMode(c) == OK
    return c


@pytest.mark.parametrize("name,value", [
    ("m", NAN), ("m", INF), ("m", 0.0), ("m", -30.5), ("Ixx", 0.0), ("Ixx", -0.2), ("Ixx", NAN),
    ("Izz", -1.0), ("rho", 0.0), ("h", 0.0), ("h", INF), ("h", NAN), ("rtol", 0.0), ("rtol", -1e-6),
    ("rtol", NAN), ("rtol", INF), ("trim_speed", NAN), ("trim_speed", INF), ("x0", NAN), ("psi0", INF),
    ("current.U_c0", NAN), ("current.sigma", -1.0), ("rpm_limit", -1.0), ("fin_limit", INF),
])
def test_physically_impossible_parameters_are_refused_by_name(plant, rec, name, value):
    c = init_mode(plant, rec)
    try:
        s = plant.set_reals(c, [plant.info.by_name(name).vr], [value])
        msgs = rec.take()
        if s == OK:
            # Accepted when set: then it must be refused when the vehicle is built.
            s = plant.ExitInitializationMode(c)
            msgs = rec.take()
        assert s == ERROR, f"{name} = {value} accepted"
        text = " | ".join(m.text for m in msgs if m.status >= ERROR)
        assert name.split(".")[-1] in text, text
        # Still usable: the defaults still initialise and step.
        assert plant.set_reals(c, [plant.info.by_name(name).vr], [float(plant.info.by_name(name).start)]) == OK
        assert plant.ExitInitializationMode(c) <= 1
        assert plant.DoStep(c, 0.0, 0.01, 1) <= 1
        s, y = plant.get_reals(c, plant.outputs())
        assert s == OK and all(math.isfinite(v) for v in y)
    finally:
        plant.FreeInstance(c)


@pytest.mark.parametrize("model", ["AUVPlant", "AUVMission"])
@pytest.mark.parametrize("code", [0, 3, -1, 2**31 - 1])
def test_integrator_code_outside_its_range_is_refused_by_name(dist_dir, rec, model, code):
    """`integrator` is a bounded Integer (1 rk4, 2 dopri5; not an Enumeration, which libcosim
    drops): any other code is an error naming it, the setting is unchanged, and a valid code
    is then accepted, read back and simulated with."""
    f = Fmu(dist_dir / f"{model}.fmu")
    c = init_mode(f, rec)
    try:
        var = f.info.by_name("integrator")
        vr = (C.c_uint * 1)(var.vr)
        expect(rec, f.SetInteger(c, vr, 1, (C.c_int * 1)(code)), ERROR, "integrator")
        got = (C.c_int * 1)()
        assert f.GetInteger(c, vr, 1, got) == OK and got[0] == 1, got[0]
        assert f.SetInteger(c, vr, 1, (C.c_int * 1)(2)) == OK
        assert f.GetInteger(c, vr, 1, got) == OK and got[0] == 2
        assert f.ExitInitializationMode(c) <= 1
        assert f.DoStep(c, 0.0, 0.05, 1) <= 1
        s, y = f.get_reals(c, f.outputs())
        assert s == OK and all(math.isfinite(v) for v in y)
    finally:
        f.FreeInstance(c)
        f.cleanup()


@pytest.mark.parametrize("name", ["current_north", "current_east", "current_down", "delta_r2"])
@pytest.mark.parametrize("value", [NAN, INF, -INF])
def test_non_finite_inputs_are_refused(plant, rec, name, value):
    c = plant.instantiate(rec, b"in")
    try:
        ok, what = plant.well_formed_session(c, CS, steps=1)
        assert ok, what
        _, before = plant.get_reals(c, plant.outputs())
        expect(rec, plant.set_reals(c, [plant.info.by_name(name).vr], [value]), ERROR, name)
        still_usable(plant, c, 0.01, before)
    finally:
        plant.FreeInstance(c)


@pytest.mark.parametrize("params", [
    {"rpm_limit": 1e7, "n_prop": 1e7},                       # a huge propeller command
    {"m": 1e-3, "B": 1e-3 * 9.81, "Ixx": 1e-9, "Iyy": 1e-9, "Izz": 1e-9, "K_pdot": 0.0, "start_at_trim": False,
     "u0": 2.0, "q0": 0.1, "n_prop": 1500.0},  # tiny body, no roll added mass
    {"M_uw": -1e6, "N_uv": 1e6, "p0": 50.0, "q0": 50.0, "r0": 50.0, "start_at_trim": False, "u0": 50.0},
], ids=["huge-propeller", "tiny-mass-inertia", "huge-coefficients"])
def test_numerical_blow_up_is_an_error_naming_the_state_never_nan(plant, rec, params):
    c = init_mode(plant, rec)
    try:
        for name, value in params.items():
            if name == "n_prop":
                continue
            v = plant.info.by_name(name)
            if v.type == "Boolean":
                assert plant.SetBoolean(c, (C.c_uint * 1)(v.vr), 1, (C.c_int * 1)(int(value))) == OK
            else:
                s = plant.set_reals(c, [v.vr], [value])
                assert s == OK, (name, value, [m.text for m in rec.take()])
        s = plant.ExitInitializationMode(c)
        msgs = rec.take()
        if s == ERROR:
            pytest.fail(f"refused before stepping (fine, but then this case tests nothing): {[m.text for m in msgs]}")
        if "n_prop" in params:
            assert plant.set_reals(c, [plant.info.by_name("n_prop").vr], [params["n_prop"]]) == OK
        t, status, msgs = 0.0, OK, []
        for _ in range(2000):
            status = plant.DoStep(c, t, 0.1, 1)
            msgs = rec.take()
            s, y = plant.get_reals(c, plant.outputs())
            assert s == OK and not any(math.isnan(v) for v in y), f"NaN output at t = {t}: {y}"
            if status >= ERROR:
                break
            t += 0.1
        assert status == ERROR, f"no blow-up within {t:.1f} s: pick harsher parameters"
        text = " | ".join(m.text for m in msgs if m.status >= ERROR)
        assert "state" in text, text
        assert any(n in text for n in ["x", "y", "z", "quat", "u_r", "v_r", "w_r", "p", "q", "r"]), text
        # Rolled back: still at t, outputs finite, and the instance recovers with a reset.
        s, y = plant.get_reals(c, plant.outputs())
        assert s == OK and all(math.isfinite(v) for v in y), y
        assert plant.Reset(c) == OK
        ok, what = plant.well_formed_session(c, CS)
        assert ok, what
    finally:
        plant.FreeInstance(c)
