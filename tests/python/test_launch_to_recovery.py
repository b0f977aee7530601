"""Missions from launch to recovery (issue 11, model note 12) as masters run them: AUVMission
with mission_profile = 2, and the SSP system from its defaults (AUVPlant starts floating,
AUVAutopilot flies the whole profile) in fmpy's simulate_ssp, each at two communication steps.
Both start floating at rest at the surface, dive, survey, climb and end floating at rest
where Archimedes puts the hull (0.0872 m, tests/free_surface.rs), never above the sea, with
mission_complete set on surfacing."""

from __future__ import annotations

import types

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp

from plant_master import Plant

FLOAT_DEPTH_M = 0.08718  # tests/free_surface.rs: the float equilibrium at rest
W_OVER_B = 30.5 * 9.81 / (30.5 * 9.81 + 3.336166)  # the floating hull's immersed fraction
SHORT = {"lawnmower.legs": 2, "lawnmower.leg_length": 100.0, "lawnmower.depth": 10.0}


def check_profile(t, z, immersed, complete, label):
    """Starts afloat, reaches the survey depth, is complete only once back at the surface,
    ends afloat at rest; the hull never more out of the water than floating leaves it (where
    the immersed fraction is not recorded: the CB never more than 1 cm above its float
    depth, i.e. at most 1.8 cm of the 19.1 cm hull above water)."""
    assert abs(z[0] - FLOAT_DEPTH_M) < 1e-4, (label, z[0])
    assert abs(z.max() - 10.0) < 0.2, (label, z.max())
    k = int(np.argmax(complete))
    assert complete[k] and not complete[:k].any(), label
    assert t[k] > 150.0 and z[:k][t[:k] > t[k] - 30.0].min() < 1.0, (label, t[k])
    if immersed is not None:
        assert immersed.min() > W_OVER_B - 0.01, (label, immersed.min())
    assert z.min() > FLOAT_DEPTH_M - 0.01, (label, z.min())
    assert abs(z[-1] - FLOAT_DEPTH_M) < 2e-3, (label, z[-1])
    assert complete[-1]
    return t[k]


@pytest.mark.parametrize("comm_step", [0.5, 2.0])
def test_mission_fmu_flies_from_the_surface_back_to_the_surface(fmu_path, comm_step):
    m = Plant(fmu_path("AUVMission"), instance_name="mission")
    try:
        assert m.vars["mission_profile"].start == "1"  # the paper's survey by default
        m.initialize({"mission_profile": 2, **SHORT})
        assert m.fmu.getInteger([m.vr("mission_profile")]) == [2]
        rows = []
        while m.time < 500.0 - 1e-9:
            z, frac, u_r = m.get("z", "immersed_fraction", "u_r")
            rows.append((m.time, z, frac, u_r, m.fmu.getBoolean([m.vr("mission_complete")])[0]))
            m.step(comm_step)
        t, z, frac, u_r, done = (np.array(c) for c in zip(*rows))
        at = check_profile(t, z, frac, done.astype(bool), f"AUVMission {comm_step} s")
        print(f"AUVMission at {comm_step} s: complete at {at:.1f} s, end z {z[-1]:.5f} m, u_r {u_r[-1]:.3f} m/s")
        assert abs(u_r[-1]) < 0.2
        assert m.fmu.getBoolean([m.vr("surfaced")])[0]
    finally:
        m.close()


@pytest.mark.parametrize("h", [0.05, 0.1])
def test_ssp_defaults_fly_from_the_surface_back_to_the_surface(dist_dir, h):
    # fmpy's simulate_ssp ignores the SSD's parameter bindings; the survey is shortened
    # through its parameter_set (everything else is the shipped default).
    ps = types.SimpleNamespace(parameters=[types.SimpleNamespace(name=f"autopilot.{k}", value=v)
                                           for k, v in SHORT.items()])
    res = simulate_ssp(str(dist_dir / "AUVSystem.ssp"), stop_time=450.0, step_size=h, parameter_set=ps)
    t, z = res["time"], res["plant.z"]
    # simulate_ssp records the connectors only (immersed_fraction is none).
    at = check_profile(t, z, None, res["autopilot.mission_complete"].astype(bool), f"SSP {h} s")
    phi = np.degrees(np.abs(res["plant.phi"]))
    print(f"SSP at {h} s: complete at {at:.1f} s, end z {z[-1]:.5f} m, max |phi| {phi.max():.2f} deg")
    assert phi.max() < 5.0
    assert np.abs(res["plant.u_r"][-1]) < 0.2
