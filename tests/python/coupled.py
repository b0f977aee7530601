"""AUVAutopilot + AUVPlant coupled port to port by a master loop written here with fmpy, and the
whole-run metrics of issue 9 that every coupled test asserts.

Orders: "jacobi" (both step from the values exchanged at the last communication point: the
plant receives the command computed one step earlier), "autopilot-first" and "plant-first"
(Gauss-Seidel: the second FMU reads the first one's fresh outputs).
"""

from __future__ import annotations

import math

import numpy as np

from plant_master import Plant

MEAS = ["x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "u_r", "v_r", "w_r", "p", "q", "r", "speed"]
CMD = ["n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2"]
CONTROLLER = {"conventional": 1, "smc": 2}
# A short survey (two 100 m legs and one turn) keeps the runs quick; the bounds are per leg.
SHORT_SURVEY = {"lawnmower.legs": 2, "lawnmower.leg_length": 100.0}
DEPTH = 60.0
# Issue 9's bounds.
MAX_ROLL_DEG = 1.0
MAX_FIN_RATE_RMS_DEG_S = 2.0
DEPTH_TOLERANCE_M = 0.1


def columns(rows: dict) -> dict:
    return {k: np.asarray(v, dtype=float) for k, v in rows.items()}


def run_coupled(fmus, h, controller, order, limit=400.0, plant_parameters=None, autopilot_parameters=None):
    """Runs the short survey to completion; returns the recorded columns (t, x, y, z, phi,
    theta, q, the four fins the plant received, cross_track) and the autopilot's completion time."""
    p = Plant(fmus["AUVPlant"], instance_name="plant")
    a = Plant(fmus["AUVAutopilot"], instance_name="autopilot")
    try:
        # The survey at depth (the plant trimmed at 60 m, the autopilot's mission_profile 1);
        # the SSP's default, launch to recovery, is tested in test_ssp.py.
        p.initialize({"z0": DEPTH, **(plant_parameters or {})})
        a.initialize({"controller": CONTROLLER[controller], "mission_profile": 1, **SHORT_SURVEY,
                      **(autopilot_parameters or {})})
        pm, am = [p.vr(x) for x in MEAS], [a.vr(x) for x in MEAS]
        pc, ac = [p.vr(x) for x in CMD], [a.vr(x) for x in CMD]
        ct, done = a.vr("cross_track_error"), a.vr("mission_complete")
        rows = {k: [] for k in ["t", "x", "y", "z", "phi", "theta", "q", "ds1", "ds2", "dr1", "dr2", "ct"]}
        n = int(round(limit / h))
        complete_at = None
        for k in range(n):
            t = k * h
            y = p.fmu.getReal(pm)
            if order == "jacobi":
                c = a.fmu.getReal(ac)
                a.fmu.setReal(am, y)
                p.fmu.setReal(pc, c)
                a.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                p.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            elif order == "autopilot-first":
                a.fmu.setReal(am, y)
                a.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                c = a.fmu.getReal(ac)
                p.fmu.setReal(pc, c)
                p.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            elif order == "plant-first":
                c = a.fmu.getReal(ac)
                p.fmu.setReal(pc, c)
                p.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                a.fmu.setReal(am, p.fmu.getReal(pm))
                a.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            else:
                raise ValueError(order)
            for key, v in zip(["t", "x", "y", "z", "phi", "theta"], [t, *y[:3], y[3], y[4]]):
                rows[key].append(v)
            rows["q"].append(y[13])
            for key, v in zip(["ds1", "ds2", "dr1", "dr2"], c[1:]):
                rows[key].append(v)
            rows["ct"].append(a.fmu.getReal([ct])[0])
            if a.fmu.getBoolean([done])[0]:
                complete_at = t
                break
    finally:
        p.close()
        a.close()
    return columns(rows), complete_at


def mission_reference(fmus, h, controller, survey=SHORT_SURVEY, duration=400.0):
    """AUVMission's cross-track RMSE over the same survey at control_dt = h (until complete or
    `duration` s)."""
    m = Plant(fmus["AUVMission"], instance_name="mission")
    try:
        m.initialize({"controller": CONTROLLER[controller], "control_dt": h, **survey})
        done = m.vr("mission_complete")
        while not m.fmu.getBoolean([done])[0] and m.time < duration - 1e-9:
            m.step(min(5.0, duration - m.time))
        return m.get("cross_track_rmse")[0]
    finally:
        m.close()


def metrics(r: dict, h: float, leg_length: float = 100.0) -> dict:
    """max |phi| and fin-rate RMS on the straight legs (20 m clear of the turns and past the
    first 10 s), pitch-rate peak there, cross-track RMSE over the run, depth error once the
    depth was first reached."""
    x, t = r["x"], r["t"]
    on_leg = (x >= 20.0) & (x <= leg_length - 20.0) & (t >= 10.0)
    fins = np.stack([r["ds1"], r["ds2"], r["dr1"], r["dr2"]])
    rate = np.diff(fins, axis=1) / h
    leg_rate = rate[:, on_leg[1:] & on_leg[:-1]]
    dz = np.abs(r["z"] - DEPTH)
    reached = np.flatnonzero(dz <= DEPTH_TOLERANCE_M / 2)
    depth_err = float(dz[reached[0]:].max()) if len(reached) else float("inf")
    return {
        "max_phi_deg": float(np.degrees(np.abs(r["phi"][on_leg]).max())),
        "fin_rate_rms_deg_s": float(np.degrees(np.sqrt(np.mean(leg_rate ** 2)))),
        "rmse_m": float(math.sqrt(np.mean(r["ct"] ** 2))),
        "depth_err_m": depth_err,
        "max_q_deg_s": float(np.degrees(np.abs(r["q"][on_leg]).max())),
    }


def check(m: dict, reference_rmse: float, label: str) -> None:
    line = (f"{label}: max|phi| {m['max_phi_deg']:.3f} deg, fin rate RMS {m['fin_rate_rms_deg_s']:.3f} deg/s, "
            f"RMSE {m['rmse_m']:.4f} m (AUVMission {reference_rmse:.4f}), depth err {m['depth_err_m']:.4f} m, "
            f"max|q| {m['max_q_deg_s']:.3f} deg/s")
    print(line)
    assert m["max_phi_deg"] <= MAX_ROLL_DEG, line
    assert m["fin_rate_rms_deg_s"] <= MAX_FIN_RATE_RMS_DEG_S, line
    assert m["rmse_m"] <= 2.0 * max(reference_rmse, 0.005), line
    assert m["depth_err_m"] <= DEPTH_TOLERANCE_M, line


def plot(r: dict, path, title: str) -> None:
    """Roll, pitch, fins, track and depth of a run, to PNG (for looking at, not asserted)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(5, 1, figsize=(9, 12))
    ax[0].plot(r["t"], np.degrees(r["phi"]))
    ax[0].set_ylabel("phi, deg")
    ax[1].plot(r["t"], np.degrees(r["theta"]))
    ax[1].set_ylabel("theta, deg")
    for k in ["ds1", "ds2", "dr1", "dr2"]:
        ax[2].plot(r["t"], np.degrees(r[k]), label=k)
    ax[2].legend()
    ax[2].set_ylabel("fins, deg")
    ax[3].plot(r["y"], r["x"])
    ax[3].set_xlabel("y (east), m")
    ax[3].set_ylabel("x (north), m")
    ax[4].plot(r["t"], r["z"])
    ax[4].set_ylabel("z, m")
    ax[4].set_xlabel("t, s")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def from_columns(t, get, h: float) -> dict:
    """The columns `metrics` reads from a master's result: get(component, name) -> array."""
    return columns({
        "t": t, "x": get("plant", "x"), "y": get("plant", "y"), "z": get("plant", "z"),
        "phi": get("plant", "phi"), "theta": get("plant", "theta"), "q": get("plant", "q"),
        "ds1": get("autopilot", "delta_s1"), "ds2": get("autopilot", "delta_s2"),
        "dr1": get("autopilot", "delta_r1"), "dr2": get("autopilot", "delta_r2"),
        "ct": get("autopilot", "cross_track_error"),
    })


def ssp_metrics(r: dict, h: float) -> dict:
    """`metrics` for a run from the SSP's defaults: released at the surface on the full survey
    geometry (200 m legs); straight legs from t = 10 s on (so during the dive too), the depth
    error from the first time the vehicle is within 0.05 m of it."""
    return metrics(r, h, leg_length=200.0)


RECORDED = {"plant": ["x", "y", "z", "phi", "theta", "q"],
            "autopilot": ["delta_s1", "delta_s2", "delta_r1", "delta_r2", "cross_track_error"]}


def run_fmpy_ssp(ssp, h, controller, stop_time):
    import types

    from fmpy.ssp.simulation import simulate_ssp

    # fmpy's simulate_ssp ignores the SSD's parameter bindings; it takes a ParameterSet-like
    # object instead.
    ps = types.SimpleNamespace(parameters=[types.SimpleNamespace(name="autopilot.controller",
                                                                 value=CONTROLLER[controller])])
    res = simulate_ssp(str(ssp), stop_time=stop_time, step_size=h, parameter_set=ps)
    return from_columns(res["time"], lambda c, n: res[f"{c}.{n}"], h)


def run_libcosim(ssp, h, controller, stop_time, plant_integers=None):
    """libcosim's run of the SSP; `plant_integers` sets Integer parameters of AUVPlant (e.g.
    {"integrator": 2}). The result also holds the plant's Integer parameters as libcosim reads
    them back after the run (key ("plant", name))."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(h * 1e9)))  # ns
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    index = {c: ex.slave_index_from_instance_name(c) for c in RECORDED}
    refs = {c: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for c, i in index.items()}
    # An Integer parameter: libcosim does not expose FMI Enumerations.
    assert ex.integer_initial_value(index["autopilot"], refs["autopilot"]["controller"], CONTROLLER[controller])
    for name, value in (plant_integers or {}).items():
        assert ex.integer_initial_value(index["plant"], refs["plant"][name], value), name
    out = {(c, n): [] for c, names in RECORDED.items() for n in names}
    t = []
    for k in range(int(round(stop_time / h))):
        assert ex.step(1)
        t.append((k + 1) * h)
        for c, names in RECORDED.items():
            values = obs.last_real_values(index[c], [refs[c][n] for n in names])
            for n, v in zip(names, values):
                out[(c, n)].append(v)
    r = from_columns(t, lambda c, n: out[(c, n)], h)
    for name in plant_integers or {}:
        r[("plant", name)] = obs.last_integer_values(index["plant"], [refs["plant"][name]])[0]
    return r


def run_ecos(ssp, h, controller, stop_time):
    from ecospy import EcosSimulation

    sim = EcosSimulation(ssp_path=str(ssp), step_size=h)
    try:
        sim.set_integer("autopilot::controller", CONTROLLER[controller])
        sim.init()
        out = {(c, n): [] for c, names in RECORDED.items() for n in names}
        t = []
        for _ in range(int(round(stop_time / h))):
            t.append(sim.step())
            for c, names in RECORDED.items():
                for n in names:
                    out[(c, n)].append(sim.get_real(f"{c}::{n}"))
        return from_columns(t, lambda c, n: out[(c, n)], h)
    finally:
        sim.terminate()
        sim.free()


def ensure_libtbb() -> None:
    """Ecos needs Debian's libtbb12 (oneTBB): installed with apt-get when missing and running as
    root (as `cargo xtask test` installs libclang-dev), else the test fails saying so."""
    import ctypes.util
    import os
    import subprocess

    if ctypes.util.find_library("tbb"):
        return
    if os.geteuid() != 0:
        raise RuntimeError("ecospy needs libtbb12: apt-get install libtbb12")
    subprocess.run(["apt-get", "update", "-qq"], check=False, capture_output=True)
    subprocess.run(["apt-get", "install", "-y", "-qq", "libtbb12"], check=True, capture_output=True)
