"""The remus100 profile (MODEL.md 12, issue 11) as masters use it: its start values from the
SSV shipped in AUVSystem.ssp on AUVPlant, the new outputs shaft_power and shaft_energy, the new
parameters refused when NaN or out of range, and the parameter set applied by fmpy's
simulate_ssp."""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssv

from plant_master import Plant

KNOT = 1852.0 / 3600.0
FMI2_ERROR = 3


@pytest.fixture()
def plant(fmu_path):
    p = Plant(fmu_path("AUVPlant"))
    yield p
    p.close()


@pytest.fixture(scope="module")
def remus100(dist_dir) -> dict:
    """The profile's plant start values as the SSV in AUVSystem.ssp names them."""
    ssv = read_ssv(str(dist_dir / "AUVSystem.ssp"), resource="resources/remus100.ssv")
    values = {p.name: float(p.value) for p in ssv.parameters}
    assert all(n.startswith("plant.") for n in values)
    return {n.removeprefix("plant."): v for n, v in values.items()}


def test_parameter_set_holds_the_four_consistent_choices(remus100):
    assert remus100["fin_pair_mean"] == 1.0
    assert remus100["X_qq"] == -1.93
    assert remus100["prop_model"] == 1.0
    assert remus100["prop_reverse"] == 0.6
    # Strip theory (profiles/remus100.toml): four fins of lift slope Y_uudr / 2 = 4.82
    # kg/(m rad), root r0 ~ 0.046 m, span 0.1 m: -4 * 4.82 * ((r0 + b)^3 - r0^3) / (3 b).
    r0, b = 0.046020232, 0.1
    assert remus100["K_up"] == pytest.approx(-4 * 4.82 * ((r0 + b) ** 3 - r0**3) / (3 * b), rel=1e-6)


def test_trim_rpm_and_shaft_energy_from_the_profile(plant, remus100):
    plant.initialize({**remus100, "z0": 60.0})
    u = 4 * KNOT
    # Surge balance with the open-water curve (K_T = 0.4566 - 0.41737 J, D = 0.14 m,
    # w = 0.056, t = 0.1) against the axial drag 1.62 U^2 (paper table tfc).
    a = 0.9 * 1030 * 0.14**4
    qa, qb, qc = a * 0.4566, a * (0.1798 - 0.4566) / 0.6632 * 0.944 * u / 0.14, -1.62 * u * u
    n = (-qb + math.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
    plant.feed_trim()
    (trim_n,) = plant.get("trim.n_prop")
    assert trim_n == pytest.approx(60 * n, rel=0.02)
    (p0,) = plant.get("shaft_power")
    assert 5.0 < p0 < 100.0
    for _ in range(20):
        plant.step(0.1)
    power, energy, speed = plant.get("shaft_power", "shaft_energy", "speed")
    # Held at the trim for 2 s: the power stays and the energy is its integral.
    assert power == pytest.approx(p0, rel=1e-3)
    assert energy == pytest.approx(2.0 * p0, rel=1e-3)
    assert speed == pytest.approx(u, rel=1e-3)


def test_paper_profile_shaft_power_is_2_pi_n_q(plant):
    plant.initialize({"z0": 60.0})
    plant.feed_trim()
    (n_rpm,) = plant.get("trim.n_prop")
    n = n_rpm / 60.0
    # The paper's torque b1 n|n| with b1 = -4.6878e-4 N m s^2 (MODEL.md 6).
    assert plant.get("shaft_power")[0] == pytest.approx(2 * math.pi * n * 4.6878e-4 * n * n, rel=1e-12)


@pytest.mark.parametrize(
    "name, value",
    [("K_up", math.nan), ("K_up", 0.2), ("fin_pair_mean", 0.5), ("prop_model", 2.0),
     ("prop_D", 0.0), ("prop_wake", 1.0), ("prop_reverse", -0.1), ("K_T0", math.inf)],
)
def test_bad_profile_values_are_refused_with_a_message(plant, name, value):
    plant.fmu.setupExperiment(startTime=0.0)
    plant.fmu.enterInitializationMode()
    (before,) = plant.get(name)
    with pytest.raises(FMICallException):
        plant.fmu.setReal([plant.vr(name)], [value])
    assert plant.messages[-1].status >= FMI2_ERROR
    assert name in plant.messages[-1].text
    assert plant.get(name) == [before]
    # Still usable: a good value goes in.
    plant.fmu.setReal([plant.vr("K_up")], [-0.19])
    assert plant.get("K_up") == [-0.19]


def test_system_runs_with_the_parameter_set(dist_dir):
    ssp = str(dist_dir / "AUVSystem.ssp")
    with zipfile.ZipFile(ssp) as z:
        assert "resources/remus100.ssv" in z.namelist()
    params = read_ssv(ssp, resource="resources/remus100.ssv")
    base = simulate_ssp(ssp, stop_time=30.0, step_size=0.05)
    prof = simulate_ssp(ssp, stop_time=30.0, step_size=0.05, parameter_set=params)
    for r in (base, prof):
        for name in r.dtype.names:
            if r.dtype[name].kind == "f":
                assert np.all(np.isfinite(r[name])), name
    # The set reached the plant: the propeller is another one, so the autopilot (whose speed
    # feed-forward is the paper's) commands other rpm for the same mission.
    assert not np.allclose(base["plant.u"], prof["plant.u"])
    assert prof["plant.z"][-1] > 3.0


@pytest.mark.parametrize("profile", ["paper", "remus100"])
def test_mission_reports_shaft_energy_beside_tow_energy(fmu_path, remus100, profile):
    m = Plant(fmu_path("AUVMission"), instance_name="mission")
    try:
        m.initialize(remus100 if profile == "remus100" else {})
        for _ in range(400):
            m.step(0.05)
        tow, shaft, power = m.get("energy", "shaft_energy", "shaft_power")
        # Near the 4 kn trim the tow power over the shaft power is the propeller's efficiency:
        # 0.37 for the paper's fitted a1, b1 and 0.64 for the REMUS 100 curves (the trim
        # table of docs/remus100-profile-report.md); the mission's start transient moves it.
        expected = {"paper": 0.37, "remus100": 0.64}[profile]
        assert 0 < tow < shaft
        assert tow / shaft == pytest.approx(expected, abs=0.05)
        assert shaft == pytest.approx(20.0 * power, rel=0.2)
    finally:
        m.close()
