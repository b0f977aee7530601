"""AUVSystem.ssp (SSP 1.0): AUVPlant and AUVAutopilot connected port to port.

The .ssd is read twice: by fmpy.ssp (which validates it against the SSP 1.0 schema) and with
ElementTree for what fmpy does not keep (the connectors' units). Every connection must join an
existing output to an existing input of the same type and unit, in the FMUs inside the .ssp.
Then fmpy's own SSP master (a Jacobi loop whose connectors start at 0) runs the system for
60 s: the vehicle, launched floating at the surface, dives towards the survey depth and starts
up the first (northbound) lawnmower leg (the whole mission, launch to recovery, is
test_launch_to_recovery.py).
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

import coupled

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
}


@pytest.fixture(scope="module")
def ssp(dist_dir) -> Path:
    path = dist_dir / "AUVSystem.ssp"
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo xtask dist`")
    return path


@pytest.fixture(scope="module")
def models(ssp):
    """Component name -> {variable name: ScalarVariable} of the FMU inside the .ssp."""
    root = ET.fromstring(zipfile.ZipFile(ssp).read("SystemStructure.ssd"))
    out = {}
    with tempfile.TemporaryDirectory() as tmp, zipfile.ZipFile(ssp) as zf:
        for comp in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
            fmu = Path(tmp) / Path(comp.get("source")).name
            fmu.write_bytes(zf.read(comp.get("source")))
            md = read_model_description(str(fmu))
            out[comp.get("name")] = {v.name: v for v in md.modelVariables}
    return out


def test_archive_layout_and_schema(ssp, dist_dir):
    with zipfile.ZipFile(ssp) as zf:
        assert zf.namelist() == ["SystemStructure.ssd", "resources/remus100.ssv", "resources/AUVPlant.fmu",
                                 "resources/AUVAutopilot.fmu"]
        for name in ["AUVPlant", "AUVAutopilot"]:
            assert zf.read(f"resources/{name}.fmu") == (dist_dir / f"{name}.fmu").read_bytes()
    ssd = read_ssd(str(ssp))  # validates against SystemStructureDescription.xsd (SSP 1.0)
    assert ssd.version == "1.0"
    assert sorted(e.name for e in ssd.system.elements) == ["autopilot", "plant"]
    # The remus100 parameter set (issue 11) validates against SystemStructureParameterValues.xsd.
    assert read_ssv(str(ssp), resource="resources/remus100.ssv").parameters


def test_connections_join_matching_variables(ssp, models):
    root = ET.fromstring(zipfile.ZipFile(ssp).read("SystemStructure.ssd"))
    units = {u.get("name") for u in root.iterfind("ssd:Units/ssc:Unit", NS)}
    connectors = {}
    for comp in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        for c in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            real = c.find("ssc:Real", NS)
            connectors[(comp.get("name"), c.get("name"))] = (c.get("kind"), None if real is None else real.get("unit"))
    # Each connector names a variable of its FMU with that causality and unit.
    for (element, name), (kind, unit) in connectors.items():
        v = models[element][name]
        assert v.causality == kind, (element, name)
        assert unit == v.unit, (element, name, unit, v.unit)
        assert unit is None or unit in units
    connections = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
                   for c in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS)]
    for se, sc, ee, ec in connections:
        src, dst = models[se][sc], models[ee][ec]
        assert (src.causality, dst.causality) == ("output", "input"), (sc, ec)
        assert (src.type, src.unit) == (dst.type, dst.unit), (sc, ec)
        assert (se, sc) in connectors and (ee, ec) in connectors
    # Port to port and complete: every same-named output/input pair between the two is joined.
    expected = set()
    for a, b in [("autopilot", "plant"), ("plant", "autopilot")]:
        for name, v in models[a].items():
            w = models[b].get(name)
            if v.causality == "output" and w is not None and w.causality == "input":
                expected.add((a, name, b, name))
    assert set(connections) == expected
    assert {"n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2"} <= {c[1] for c in connections if c[0] == "autopilot"}
    assert {"x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"} <= {c[1] for c in connections if c[0] == "plant"}


def test_system_dives_and_follows_the_first_leg(ssp):
    result = simulate_ssp(str(ssp), stop_time=60.0, step_size=0.05)
    t, z, x, y = result["time"], result["plant.z"], result["plant.x"], result["plant.y"]
    assert t[-1] >= 59.9
    for name in result.dtype.names:
        if result.dtype[name].kind == "f":
            assert np.all(np.isfinite(result[name])), name
    # Launched floating at rest (AUVPlant's start_floating, AUVAutopilot's mission_profile 2):
    # the propeller's 10 s soft start and the run-up to 0.9 of the survey speed take ~20 s at
    # the surface, then it dives, steadily, without overshoot: the depth reference ramps at
    # 0.7 U sin(10 deg) = 0.25 m/s (src/control/mod.rs), so after 60 s it is 8-12 m down
    # (measured 9.1 m).
    assert abs(z[0] - 0.08718) < 1e-4, z[0]
    assert 7.5 < z[-1] < 12.0, z[-1]
    assert np.all(np.diff(z[t > 5.0]) > -1e-3)
    assert z.max() < 61.0
    # Up the first leg (north along y = 0), close to it.
    assert x[-1] > 80.0
    assert np.abs(y).max() < 2.0
    assert not result["autopilot.mission_complete"][-1]


# Issue 9: the shipped system from its defaults (released at the surface, the full survey
# geometry) in three external masters, every supported step, both controllers. 330 s covers
# the dive (a 0.25 m/s ramp of the depth reference), the first leg, the first turn, the second
# leg and the second turn.
SSP_DURATION = 330.0
MASTERS = {"fmpy": coupled.run_fmpy_ssp, "libcosim": coupled.run_libcosim, "ecos": coupled.run_ecos}


@pytest.fixture(scope="module")
def mission_rmse(dist_dir):
    """AUVMission's RMSE over the same time on the same geometry, per (step, controller)."""
    fmus = {"AUVMission": dist_dir / "AUVMission.fmu"}
    cache = {}

    def get(h, controller):
        if (h, controller) not in cache:
            # The SSP's default mission: launch to recovery (AUVMission's mission_profile 2).
            cache[(h, controller)] = coupled.mission_reference(fmus, h, controller, survey={"mission_profile": 2},
                                                               duration=SSP_DURATION)
        return cache[(h, controller)]

    return get


@pytest.mark.parametrize("controller", ["conventional", "smc"])
@pytest.mark.parametrize("h", [0.01, 0.02, 0.05, 0.1])
@pytest.mark.parametrize("master", list(MASTERS))
def test_system_holds_in_external_masters(ssp, mission_rmse, master, h, controller, tmp_path):
    if master == "ecos":
        coupled.ensure_libtbb()
    r = MASTERS[master](ssp, h, controller, SSP_DURATION)
    assert np.all(np.isfinite(r["z"])) and r["t"][-1] >= SSP_DURATION - h - 1e-9
    m = coupled.ssp_metrics(r, h)
    coupled.check(m, mission_rmse(h, controller), f"{master} h={h} {controller}")


def test_default_experiments_and_the_designed_step_agree(ssp, models):
    """The SSP's DefaultExperiment is AUVAutopilot's; the annotation states the designed step
    (the autopilot's stepSize) and, since AUVPlant's own stepSize is its internal RK4 step, says
    so rather than leaving the difference unexplained."""
    root = ET.fromstring(zipfile.ZipFile(ssp).read("SystemStructure.ssd"))
    de = root.find("ssd:DefaultExperiment", NS)
    step = de.find(".//{urn:auv-fmu}CommunicationStep")
    with tempfile.TemporaryDirectory() as tmp, zipfile.ZipFile(ssp) as zf:
        md = {}
        for name in ["AUVPlant", "AUVAutopilot"]:
            path = Path(tmp) / f"{name}.fmu"
            path.write_bytes(zf.read(f"resources/{name}.fmu"))
            md[name] = read_model_description(str(path)).defaultExperiment
    ap, plant = md["AUVAutopilot"], md["AUVPlant"]
    assert float(de.get("startTime")) == float(ap.startTime)
    assert float(de.get("stopTime")) == float(ap.stopTime)
    assert float(step.get("designed")) == float(ap.stepSize) == 0.05
    assert float(step.get("largest")) == 0.1
    assert float(step.get("plantStepSize")) == float(plant.stepSize)
    if float(plant.stepSize) != float(ap.stepSize):
        assert "internal RK4 step" in step.get("plantNote")


# libcosim drops FMI Enumerations; AUVPlant's integrator is a bounded Integer so that it can be
# set there too. dopri5 (rtol 1e-6, steps <= h = 0.01 s) and rk4 (h = 0.01 s) are both
# accurate to better than rtol on this grid, so over 60 s of the dive at 0.05 s the runs must
# agree within 1e-6 (m, rad), yet not bit for bit (the setting took; measured: 3e-9 rad in
# phi, 1e-10 m in y).
INTEGRATOR_TOLERANCE = {"x": 1e-6, "y": 1e-6, "z": 1e-6, "phi": 1e-6, "theta": 1e-6}


def test_libcosim_sets_the_plant_integrator(ssp):
    rk4 = coupled.run_libcosim(ssp, 0.05, "conventional", 60.0, plant_integers={"integrator": 1})
    dopri5 = coupled.run_libcosim(ssp, 0.05, "conventional", 60.0, plant_integers={"integrator": 2})
    assert rk4[("plant", "integrator")] == 1 and dopri5[("plant", "integrator")] == 2
    assert dopri5["z"][-1] > 7.5  # a real dive, not two runs that stayed at the surface
    diffs = {n: float(np.abs(dopri5[n] - rk4[n]).max()) for n in INTEGRATOR_TOLERANCE}
    print("libcosim dopri5 - rk4, largest difference over 60 s:", diffs)
    for n, tol in INTEGRATOR_TOLERANCE.items():
        assert diffs[n] <= tol, (n, diffs)
    assert max(diffs.values()) > 1e-12, "integrator = 2 made no difference: not applied"


# The actuator signals at the three instants where transients were seen (session 7): the first
# samples of the launch from rest, the propeller's hand-over from the soft start to the speed
# loop (~20 s), the first turn's entry (~111 s). The bounds are tests/actuator_transients.rs's.
TRANSIENT_FINS = ["delta_s1", "delta_s2", "delta_r1", "delta_r2"]
# At rest the measurements barely move, so a fin reversing by more than this between
# consecutive samples is the controller's own dynamics (before: 0.06 rad, in fmpy 0.49).
REST_REVERSAL_RAD = 2e-3


def _transient_run(master, ssp, h):
    fields = ["n_prop", *TRANSIENT_FINS]
    if master == "fmpy":
        r = simulate_ssp(str(ssp), stop_time=120.0, step_size=h)
        return r["time"], {n: r[f"autopilot.{n}"] for n in fields}
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(h * 1e9)))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    index = ex.slave_index_from_instance_name("autopilot")
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
    rows = []
    for _ in range(int(round(120.0 / h))):
        assert ex.step(1)
        rows.append(obs.last_real_values(index, [refs[n] for n in fields]))
    rows = np.asarray(rows)
    t = h * np.arange(len(rows))  # the outputs after the step from t
    return t, {n: rows[:, i] for i, n in enumerate(fields)}


@pytest.mark.parametrize("h", [0.05, 0.1])
@pytest.mark.parametrize("master", ["fmpy", "libcosim"])
def test_actuator_signals_have_no_transients(ssp, models, master, h):
    t, s = _transient_run(master, ssp, h)
    # fmpy's simulate_ssp starts every connector at 0.0 (not at the plant's outputs, nor at the
    # start values): its autopilot's first step sees z = 0, the centre of buoyancy at the
    # waterline (the plant floats 0.087 m deeper), and commands for that state. From its
    # second sample on it sees the plant; libcosim hands over the plant's outputs from the start.
    first = 1 if master == "fmpy" else 0
    # 1. Launch from rest: no fin alternates.
    rest = np.flatnonzero(t < 3.0)[first:]
    for name in TRANSIENT_FINS:
        d = np.diff(s[name][rest])
        reversal = (d[:-1] * d[1:] < 0) & (np.minimum(np.abs(d[:-1]), np.abs(d[1:])) > REST_REVERSAL_RAD)
        assert not reversal.any(), (name, d[:6])
    # 2. The propeller never moves faster than the soft start's own ramp (10 s to n_trim).
    dn = np.abs(np.diff(s["n_prop"]))
    ramp = dn[t[1:] < 10.0].max()
    assert ramp > 0.0
    late = t[1:] >= 10.0
    assert dn[late].max() <= ramp * (1 + 1e-9), (dn[late].max(), ramp, t[1:][late][np.argmax(dn[late])])
    # 3. The first turn: no rudder moves by more than the turn's whole feed-forward K_rff V / R
    # in one sample (before: 0.15 rad at 0.05 s, six times it).
    ap = models["autopilot"]
    k_rff = float(ap["gains.k_rff"].start)
    turn = k_rff * float(ap["lawnmower.speed"].start) / (float(ap["lawnmower.spacing"].start) / 2)
    window = (t[1:] > 90.0)
    for name in ["delta_r1", "delta_r2"]:
        d = np.abs(np.diff(s[name]))[window]
        print(f"{master} h={h} {name}: largest step in the turn {d.max():.4f} rad (bound {turn:.4f})")
        assert d.max() <= turn, (name, d.max(), turn)
    print(f"{master} h={h}: largest n step after 10 s {dn[late].max():.2f} rpm (ramp {ramp:.2f})")
