"""AUVPlant.fmu as a master sees it: validation, both interfaces, agreement with the Rust
library, communication-step independence, FMU state, independence of instances, bad input."""

from __future__ import annotations

import csv
import math
import random
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from plant_master import Plant, run_rudder_step

REPO = Path(__file__).resolve().parents[2]
POSE = ["x", "y", "z", "phi", "theta", "psi"]
ALL_OUT = POSE + ["u", "v", "w", "u_r", "v_r", "w_r", "p", "q", "r"]
FMI2_ERROR = 3
# A start at depth: the 4 kn trim in deep water (free surface on by default, model note 12;
# nothing of it acts below 0.73 m), where the CLI's trimmed runs start too.
DEEP = {"z0": 50.0}


@pytest.fixture()
def plant_fmu(fmu_path):
    return fmu_path("AUVPlant")


@pytest.fixture()
def plant(plant_fmu):
    p = Plant(plant_fmu)
    yield p
    p.close()


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `auv-fmu` command of the same sources (the Rust library's own runner)."""
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "auv-fmu"], cwd=REPO, check=True)
    return REPO / "target" / "release" / "auv-fmu"


def test_validates_clean(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_default_experiment_simulates(plant_fmu, fmi_type):
    result = simulate_fmu(str(plant_fmu), fmi_type=fmi_type)
    assert result["time"][-1] == pytest.approx(10.0)
    for name in ALL_OUT:
        assert np.all(np.isfinite(result[name])), name
    # Default: at rest floating at the surface (start_floating, model note 12) with the propeller
    # stopped and the fins neutral: it stays afloat where it is, at the float draft (0.0872 m,
    # tests/free_surface.rs), never above the sea, no transient.
    for name in ["u_r", "v_r", "w_r", "p", "q", "r", "x", "y", "phi"]:
        assert np.abs(result[name]).max() <= 1e-9, name
    assert np.all(np.abs(result["z"] - 0.08718) <= 5e-5)
    assert np.all(np.abs(result["theta"] + 0.00433) <= 5e-5)
    assert np.all(result["surfaced"])


def test_default_start_at_depth_is_the_trim_when_z0_is_set(plant):
    """Setting z0 asks for a start at depth: the 4 kn trim there (start_at_trim), as before the
    surface existed; the floating start reports itself off."""
    plant.initialize(DEEP)
    assert plant.fmu.getBoolean([plant.vr("start_floating")]) == [False]
    u_r, z, frac = plant.get("u_r", "z", "immersed_fraction")
    assert u_r == pytest.approx(2.0576, abs=1e-3) and z == 50.0 and frac == 1.0


def test_stern_step_equals_the_library_run(plant, cli, tmp_path):
    out = tmp_path / "lib.csv"
    subprocess.run(
        [str(cli), "simulate", "--from-trim", "--knots", "4", "--duration", "20", "--stern", "5", "--at", "5",
         "--dt", "0.1", "--depth", str(DEEP["z0"]), "--out", str(out)],
        check=True,
    )
    with out.open() as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    col = {h.split(" ")[0]: i for i, h in enumerate(header)}

    plant.initialize(DEEP)
    base = plant.feed_trim()
    worst = 0.0
    for k in range(200):
        t = k * 0.1
        if t >= 5.0:
            plant.set(delta_s1=base["delta_s1"] + math.radians(5), delta_s2=base["delta_s2"] + math.radians(5))
        plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.1)
        got = plant.get(*ALL_OUT)
        want = [data[k + 1, col[n]] for n in ALL_OUT]
        worst = max(worst, max(abs(a - b) for a, b in zip(got, want)))
    assert worst <= 1e-12, f"FMU and library differ by {worst:.3e}"


def test_model_exchange_with_cvode_agrees_with_cosimulation(plant_fmu, plant):
    """60 s rudder step (+5 deg at 5 s) from trim: ME (CVode, rtol 1e-10) vs CS (dopri5, rtol 1e-10)."""
    plant.initialize({"integrator": 2, "rtol": 1e-10, "h": 0.1, **DEEP})
    n, ds, dr = plant.get("trim.n_prop", "trim.delta_s", "trim.delta_r")
    cs = run_rudder_step(plant, [0.1] * 600, POSE)

    step = dr + math.radians(5)
    names = ["n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2"]
    signal = np.array(
        [(0.0, n, ds, ds, dr, dr), (5.0, n, ds, ds, dr, dr), (5.0, n, ds, ds, step, step), (60.0, n, ds, ds, step, step)],
        dtype=[("time", float)] + [(k, float) for k in names],
    )
    me = simulate_fmu(str(plant_fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                      output_interval=0.1, stop_time=60.0, input=signal, output=POSE, start_values=DEEP)
    cs_t = np.array([t for t, _ in cs])
    cs_xyz = np.array([v[:3] for _, v in cs])
    worst = 0.0
    for i, name in enumerate(["x", "y", "z"]):
        me_on_cs = np.interp(cs_t, me["time"], me[name])
        worst = max(worst, float(np.max(np.abs(me_on_cs - cs_xyz[:, i]))))
    assert worst <= 1e-6, f"ME and CS positions differ by {worst:.3e} m"
    # The turn really happened (a comparison of two vehicles going straight proves little).
    assert abs(cs[-1][1][5]) > 0.5


@pytest.mark.parametrize("name", ["0.01", "0.1", "1.0", "irregular"])
def test_communication_steps_do_not_change_the_trajectory(plant_fmu, name):
    """Rudder step from t = 0, 10 s: any communication grid gives the internal-step run's numbers."""
    if name == "irregular":
        rng = random.Random(2151)
        steps, total = [], 0
        while total < 1000:  # multiples of the internal step h = 0.01 s, in hundredths
            k = min(rng.choice([1, 3, 7, 20, 33, 50, 125]), 1000 - total)
            steps.append(k * 0.01)
            total += k
    else:
        h = float(name)
        steps = [h] * int(round(10.0 / h))
    runs = []
    for comm in ([0.01] * 1000, steps):
        p = Plant(plant_fmu)
        p.initialize(DEEP)
        rows = run_rudder_step(p, comm, POSE, step_at=0.0)
        runs.append({round(t, 6): v for t, v in rows})
        p.close()
    reference, other = runs
    common = [t for t in other if t in reference]
    assert 10.0 in common
    worst = max(max(abs(a - b) for a, b in zip(reference[t], other[t])) for t in common)
    assert worst <= 1e-9, f"comm step {name}: differs by {worst:.3e}"


def test_fmu_state_round_trips_bit_for_bit(plant):
    plant.initialize(DEEP)
    plant.feed_trim(rudder_step=math.radians(3))
    for _ in range(50):
        plant.step(0.1)
    saved = plant.fmu.getFMUstate()
    blob = plant.fmu.serializeFMUstate(saved)
    t_saved = plant.time
    for _ in range(50):
        plant.step(0.1)
    uninterrupted = plant.get(*ALL_OUT)

    plant.fmu.setFMUstate(saved)
    plant.time = t_saved
    for _ in range(50):
        plant.step(0.1)
    assert plant.get(*ALL_OUT) == uninterrupted

    restored = plant.fmu.deSerializeFMUstate(blob)
    plant.fmu.setFMUstate(restored)
    plant.time = t_saved
    for _ in range(50):
        plant.step(0.1)
    assert plant.get(*ALL_OUT) == uninterrupted
    plant.fmu.freeFMUstate(saved)
    plant.fmu.freeFMUstate(restored)


def test_garbage_state_bytes_are_rejected_and_the_instance_still_works(plant):
    plant.initialize(DEEP)
    plant.feed_trim()
    plant.step(0.1)
    blob = bytes(plant.fmu.serializeFMUstate(plant.fmu.getFMUstate()))
    before = plant.get(*ALL_OUT)
    for bad in [b"", b"not an FMU state", blob[: len(blob) // 2], bytes(b ^ 0x5A for b in blob)]:
        with pytest.raises(FMICallException):
            plant.fmu.deSerializeFMUstate(bad)
        assert plant.messages[-1].status >= FMI2_ERROR
    assert plant.get(*ALL_OUT) == before
    plant.step(0.1)
    assert all(math.isfinite(v) for v in plant.get(*ALL_OUT))


def test_two_instances_are_independent_and_reset_starts_fresh(plant_fmu):
    a, b = Plant(plant_fmu, instance_name="a"), Plant(plant_fmu, instance_name="b")
    try:
        a.initialize(DEEP)
        b.initialize({"x0": 100.0, "psi0": 1.0, **DEEP})
        a.feed_trim()
        b.feed_trim(rudder_step=math.radians(10))
        solo = Plant(plant_fmu, instance_name="solo")
        solo.initialize(DEEP)
        solo.feed_trim()
        for _ in range(30):
            a.step(0.1)
            b.step(0.1)
            solo.step(0.1)
        assert a.get(*ALL_OUT) == solo.get(*ALL_OUT)
        assert b.get("x")[0] > 100.0
        solo.close()

        a.fmu.reset()
        a.initialize(DEEP)
        fresh = Plant(plant_fmu, instance_name="fresh")
        fresh.initialize(DEEP)
        assert a.get(*ALL_OUT) == fresh.get(*ALL_OUT)
        fresh.close()
    finally:
        a.close()
        b.close()


def test_start_at_trim_fed_its_trim_outputs_holds_the_trim(plant):
    plant.initialize(DEEP)
    start = plant.get(*ALL_OUT)
    plant.feed_trim()
    for _ in range(500):
        plant.step(0.01)
        now = plant.get(*ALL_OUT)
        for name, a, b in zip(ALL_OUT, now, start):
            if name not in ("x", "y"):
                assert abs(a - b) <= 1e-8, f"{name} drifted {a - b:.3e} at t = {plant.time:.2f} s"
    assert plant.get("x")[0] == pytest.approx(5 * 2.0577, rel=1e-3)


def test_clamped_fin_command_is_a_warning_logged_once(plant):
    plant.initialize(DEEP)
    plant.set(delta_r1=math.radians(40))
    plant.step(0.1)
    plant.step(0.1)
    warnings = [m for m in plant.messages if "fin_limit" in m.text]
    assert len(warnings) == 1 and warnings[0].status == 1


def test_a_command_clamped_after_steps_within_the_limits_is_still_reported(plant):
    # The clamp check runs again only after a command or a limit is set: a command set
    # beyond the limit after steps within it must still be reported, once per kind.
    plant.initialize(DEEP)
    plant.feed_trim()
    for _ in range(3):
        plant.step(0.1)
    assert not [m for m in plant.messages if "limit" in m.text]
    plant.set(delta_r1=math.radians(40))
    plant.step(0.1)
    plant.set(n_prop=5000.0)
    plant.step(0.1)
    plant.step(0.1)
    fins = [m for m in plant.messages if "fin_limit" in m.text]
    rpm = [m for m in plant.messages if "rpm_limit" in m.text]
    assert len(fins) == 1 and len(rpm) == 1 and fins[0].status == rpm[0].status == 1


def test_an_input_set_between_two_reads_shows_in_the_second(plant):
    # At rest and level the body axes are the NED axes: the velocity over ground is the
    # current itself, read right after it is set (no step between).
    plant.initialize({"start_floating": False, "start_at_trim": False, "z0": 30.0})
    assert plant.get("u", "v", "w") == [0.0, 0.0, 0.0]
    plant.set(current_north=0.3)
    assert plant.get("u", "v", "w") == [0.3, 0.0, 0.0]
    plant.set(current_east=-0.2, current_down=0.1)
    assert plant.get("u", "v", "w", "u_r") == [0.3, -0.2, 0.1, 0.0]


def expect_error(plant: Plant, call, *fragments: str):
    count = len(plant.messages)
    with pytest.raises(FMICallException) as info:
        call()
    assert info.value.status == FMI2_ERROR
    new = " | ".join(plant.texts()[count:])
    for fragment in fragments:
        assert fragment in new, f"{fragment!r} not in {new!r}"


def test_bad_input_gets_an_error_with_a_message_and_the_instance_stays_usable(plant):
    plant.initialize(DEEP)
    plant.feed_trim()
    plant.step(0.1)
    before = plant.get(*ALL_OUT)
    expect_error(plant, lambda: plant.fmu.setReal([999999], [1.0]), "999999")
    expect_error(plant, lambda: plant.fmu.getReal([123456]), "123456")
    expect_error(plant, lambda: plant.set(n_prop=float("nan")), "n_prop", "finite")
    expect_error(plant, lambda: plant.set(delta_s1=float("inf")), "delta_s1")
    expect_error(plant, lambda: plant.set(m=40.0), "m")
    expect_error(plant, lambda: plant.fmu.doStep(currentCommunicationPoint=plant.time, communicationStepSize=-0.1))
    expect_error(plant, lambda: plant.fmu.doStep(currentCommunicationPoint=plant.time + 1.0, communicationStepSize=0.1))
    # A step that would take hours of internal steps is refused instead of hanging the master.
    expect_error(plant, lambda: plant.fmu.doStep(currentCommunicationPoint=plant.time, communicationStepSize=1e12),
                 "internal steps")
    expect_error(plant, lambda: plant.fmu.exitInitializationMode(), "illegal call sequence")
    assert plant.get(*ALL_OUT) == before
    plant.step(0.1)
    assert all(math.isfinite(v) for v in plant.get(*ALL_OUT))


def test_invalid_parameters_are_rejected_by_name_during_initialisation(plant_fmu):
    p = Plant(plant_fmu)
    try:
        p.fmu.setupExperiment(startTime=0.0)
        p.fmu.enterInitializationMode()
        p.set(**DEEP)  # the trim start, so that an infeasible trim_speed is an error
        expect_error(p, lambda: p.set(Z_wdot=40.0), "Z_wdot")
        expect_error(p, lambda: p.set(h=-0.01), "h")
        expect_error(p, lambda: p.set(Iyy=float("nan")), "Iyy")
        p.set(trim_speed=10.0)  # infeasible: beyond rpm_limit
        expect_error(p, lambda: p.fmu.exitInitializationMode(), "rpm_limit")
        p.set(trim_speed=2.0)
        p.fmu.exitInitializationMode()
        p.step(0.1)
    finally:
        p.close()


def test_directional_derivatives_match_the_kinematics(plant_fmu):
    """ME Jacobian entries with analytic values: d der(x)/d u_r = cos(psi) cos(theta),
    d der(z)/d w_r = cos(theta) cos(phi), d der(z)/d u_r = -sin(theta)."""
    p = Plant(plant_fmu, fmi_type="ModelExchange")
    try:
        p.initialize({"psi0": 0.7, **DEEP})
        p.fmu.enterContinuousTimeMode()
        phi, theta, psi = p.get("phi", "theta", "psi")
        der = [p.vr(n) for n in ("der(x)", "der(z)")]
        d_ur = p.fmu.getDirectionalDerivative(der, [p.vr("u_r")], [1.0])
        d_wr = p.fmu.getDirectionalDerivative(der, [p.vr("w_r")], [1.0])
        assert d_ur[0] == pytest.approx(math.cos(psi) * math.cos(theta), abs=1e-8)
        assert d_ur[1] == pytest.approx(-math.sin(theta), abs=1e-8)
        assert d_wr[1] == pytest.approx(math.cos(theta) * math.cos(phi), abs=1e-8)
        # Linear in the seed: twice the seed, twice the answer.
        d2 = p.fmu.getDirectionalDerivative(der, [p.vr("u_r")], [2.0])
        assert d2[0] == pytest.approx(2 * d_ur[0], rel=1e-6)
    finally:
        p.close()
