"""Hardening 6: FMU states, handles and loads that no master can break (issue 15).

Each attack runs in a child process (hardening/state_attacks.py) so that a crash or an abort
shows as the child's signal and a hang as its timeout:
- crafted checkpoints: every byte offset of a serialized state overwritten (NaN, zeros, 0xff)
  with the checksum recomputed: refused with fmi2Error and a message, or restored to a state
  that steps without fmi2Fatal and reads finite (before: AUVMission/AUVAutopilot aborted on a
  huge allocation, hung on control_dt = 7.6e-322, returned fmi2Fatal or NaN with fmi2OK);
- the header's times NaN or infinite: refused (before: accepted, Trivial then stepped with
  h = -inf);
- a state freed twice: refused (before: Trivial aborted in free());
- another FMU's instance or state placed before an unreadable page: refused (before: AUVPlant,
  AUVMission, AUVAutopilot read their marker thousands of bytes in and segfaulted).
In this process (ctypes): outputs finite with fmi2OK under huge inputs (before: current_speed =
inf, cross_track_error = -inf with fmi2OK), AUVMission's long-step guard on control instants.
"""

from __future__ import annotations

import ctypes as C
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hardening.fmi2c import CS, ERROR, OK, WARNING, Fmu, Recorder, dist_fmus

CHILD = Path(__file__).parent / "hardening" / "state_attacks.py"


def fmus():
    dist = os.environ.get("AUV_FMU_DIST")
    return dist_fmus(Path(dist)) if dist else []


def run(*args, timeout=240.0):
    try:
        p = subprocess.run([sys.executable, str(CHILD), *map(str, args)], capture_output=True, text=True,
                           timeout=timeout, errors="replace")
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"{args[0]} hung (no exit within {timeout:.0f} s): {e.stdout!r}")
    out = p.stdout + p.stderr[-3000:]
    assert p.returncode == 0, f"{args[0]}: exit {p.returncode}\n{out}"
    print(p.stdout.strip())
    return p.stdout


@pytest.mark.parametrize("fmu", fmus(), ids=lambda p: p.stem)
def test_crafted_checkpoints_are_refused_or_safe(fmu):
    out = run("crafted", fmu)
    assert "refused" in out


@pytest.mark.parametrize("fmu", fmus(), ids=lambda p: p.stem)
def test_header_times_nan_or_infinite_are_refused(fmu):
    run("header", fmu, timeout=60)


@pytest.mark.parametrize("fmu", fmus(), ids=lambda p: p.stem)
def test_state_freed_twice_is_refused(fmu):
    run("double-free", fmu, timeout=60)


@pytest.mark.parametrize("fmu", fmus(), ids=lambda p: p.stem)
def test_foreign_handles_before_unreadable_memory_are_refused(fmu, fmu_path):
    other = fmu_path("AUVPlant" if fmu.stem == "Trivial" else "Trivial")
    run("foreign", fmu, other, timeout=60)


# ---- in this process ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def rec():
    return Recorder()


def started(fmu: Fmu, rec: Recorder, params: dict | None = None):
    c = fmu.instantiate(rec, b"states")
    assert c
    for name, value in (params or {}).items():
        assert fmu.set_reals(c, [fmu.info.by_name(name).vr], [value]) == OK, rec.take()
    assert fmu.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
    assert fmu.EnterInitializationMode(c) <= WARNING
    assert fmu.ExitInitializationMode(c) <= WARNING, [m.text for m in rec.take()]
    return c


def assert_outputs_finite_or_refused(fmu: Fmu, c, rec: Recorder, what: str):
    for v in fmu.info.of("Real"):
        s, (x,) = fmu.get_reals(c, [v.vr])
        msgs = rec.take()
        if s == OK:
            assert math.isfinite(x), f"{what}: {v.name} = {x} with fmi2OK"
        else:
            assert s == ERROR and any(m.status >= ERROR for m in msgs), f"{what}: {v.name} -> {s}"


@pytest.mark.parametrize("name", ["current_east", "current_north", "current_down"])
def test_plant_current_speed_of_a_huge_current_is_finite(fmu_path, rec, name):
    f = Fmu(fmu_path("AUVPlant"))
    try:
        c = started(f, rec)
        assert f.set_reals(c, [f.info.by_name(name).vr], [1e200]) == OK
        s, (speed,) = f.get_reals(c, [f.info.by_name("current_speed").vr])
        assert s == OK and speed == pytest.approx(1e200, rel=1e-12)
        assert_outputs_finite_or_refused(f, c, rec, f"{name} = 1e200")
        s = f.DoStep(c, 0.0, 0.05, 1)
        rec.take()
        assert_outputs_finite_or_refused(f, c, rec, f"{name} = 1e200, after a step ({s})")
        f.FreeInstance(c)
    finally:
        f.cleanup()


@pytest.mark.parametrize("param", ["current.U_c0", "current.mu_mean"])
def test_plant_huge_current_parameters_never_give_inf_with_ok(fmu_path, rec, param):
    f = Fmu(fmu_path("AUVPlant"))
    try:
        c = f.instantiate(rec, b"states")
        v = f.info.by_name(param)
        s = f.set_reals(c, [v.vr], [1e200])
        rec.take()
        if s == OK:  # no max declared: then the outputs must stay finite or be refused
            f.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)
            f.EnterInitializationMode(c)
            if f.ExitInitializationMode(c) <= WARNING:
                f.DoStep(c, 0.0, 0.05, 1)
                rec.take()
                assert_outputs_finite_or_refused(f, c, rec, f"{param} = 1e200")
        f.FreeInstance(c)
    finally:
        f.cleanup()


def test_autopilot_huge_position_never_gives_inf_with_ok(fmu_path, rec):
    f = Fmu(fmu_path("AUVAutopilot"))
    try:
        c = started(f, rec)
        guidance = f.info.by_name("guidance").vr
        assert f.SetInteger(c, (C.c_uint * 1)(guidance), 1, (C.c_int * 1)(2)) in (OK, ERROR)
        rec.take()
        assert f.set_reals(c, [f.info.by_name("x").vr], [1e160]) == OK
        f.DoStep(c, 0.0, 0.05, 1)
        rec.take()
        assert_outputs_finite_or_refused(f, c, rec, "x = 1e160")
        f.FreeInstance(c)
    finally:
        f.cleanup()


def test_mission_long_step_guard_counts_control_instants(fmu_path, rec):
    f = Fmu(fmu_path("AUVMission"))
    try:
        dt = f.info.by_name("control_dt")
        # Control instants finer than the plant's steps (h = 0.05 s, control_dt at its
        # minimum): 1e6 s is 1e8 control instants, though only 2e7 plant steps.
        c = started(f, rec, {"h": 0.05, "control_dt": dt.min})
        t0 = time.perf_counter()
        s = f.DoStep(c, 0.0, 1e6, 1)
        elapsed = time.perf_counter() - t0
        text = " | ".join(m.text for m in rec.take())
        assert s == ERROR, text
        assert "control instants" in text and "limit of 1e7" in text, text
        print(f"refused in {elapsed * 1e3:.1f} ms: {text}")
        # Still usable: a normal step goes on from t = 0.
        assert f.DoStep(c, 0.0, 0.05, 1) <= WARNING
        f.FreeInstance(c)
    finally:
        f.cleanup()
