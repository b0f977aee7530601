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


class Experiment:
    def __init__(self, md):
        d = md.defaultExperiment
        self.stopTime = float(d.stopTime)
        self.stepSize = float(d.stepSize)


def experiment(md):
    """The default experiment with numbers (fmpy keeps the XML's strings)."""
    return Experiment(md)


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
    ax[0, 1].ticklabel_format(useOffset=False)
    ax[0, 1].set(xlabel="time [s]", ylabel="depth z [m] (down)", title="depth")
    for n in ("phi", "theta", "psi"):
        angle = np.unwrap(col(n)) if n == "psi" else col(n)
        ax[1, 0].plot(t, np.degrees(angle), label=n)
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
    e = experiment(md)
    # The default start: floating at rest at the surface (start_floating), inputs at their
    # start values (propeller stopped, fins 0): it must stay afloat, never above the sea.
    rest = simulate_fmu(path, output=["z", "theta", "immersed_fraction", "surfaced"])
    # The 4 kn level-flight trim at depth (z0 set: start_floating gives way to the trim).
    deep = {"z0": 30.0}
    res = simulate_fmu(path, start_values=deep, output=VEHICLE + ["speed"])
    me = simulate_fmu(path, fmi_type="ModelExchange", solver="CVode", start_values=deep,
                      output=["z", "speed"])
    t, z, speed, theta = res["time"], res["z"], res["speed"], np.degrees(res["theta"])
    k = int(np.argmin(theta))
    vehicle_plot(res, "", f"AUVPlant: {e.stopTime:g} s from the 4 kn trim at 30 m (z0 = 30), "
                 "inputs at their start values (propeller stopped, fins 0)", out)
    # The same start with the trim.* outputs fed to the inputs: level flight, until the
    # open-loop instability (model note 8) takes over.
    trim = simulate_fmu(path, stop_time=0.0, start_values=deep,
                        output=["trim.n_prop", "trim.delta_s", "trim.delta_r"])
    n, ds, dr = (float(trim[c][0]) for c in ("trim.n_prop", "trim.delta_s", "trim.delta_r"))
    held = np.array([(0.0, n, ds, ds, dr, dr, 0, 0, 0), (60.0, n, ds, ds, dr, dr, 0, 0, 0)],
                    dtype=[(c, float) for c in ("time", "n_prop", "delta_s1", "delta_s2",
                                                "delta_r1", "delta_r2", "current_north",
                                                "current_east", "current_down")])
    h = simulate_fmu(path, stop_time=60.0, start_values=deep, input=held, output=["theta", "u_r"])
    off = np.abs(h["theta"] - h["theta"][0]) > np.radians(1.0)
    departs = h["time"][np.argmax(off)] if off.any() else None
    held_text = (f"with the trim.* outputs fed to its inputs ({n:.0f} rpm, stern planes "
                 f"{np.degrees(ds):.2f} deg) it holds level flight until t = {departs:.1f} s, "
                 "then departs too" if departs is not None else
                 "with the trim.* outputs fed to its inputs it holds level flight for 60 s")
    return (f"AUVPlant (default experiment, Co-Simulation, {e.stopTime:g} s, step {e.stepSize:g} s): "
            f"it starts floating at rest at the surface and, with its inputs at their start values "
            f"(propeller stopped, fins at 0), stays afloat: centre of buoyancy between "
            f"{rest['z'].min():.4f} and {rest['z'].max():.4f} m deep, pitch "
            f"{np.degrees(rest['theta'][-1]):.2f} deg, {100 * rest['immersed_fraction'][-1]:.1f} % of "
            f"the hull immersed. Started at the 4 kn level-flight trim at 30 m instead (z0 = 30) with "
            f"the same inputs, the uncontrolled vehicle departs: it pitches to {theta[k]:.0f} deg at "
            f"t = {t[k]:.1f} s, its speed through the water falls from {speed[0]:.2f} to "
            f"{speed[-1]:.2f} m/s and it ends {z[-1]:.2f} m deep, {res['x'][-1]:.1f} m north. That is "
            f"the open-loop instability of the model (model note 8): {held_text}. Model Exchange "
            f"with CVode ends {abs(me['z'][-1] - z[-1]):.1e} m from the Co-Simulation depth. Connect "
            f"AUVAutopilot for controlled runs.")


def autopilot(path, md, out, ssp):
    from fmpy.ssp.simulation import simulate_ssp
    stop = 90.0
    res = simulate_ssp(ssp, stop_time=stop, step_size=0.05)
    t, z, x, y = res["time"], res["plant.z"], res["plant.x"], res["plant.y"]
    fins = np.degrees(np.array([res["autopilot." + f] for f in FINS]))
    vehicle_plot(res, "plant.", f"AUVAutopilot with AUVPlant (AUVSystem.ssp), {stop:g} s of its "
                 "lawnmower: the dive to 60 m up the first leg", out, fin_prefix="autopilot.")
    late = t > t[-1] - 20.0
    swing = np.ptp(fins[:, late], axis=1).max()
    roll = np.degrees(np.ptp(res["plant.phi"][late]))
    text = (f"AUVAutopilot, in closed loop with AUVPlant through AUVSystem.ssp ({stop:g} s, step "
            f"0.05 s): from the surface, on its built-in lawnmower survey, the vehicle dives to "
            f"{z[-1]:.1f} m (reference 60 m) while going {x[-1]:.0f} m north up the first leg, "
            f"at most {np.abs(y).max():.2f} m off it.")
    if swing > 2.0:
        text += (f" WARNING: over the last 20 s the fins swing through {swing:.1f} deg and the roll "
                 f"through {roll:.1f} deg peak to peak: a limit cycle, not a settled loop.")
    else:
        text += f" Over the last 20 s the fins move within {swing:.2f} deg: the loops have settled."
    return text


def mission(path, md, out):
    names = [v.name for v in md.modelVariables]
    extra = [n for n in ("cross_track_rmse", "mission_complete") if n in names]
    res = simulate_fmu(path, output=VEHICLE + extra)
    e = experiment(md)
    vehicle_plot(res, "", f"AUVMission default experiment: the lawnmower survey, {e.stopTime:g} s", out)
    done = "complete" if res["mission_complete"][-1] else "not yet complete"
    fins = np.degrees(np.array([res[f] for f in FINS]))
    return (f"AUVMission ({e.stopTime:g} s): the whole lawnmower survey closed-loop at 60 m depth; "
            f"the track covers {np.ptp(res['y']):.0f} m east by {np.ptp(res['x']):.0f} m north, "
            f"the cross-track RMSE is {res['cross_track_rmse'][-1]:.2f} m, the mission is {done}; "
            f"depth stays within {1000 * np.abs(res['z'] - 60.0).max():.1f} mm of 60 m, the fins "
            f"within {np.abs(fins).max():.1f} deg (turns included).")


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
