"""AUVAutopilot: a control step that fails part-way leaves the instance at the communication
point. With the lawnmower guidance the path follower moves before the loop design refuses a
sample time below its range, so the failed call has changed the controller when it is put back.
Checked against a twin instance that never saw the failed call: the same serialised state, and
the same commands after the next good step."""

import shutil

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

# Below the loop design's smallest sample time (control::sampled, 0.001 s): refused in the
# control law, after the guidance has run.
TOO_SHORT_S = 1e-6
STEP_S = 0.05


@pytest.fixture(scope="module")
def autopilot(fmu_path):
    path = fmu_path("AUVAutopilot")
    md = read_model_description(str(path))
    unzipped = extract(str(path))
    yield md, unzipped
    shutil.rmtree(unzipped, ignore_errors=True)


def started(md, unzipped, name):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    # Deep, at survey speed, a little off the first leg: every loop and the guidance work.
    s.setReal([vr[n] for n in ("z", "u", "u_r", "speed", "y", "psi")], [30.0, 1.5, 1.5, 1.5, 2.0, 0.05])
    return s, vr


def test_a_step_refused_in_the_control_law_changes_nothing(autopilot):
    md, unzipped = autopilot
    commands = [v.valueReference for v in md.modelVariables
                if v.causality == "output" and v.type == "Real"]
    a, vr = started(md, unzipped, "failing")
    b, _ = started(md, unzipped, "twin")
    try:
        t = 0.0
        for _ in range(3):
            a.doStep(t, STEP_S)
            b.doStep(t, STEP_S)
            t += STEP_S
        # The vehicle moves on along the leg: the follower has new work at the next call.
        for s in (a, b):
            s.setReal([vr["x"]], [40.0])
        with pytest.raises(FMICallException):
            a.doStep(t, TOO_SHORT_S)
        assert a.serializeFMUstate(a.getFMUstate()) == b.serializeFMUstate(b.getFMUstate())
        a.doStep(t, STEP_S)
        b.doStep(t, STEP_S)
        assert a.getReal(commands) == b.getReal(commands)
    finally:
        for s in (a, b):
            s.terminate()
            s.freeInstance()
