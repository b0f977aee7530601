"""The demo of `cargo xtask dist`: run one FMU's default experiment with fmpy, say in words
what the run shows, and plot it (track, depth, attitude, fins) to a PNG.

Usage: python demo.py FMU OUT.png [SSP]   (SSP: the system file, for the autopilot's run)
Prints one paragraph; the last line is the path of the plot.
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402

FINS = ["delta_s1", "delta_s2", "delta_r1", "delta_r2"]
VEHICLE = ["x", "y", "z", "phi", "theta", "psi", "u_r", "n_prop"] + FINS


def vehicle_plot(res, prefix, title, out, fin_prefix=None):
    """Four panels of a vehicle run; `prefix` is the result's name prefix of the motion."""
    fin_prefix = prefix if fin_prefix is None else fin_prefix
    col = lambda n, p=prefix: res[p + n]  # noqa: E731
    t = res["time"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    ax[0, 0].plot(col("y"), col("x"))
    ax[0, 0].plot(col("y")[0], col("x")[0], "go", label="start")
    ax[0, 0].plot(col("y")[-1], col("x")[-1], "rs", label="end")
    ax[0, 0].set(xlabel="east y [m]", ylabel="north x [m]", title="track (plan view)")
    ax[0, 0].axis("equal")
    ax[0, 0].legend()
    ax[0, 1].plot(t, col("z"))
    ax[0, 1].invert_yaxis()
    ax[0, 1].set(xlabel="time [s]", ylabel="depth z [m] (down)", title="depth")
    for n in ("phi", "theta", "psi"):
        ax[1, 0].plot(t, np.degrees(col(n)), label=n)
    ax[1, 0].set(xlabel="time [s]", ylabel="[deg]", title="attitude (roll, pitch, heading)")
    ax[1, 0].legend()
    for n in FINS:
        ax[1, 1].plot(t, np.degrees(col(n, fin_prefix)), label=n)
    ax[1, 1].set(xlabel="time [s]", ylabel="[deg]", title="fins (stern planes s1/s2, rudders r1/r2)")
    ax[1, 1].legend()
    for a in ax.flat:
        a.grid(True, alpha=0.4)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    plt.close(fig)


def plant(path, md, out):
    res = simulate_fmu(path, output=VEHICLE + ["speed"])
    me = simulate_fmu(path, fmi_type="ModelExchange", solver="CVode", output=["z", "speed"])
    t, z, speed = res["time"], res["z"], res["speed"]
    e = md.defaultExperiment
    vehicle_plot(res, "", f"AUVPlant default experiment: {e.stopTime:g} s from the 4 kn trim, "
                 "inputs at their defaults (propeller stopped, fins 0)", out)
    return (f"AUVPlant (Co-Simulation, {e.stopTime:g} s, step {e.stepSize:g} s): released at the "
            f"4 kn level-flight trim with the inputs at their defaults (propeller stopped, fins "
            f"at 0), the vehicle coasts: its speed through the water falls from {speed[0]:.2f} to "
            f"{speed[-1]:.2f} m/s over {t[-1] - t[0]:.0f} s, and being 340 g positively buoyant it "
            f"rises {z[0] - z[-1]:.2f} m and pitches to {np.degrees(res['theta'][-1]):.1f} deg. "
            f"Model Exchange with CVode ends {abs(me['z'][-1] - z[-1]):.1e} m from the "
            f"Co-Simulation depth. Feed the trim.* outputs to the inputs to hold level flight "
            f"(it departs after some 20 s: open-loop unstable), or connect AUVAutopilot.")


def autopilot(path, md, out, ssp):
    from fmpy.ssp.simulation import simulate_ssp
    stop = 120.0
    res = simulate_ssp(ssp, stop_time=stop, step_size=0.05)
    z, x, y = res["plant.z"], res["plant.x"], res["plant.y"]
    fins = np.degrees(np.array([res["autopilot." + f] for f in FINS]))
    vehicle_plot(res, "plant.", f"AUVAutopilot with AUVPlant (AUVSystem.ssp), {stop:g} s of its "
                 "lawnmower: dive to 60 m up the first leg", out, fin_prefix="autopilot.")
    return (f"AUVAutopilot, run in closed loop with AUVPlant through AUVSystem.ssp ({stop:g} s, "
            f"step 0.05 s): starting at the surface on its built-in lawnmower survey, the vehicle "
            f"dives to {z[-1]:.1f} m (reference 60 m) while going {x[-1]:.0f} m north up the first "
            f"leg, at most {np.abs(y).max():.2f} m off it; the fins stay within "
            f"{np.abs(fins).max():.1f} deg of 0 (limit 15 deg).")


def mission(path, md, out):
    names = [v.name for v in md.modelVariables]
    extra = [n for n in ("cross_track_rmse", "mission_complete") if n in names]
    res = simulate_fmu(path, output=VEHICLE + extra)
    e = md.defaultExperiment
    vehicle_plot(res, "", f"AUVMission default experiment: the lawnmower survey, {e.stopTime:g} s", out)
    done = "complete" if res["mission_complete"][-1] else "not yet complete"
    fins = np.degrees(np.array([res[f] for f in FINS]))
    return (f"AUVMission ({e.stopTime:g} s): the whole lawnmower survey closed-loop at 60 m depth; "
            f"the track covers {np.ptp(res['y']):.0f} m east by {np.ptp(res['x']):.0f} m north, "
            f"the cross-track RMSE is {res['cross_track_rmse'][-1]:.2f} m, the mission is {done}; "
            f"depth stays within {np.abs(res['z'][len(res) // 4:] - 60.0).max():.2f} m of 60 m after "
            f"the dive, fins within {np.abs(fins).max():.1f} deg.")


def trivial(path, md, out):
    res = simulate_fmu(path, output=["u", "y"], start_values={"u": 1.0})
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(res["time"], res["u"], label="input u")
    ax.plot(res["time"], res["y"], label="output y")
    ax.set(xlabel="time [s]", title="Trivial: step response of x' = k (u - x), k = 1 1/s")
    ax.grid(True, alpha=0.4)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return (f"Trivial (the benchmark floor): a unit step on u, y follows as 1 - exp(-t) and "
            f"reaches {res['y'][-1]:.4f} at t = {res['time'][-1]:g} s "
            f"(exact: {1 - np.exp(-res['time'][-1]):.4f}).")


def main():
    path, out = sys.argv[1], sys.argv[2]
    md = read_model_description(path)
    name = md.coSimulation.modelIdentifier
    if name == "AUVPlant":
        text = plant(path, md, out)
    elif name == "AUVAutopilot":
        text = autopilot(path, md, out, sys.argv[3])
    elif name == "AUVMission":
        text = mission(path, md, out)
    else:
        text = trivial(path, md, out)
    print(text)
    print(out)


if __name__ == "__main__":
    main()
