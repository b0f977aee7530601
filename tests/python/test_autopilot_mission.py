"""AUVAutopilot.fmu and AUVMission.fmu as a master sees them.

Timing of the autopilot (see fmus/autopilot/src/table.rs): fmi2DoStep(t, h) runs
the control law once on the inputs set before the call (the plant outputs at t) with sample
time h; the commands are its outputs after the call, meant for [t, t + h]. Outputs never
depend on same-instant inputs (no direct feedthrough).

- Gauss-Seidel master (autopilot stepped first, its fresh outputs fed to the plant before the
  plant's step over the same interval): the loop of run_mission/AUVMission exactly, so the
  positions agree to round-off (asserted <= 1e-9 m over the whole survey).
- Jacobi master (plain exchange at communication points, both stepped on the values read at
  t): the plant receives c_{k-1} instead of c_k over [t_k, t_k+1], one sample of transport
  delay. The autopilot is designed for it (docs/autopilot-design.md): the coupled loop must
  hold issue 9's bounds (roll <= 1 deg on the straight legs, fin-rate RMS <= 2 deg/s, RMSE
  within 2x AUVMission's at the same step, depth within 0.1 m) at every supported step and in
  both Gauss-Seidel orders too (tests/python/coupled.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from plant_master import Plant

import coupled
from coupled import CMD, MEAS
DT = 0.05
FMI2_ERROR = 3
PAPER_NOMINAL = {"conventional": 0.504, "smc": 1.614}
PAPER_COMBINED = {"conventional": 3.694, "smc": 1.632}
CONTROLLER = {"conventional": 1, "smc": 2}


@pytest.fixture(scope="module")
def fmus(fmu_path):
    return {name: fmu_path(name) for name in ["AUVPlant", "AUVAutopilot", "AUVMission"]}


@pytest.mark.parametrize("name", ["AUVAutopilot", "AUVMission"])
def test_validates_clean(fmus, name):
    assert validate_fmu(str(fmus[name])) == []


def run_mission_fmu(path, parameters=None, h=10.0, limit=1200.0):
    """Runs AUVMission until mission_complete; returns (time, rmse, outputs dict)."""
    m = Plant(path, instance_name="mission")
    try:
        m.initialize(parameters or {})
        done = m.vr("mission_complete")
        while not m.fmu.getBoolean([done])[0] and m.time < limit:
            m.step(h)
        names = ["cross_track_rmse", "cross_track_max", "energy", "max_depth_error", "z"]
        out = dict(zip(names, m.get(*names)))
        return m.time, out["cross_track_rmse"], out, m.fmu.getBoolean([done])[0]
    finally:
        m.close()


def mission_track(path, n):
    m = Plant(path, instance_name="mission")
    m.initialize()
    rows = []
    for k in range(n):
        rows.append(m.get("x", "y", "z"))
        m.fmu.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
    rows.append(m.get("x", "y", "z"))
    m.close()
    return np.array(rows)


def coupled_track(fmus, n, order):
    """Plant + autopilot in a plain master loop at DT. Rows: x y z, mean stern, mean rudder
    (the commands the plant receives over the step), the autopilot's cross-track error and
    mission_complete after its step."""
    p = Plant(fmus["AUVPlant"], instance_name="plant")
    a = Plant(fmus["AUVAutopilot"], instance_name="autopilot")
    p.initialize({"z0": 60.0})  # AUVMission starts at the survey depth
    a.initialize({"mission_profile": 1})  # and flies the survey (AUVAutopilot's default: launch to recovery)
    pm, am = [p.vr(x) for x in MEAS], [a.vr(x) for x in MEAS]
    pc, ac = [p.vr(x) for x in CMD], [a.vr(x) for x in CMD]
    ct, done = a.vr("cross_track_error"), a.vr("mission_complete")
    rows, errors, complete_at = [], [], None
    try:
        for k in range(n):
            t = k * DT
            y = p.fmu.getReal(pm)
            held = a.fmu.getReal(ac)  # the commands computed at the previous step
            a.fmu.setReal(am, y)
            if order == "gauss-seidel":
                a.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
                c = a.fmu.getReal(ac)
            else:
                c = held
                a.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
            p.fmu.setReal(pc, c)
            p.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
            rows.append(list(y[:3]) + [(c[1] + c[2]) / 2, (c[3] + c[4]) / 2])
            if complete_at is None:
                if a.fmu.getBoolean([done])[0]:
                    complete_at = t
                else:
                    errors.append(a.fmu.getReal([ct])[0])
        rows.append(list(p.fmu.getReal(pm)[:3]) + [np.nan, np.nan])
    finally:
        p.close()
        a.close()
    rmse = math.sqrt(np.mean(np.square(errors)))
    return np.array(rows), rmse, complete_at


@pytest.fixture(scope="module")
def survey_runs(fmus):
    n = int(round(780.0 / DT))  # the survey ends at ~775.6 s
    mission = mission_track(fmus["AUVMission"], n)
    _, mission_rmse, _, _ = run_mission_fmu(fmus["AUVMission"])
    return n, mission, mission_rmse


def test_gauss_seidel_coupling_is_the_mission_loop(fmus, survey_runs):
    n, mission, mission_rmse = survey_runs
    rows, rmse, complete_at = coupled_track(fmus, n, "gauss-seidel")
    worst = float(np.abs(rows[:, :3] - mission).max())
    assert worst <= 1e-9, f"Gauss-Seidel plant + autopilot differ from AUVMission by {worst:.3e} m"
    assert complete_at == pytest.approx(775.6, abs=1.0)
    assert rmse == pytest.approx(mission_rmse, abs=1e-9)


# Issue 9: the coupled loop holds at every supported communication step, in every order.
# Jacobi at all four steps, Gauss-Seidel in both orders at the two coarsest (where a delay
# or an ordering effect would show first).
COUPLED_CASES = [(h, "jacobi") for h in [0.01, 0.02, 0.05, 0.1]] + [
    (h, order) for h in [0.05, 0.1] for order in ["autopilot-first", "plant-first"]
]


@pytest.mark.parametrize("controller", ["conventional", "smc"])
@pytest.mark.parametrize("h,order", COUPLED_CASES)
def test_coupled_loop_holds(fmus, h, order, controller):
    """From a trim at depth: roll, fin activity, track and depth over a two-leg survey."""
    r, complete_at = coupled.run_coupled(fmus, h, controller, order)
    assert complete_at is not None, "the survey was not completed"
    m = coupled.metrics(r, h)
    coupled.check(m, coupled.mission_reference(fmus, h, controller), f"own {order} h={h} {controller}")


def test_steps_above_the_supported_maximum_are_refused_by_name(fmus):
    a = Plant(fmus["AUVAutopilot"], instance_name="autopilot")
    try:
        a.initialize()
        with pytest.raises(FMICallException):
            a.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.2)
        assert any("0.1 s" in m for m in a.texts()), a.texts()
        # The instance stays usable at a supported step.
        a.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
    finally:
        a.close()


@pytest.mark.parametrize("controller", ["conventional", "smc"])
def test_nominal_lawnmower_meets_the_papers_rmse(fmus, controller):
    """AUVMission's RMSE equals run_mission's to 1e-9: fmus/mission/tests/against_run_mission.rs."""
    t, rmse, out, complete = run_mission_fmu(fmus["AUVMission"], {"controller": CONTROLLER[controller]})
    assert complete and 770.0 <= t <= 800.0, t
    assert 0.0 < rmse <= PAPER_NOMINAL[controller]
    assert out["max_depth_error"] < 1.0 and out["energy"] > 0.0


@pytest.mark.parametrize("controller", ["conventional", "smc"])
def test_combined_case_meets_the_papers_rmse(fmus, controller):
    """MODEL.md 11: x_g = 8 mm, X_uu * 1.5, 0.1 m/s current from 20 deg: plain parameter sets."""
    probe = Plant(fmus["AUVMission"], instance_name="probe")
    x_uu = probe.vars["X_uu"].start
    probe.close()
    params = {"controller": CONTROLLER[controller], "x_g": 0.008, "X_uu": float(x_uu) * 1.5,
              "current.U_c0": 0.1, "current.beta_c": math.radians(20)}
    t, rmse, out, complete = run_mission_fmu(fmus["AUVMission"], params)
    assert complete, f"not complete at {t} s"
    assert 0.0 < rmse <= PAPER_COMBINED[controller]


def expect_error(instance, call, needle):
    with pytest.raises(FMICallException):
        call()
    last = instance.messages[-1]
    assert last.status >= FMI2_ERROR and needle in last.text, instance.texts()[-3:]


@pytest.mark.parametrize("name", ["AUVAutopilot", "AUVMission"])
def test_bad_input_is_an_error_with_a_message(fmus, name):
    f = Plant(fmus[name], instance_name="bad")
    try:
        f.initialize()
        expect_error(f, lambda: f.fmu.getReal([987654]), "987654")
        expect_error(f, lambda: f.fmu.setReal([987654], [1.0]), "987654")
        if name == "AUVAutopilot":
            for ref in ["z_ref", "psi_ref", "u_ref"]:
                expect_error(f, lambda: f.set(**{ref: float("nan")}), ref)
            expect_error(f, lambda: f.set(u_ref=0.0), "u_ref")
            f.set(**dict(zip(MEAS, [0, 0, 60, 0, 0, 0, 2.05, 0, 0, 2.05, 0, 0, 0, 2.05])))
        f.step(DT)
        values = f.get(*CMD, "cross_track_error")
        assert all(math.isfinite(v) for v in values)
    finally:
        f.close()

    f = Plant(fmus[name], instance_name="bad-parameters")
    try:
        f.fmu.setupExperiment(startTime=0.0)
        f.fmu.enterInitializationMode()
        expect_error(f, lambda: f.set_parameters({"controller": 7}), "controller")
        expect_error(f, lambda: f.set_parameters({"lawnmower.legs": 0}), "lawnmower.legs")
        expect_error(f, lambda: f.set_parameters({"gains.fin_limit": -1.0}), "gains.fin_limit")
        f.fmu.exitInitializationMode()
    finally:
        f.close()


def test_autopilot_state_round_trips(fmus):
    a = Plant(fmus["AUVAutopilot"], instance_name="state")
    try:
        a.initialize()
        a.set(**dict(zip(MEAS, [0, 0.5, 58, 0, 0.01, 0.02, 2.05, 0, 0, 2.05, 0, 0, 0, 2.05])))
        for _ in range(10):
            a.step(DT)
        blob = a.fmu.serializeFMUstate(a.fmu.getFMUstate())
        t = a.time
        for _ in range(10):
            a.step(DT)
        after = a.get(*CMD, "theta_ref", "psi_cmd")
        a.fmu.setFMUstate(a.fmu.deSerializeFMUstate(blob))
        a.time = t
        for _ in range(10):
            a.step(DT)
        assert a.get(*CMD, "theta_ref", "psi_cmd") == after
        with pytest.raises(FMICallException):
            a.fmu.deSerializeFMUstate(bytes(blob)[: len(blob) // 2])
    finally:
        a.close()
