"""AUVAutopilot: a control step that fails part-way leaves the instance at the communication
point. With the lawnmower guidance the path follower moves before the loop design refuses a
sample time below its range, so the failed call has changed the controller when it is put back.
Checked against a twin instance that never saw the failed call: the same serialised state, and
the same commands after the next good step."""

import pytest
from fmpy.fmi1 import FMICallException

from plant_master import Plant

# Below the loop design's smallest sample time (control::sampled, 0.001 s): refused in the
# control law, after the guidance has run.
TOO_SHORT_S = 1e-6
STEP_S = 0.05


def started(path, name):
    # plant_master's instance records the messages (fmpy's logger proxy keeps one logger per
    # process: the latest instance's, alive for the test).
    ap = Plant(path, instance_name=name)
    ap.initialize()
    # Deep, at survey speed, a little off the first leg: every loop and the guidance work.
    ap.set(z=30.0, u=1.5, u_r=1.5, speed=1.5, y=2.0, psi=0.05)
    return ap


def state(ap):
    return ap.fmu.serializeFMUstate(ap.fmu.getFMUstate())


def test_a_step_refused_in_the_control_law_changes_nothing(fmu_path):
    path = fmu_path("AUVAutopilot")
    a = started(path, "failing")
    b = started(path, "twin")
    commands = [v.name for v in a.md.modelVariables if v.causality == "output" and v.type == "Real"]
    try:
        for _ in range(3):
            a.step(STEP_S)
            b.step(STEP_S)
        # The vehicle moves on along the leg: the follower has new work at the next call.
        a.set(x=40.0)
        b.set(x=40.0)
        with pytest.raises(FMICallException):
            a.fmu.doStep(currentCommunicationPoint=a.time, communicationStepSize=TOO_SHORT_S)
        assert any("smallest sample time" in t for t in a.texts() + b.texts())
        assert state(a) == state(b)
        a.step(STEP_S)
        b.step(STEP_S)
        assert a.get(*commands) == b.get(*commands)
    finally:
        a.close()
        b.close()
