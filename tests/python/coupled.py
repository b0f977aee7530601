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
        p.initialize({"z0": DEPTH, **(plant_parameters or {})})
        a.initialize({"controller": CONTROLLER[controller], **SHORT_SURVEY, **(autopilot_parameters or {})})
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


def mission_reference(fmus, h, controller):
    """AUVMission's cross-track RMSE over the same survey at control_dt = h."""
    m = Plant(fmus["AUVMission"], instance_name="mission")
    try:
        m.initialize({"controller": CONTROLLER[controller], "control_dt": h, **SHORT_SURVEY})
        done = m.vr("mission_complete")
        while not m.fmu.getBoolean([done])[0] and m.time < 400.0:
            m.step(5.0)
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
