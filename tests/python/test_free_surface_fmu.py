"""The free surface and the seabed of AUVPlant (MODEL.md 12) as a master sees them: the float
draft from Archimedes, the outputs immersed_fraction, surfaced and altitude, and the
depth_rating and seabed warnings, each logged once."""

from __future__ import annotations

import pytest

from plant_master import Plant

M, G = 30.5, 9.81
W = M * G
B = W + 3.336166  # MODEL.md 2
WARNING = 1


@pytest.fixture()
def plant(fmu_path):
    p = Plant(fmu_path("AUVPlant"))
    yield p
    p.close()


def flag(p: Plant, name: str) -> bool:
    return bool(p.fmu.getBoolean([p.vr(name)])[0])


def run(p: Plant, seconds: float, h: float = 0.1) -> None:
    for _ in range(round(seconds / h)):
        p.step(h)


def test_deep_defaults_report_a_submerged_hull_and_no_seabed(plant):
    plant.initialize({"z0": 20.0})
    run(plant, 1.0)
    assert plant.get("immersed_fraction", "altitude") == [1.0, -1.0]
    assert not flag(plant, "surfaced")


def test_released_at_the_surface_it_floats_at_the_archimedes_draft(plant):
    plant.initialize({"free_surface": 1.0, "start_at_trim": False, "z0": 0.0})
    run(plant, 300.0)
    z, frac = plant.get("z", "immersed_fraction")
    # Weight = B V_sub / V_hull: the fraction W / B; the level Myring hull then floats with its
    # axis 0.0874 m deep (tests/free_surface.rs computes it from the hull profile).
    assert frac == pytest.approx(W / B, abs=2e-3)
    assert z == pytest.approx(0.0874, abs=0.01)
    assert flag(plant, "surfaced")
    assert not any("depth_rating" in t for t in plant.texts())


def test_depth_rating_is_a_warning_once(plant):
    plant.initialize({"depth_rating": 5.0, "z0": 6.0})
    run(plant, 0.1)
    warnings = [m for m in plant.messages if "depth_rating" in m.text]
    assert len(warnings) == 1 and warnings[0].status == WARNING
    run(plant, 2.0)
    assert [m.text for m in plant.messages if "depth_rating" in m.text] == [warnings[0].text]


def test_a_heavy_vehicle_rests_on_the_seabed_with_one_warning(plant):
    plant.initialize({"B": W - 20.0, "water_depth": 10.0, "start_at_trim": False, "z0": 9.0})
    lowest = []
    for _ in range(1200):
        run(plant, 0.1)
        lowest.append(plant.get("altitude")[0])
    warnings = [m for m in plant.messages if "seabed" in m.text]
    assert len(warnings) == 1 and warnings[0].status == WARNING
    # Resting: the bottom gives ~2 mm under 20 N (tests/free_surface.rs), never much more.
    assert -0.004 < lowest[-1] < 0.0
    assert min(lowest) > -0.01


def test_mission_reexports_the_surface_outputs(fmu_path):
    p = Plant(fmu_path("AUVMission"), instance_name="mission")
    try:
        p.initialize()
        run(p, 1.0)
        assert p.get("immersed_fraction", "altitude") == [1.0, -1.0]
        assert not flag(p, "surfaced")
    finally:
        p.close()


def test_model_exchange_and_co_simulation_agree_at_the_surface(fmu_path):
    """CVODE through fmpy's Model Exchange integrates the surface model (continuous in z,
    no events) to the same float motion as the FMU's own RK4."""
    from fmpy import simulate_fmu

    start = {"free_surface": 1.0, "start_at_trim": False, "z0": 0.0}
    out = ["z", "theta", "immersed_fraction"]
    me = simulate_fmu(str(fmu_path("AUVPlant")), fmi_type="ModelExchange", stop_time=120.0,
                      start_values=start, output=out)
    cs = simulate_fmu(str(fmu_path("AUVPlant")), fmi_type="CoSimulation", stop_time=120.0,
                      start_values=start, output=out)
    for name in out:
        assert me[name][-1] == pytest.approx(cs[name][-1], abs=1e-3), name
    assert 0.08 < cs["z"][-1] < 0.1


def test_the_default_start_floats_and_a_start_that_breaks_the_surface_warns(fmu_path):
    """Default: floating at rest at the float equilibrium, no warning; set start_floating with a
    depth it does not use: a warning naming them; the trim at z0 = 0 (half out of the water): a
    warning that the start breaks the surface."""
    cases = [
        ({}, None),
        ({"start_floating": True, "z0": 20.0}, "not used"),
        ({"start_at_trim": True}, "breaks the free surface"),
    ]
    for params, warning in cases:
        p = Plant(fmu_path("AUVPlant"))
        try:
            p.initialize(params)
            texts = [m.text for m in p.messages if m.status == WARNING]
            if warning is None:
                assert texts == []
                assert flag(p, "start_floating")
                assert p.get("z")[0] == pytest.approx(0.08718, abs=5e-5)
            else:
                assert any(warning in t for t in texts), (params, texts)
        finally:
            p.close()
