"""Figures of report/paper.md from report/data/*.csv (written by the `paper` binary).

Usage: python scripts/plot_paper.py [REPORT_DIR]   (default: report)
`cargo xtask paper` runs it with the project's venv (.venv, matplotlib pinned in
requirements-test.txt). Each CSV column carries its unit in its header: "name [unit]".

The coupled-system figure (coupled_ssp.png) is not drawn from report/data: it runs the
shipped dist/AUVSystem.ssp (`cargo xtask dist` first; AUV_FMU_DIST overrides the folder) in
fmpy's simulate_ssp, an external Jacobi-type master, from the SSP's defaults, and
dist/AUVMission.fmu in fmpy's simulate_fmu, at communication steps 0.02, 0.05 and 0.1 s; it
shows the third survey leg, the first one the SSP's vehicle (released at the surface) flies
level at depth.
"""

import csv
import os
import sys
import types
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend choice)
import numpy as np  # noqa: E402


def read(path):
    """Columns of a CSV keyed by header, as float arrays."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    data = np.array([[float(v) for v in r] for r in body], dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}")


def depth_step(data, out):
    a = read(data / "depth_step_nominal.csv")
    b = read(data / "depth_step_xg8mm.csv")
    t = "t [s]"
    fig, ax = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    ax[0].plot(a[t], a["z_ref [m]"], "r-", lw=1.2, label="z_ref (filtered)")
    ax[0].plot(a[t], a["z [m]"], "b-", label="x_g = 0")
    ax[0].plot(b[t], b["z [m]"], "g--", label="x_g = 8 mm")
    ax[0].invert_yaxis()
    ax[0].set_ylabel("depth z [m]")
    ax[1].plot(a[t], a["theta [deg]"], "b-", label="x_g = 0")
    ax[1].plot(b[t], b["theta [deg]"], "g--", label="x_g = 8 mm")
    ax[1].plot(a[t], a["theta_ref [deg]"], "r:", lw=1, label="theta_ref (x_g = 0)")
    ax[1].set_ylabel("pitch theta [deg]")
    ax[2].plot(a[t], a["delta_s [deg]"], "b-", label="x_g = 0")
    ax[2].plot(b[t], b["delta_s [deg]"], "g--", label="x_g = 8 mm")
    ax[2].set_ylabel("stern delta_s [deg]")
    ax[3].plot(a[t], a["phi [deg]"], "b-", label="x_g = 0")
    ax[3].plot(b[t], b["phi [deg]"], "g--", label="x_g = 8 mm")
    ax[3].axhline(0.0, color="r", lw=1, label="phi_ref")
    ax[3].set_ylabel("roll phi [deg]")
    ax[3].set_xlabel("time t [s]")
    for x in ax:
        x.grid(True, alpha=0.3)
        x.legend(loc="best", fontsize=8)
    fig.suptitle("Depth step to 60 m at 4 kn, conventional autopilot, with and without x_g = 8 mm")
    save(fig, out / "depth_step.png")


def ocean_current(data, out):
    c = read(data / "ocean_current.csv")
    t = "t [s]"
    u_ref = 4.0 * 1852.0 / 3600.0
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].axhline(u_ref, color="r", lw=1.2, label="U_ref = 4 kn")
    ax[0].plot(c[t], c["speed through water [m/s]"], "b-", label="U through water")
    ax[0].plot(c[t], c["ground speed [m/s]"], "g--", label="speed over ground")
    ax[0].set_ylabel("speed [m/s]")
    ax[1].plot(c[t], c["z_ref [m]"], "r-", lw=1.2, label="z_ref (filtered)")
    ax[1].plot(c[t], c["z [m]"], "b-", label="z")
    ax[1].invert_yaxis()
    ax[1].set_ylabel("depth z [m]")
    ax[2].plot(c[t], c["U_c [m/s]"], "b-", label="U_c")
    ax[2].set_ylabel("current speed U_c [m/s]")
    ax[2].set_xlabel("time t [s]")
    for x in ax:
        x.grid(True, alpha=0.3)
        x.legend(loc="best", fontsize=8)
    fig.suptitle("Ocean current: U_c 0.5 -> 0.25 m/s, alpha_c 2 deg, beta_c 70 deg")
    save(fig, out / "ocean_current.png")


def lawnmower(data, out, prefix, title, name):
    path = read(data / "lawnmower_path.csv")
    a = read(data / f"{prefix}_conventional.csv")
    b = read(data / f"{prefix}_smc.csv")
    fig, (ax, err) = plt.subplots(
        2, 1, figsize=(8, 9.5), gridspec_kw={"height_ratios": [3.2, 1]}
    )
    # North (x) up, east (y) to the right: the usual chart view.
    ax.plot(path["y [m]"], path["x [m]"], "r-", lw=2.5, alpha=0.6, label="desired path")
    ax.plot(a["y [m]"], a["x [m]"], "b-", lw=1, label="conventional")
    ax.plot(b["y [m]"], b["x [m]"], "g--", lw=1, label="SMC")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, fontsize=9)
    rms_a = np.sqrt(np.mean(a["e_ct [m]"] ** 2))
    rms_b = np.sqrt(np.mean(b["e_ct [m]"] ** 2))
    ax.set_title(f"{title}\ncross-track RMS (0.2 s samples): conventional {rms_a:.4f} m, SMC {rms_b:.4f} m")
    # The cross-track error over time: the only way to see centimetres on a 250 m chart.
    err.plot(a["t [s]"], a["e_ct [m]"], "b-", lw=0.8, label="conventional")
    err.plot(b["t [s]"], b["e_ct [m]"], "g--", lw=0.8, label="SMC")
    err.set_xlabel("time t [s]")
    err.set_ylabel("cross-track e_ct [m]")
    err.grid(True, alpha=0.3)
    err.legend(loc="best", fontsize=8)
    save(fig, out / name)


def chattering(data, out):
    w = read(data / "rudder_window.csv")
    t = w["t [s]"]
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].step(t, w["rudder SMC Phi=0 [deg]"], "m-", where="post", lw=0.8, label="SMC, Phi = 0 (sgn)")
    ax[0].set_ylabel("rudder command [deg]")
    ax[1].plot(t, w["rudder SMC designed Phi [deg]"], "g-", label="SMC, designed boundary layer")
    ax[1].plot(t, w["rudder conventional [deg]"], "b--", lw=1, label="conventional")
    ax[1].set_ylabel("rudder command [deg]")
    ax[1].set_xlabel("time t [s] (entry into the first turn)")
    for x in ax:
        x.grid(True, alpha=0.3)
        x.legend(loc="upper left", fontsize=8)
    fig.suptitle("Nominal lawnmower: rudder command (mean of both rudders) over 20 s")
    save(fig, out / "smc_chattering.png")


COUPLED_STEPS = [0.02, 0.05, 0.1]
# The third lawnmower leg (northbound along y = 100 m): the SSP's vehicle, released at the
# surface as its defaults say, has finished its dive (a 0.25 m/s depth-reference ramp) and the
# first two turns by then; 20 m clear of each turn.
LEG_Y, LEG_X = 100.0, (20.0, 180.0)
STOP_TIME = 400.0
FINS = ["delta_s1", "delta_s2", "delta_r1", "delta_r2"]


def on_leg(run):
    return (np.abs(run["y"] - LEG_Y) < 5.0) & (run["x"] >= LEG_X[0]) & (run["x"] <= LEG_X[1])


def fin_rate_rms(run, keep, h):
    """RMS over the four fins of the command rate between consecutive communication points on
    the leg, deg/s."""
    both = keep[1:] & keep[:-1]
    rates = [(np.diff(np.degrees(run[f])) / h)[both] for f in FINS]
    return float(np.sqrt(np.mean(np.square(rates))))


def coupled_runs(dist, h):
    """{name: array} of AUVSystem.ssp in fmpy's simulate_ssp (from its defaults: released at the
    surface, the full survey) and of AUVMission (from the trim at 60 m), conventional
    controller, over STOP_TIME s."""
    from fmpy import simulate_fmu
    from fmpy.ssp.simulation import simulate_ssp

    r = simulate_ssp(str(dist / "AUVSystem.ssp"), stop_time=STOP_TIME, step_size=h)
    ssp = {n: r[f"plant.{n}"] for n in ["phi", "theta", "x", "y", "z"]}
    ssp.update({n: r[f"autopilot.{n}"] for n in FINS})
    m = simulate_fmu(str(dist / "AUVMission.fmu"), stop_time=STOP_TIME, output_interval=h,
                     start_values={"control_dt": h},
                     output=["phi", "theta", "x", "y", "z", *FINS])
    mission = {n: m[n] for n in m.dtype.names if n != "time"}
    return ssp, mission


def coupled(out):
    dist = Path(os.environ.get("AUV_FMU_DIST", Path(__file__).resolve().parent.parent / "dist"))
    if not (dist / "AUVSystem.ssp").is_file():
        sys.exit(f"{dist / 'AUVSystem.ssp'} is missing: run `cargo xtask dist` first")
    fig, ax = plt.subplots(4, len(COUPLED_STEPS), figsize=(14, 11), sharex=True, sharey="row")
    for j, h in enumerate(COUPLED_STEPS):
        ssp, mission = coupled_runs(dist, h)
        for run, style, name in [(ssp, "b-", "AUVSystem.ssp in simulate_ssp"),
                                 (mission, "r--", "AUVMission")]:
            keep = on_leg(run)
            x = run["x"][keep]
            phi_max = float(np.degrees(np.abs(run["phi"][keep]).max()))
            rate = fin_rate_rms(run, keep, h)
            label = f"{name}: max|phi| {phi_max:.3f} deg, fin rate RMS {rate:.2f} deg/s"
            print(f"coupled h={h}: {label}, depth {run['z'][keep].min():.3f}-{run['z'][keep].max():.3f} m")
            ax[0, j].plot(x, np.degrees(run["phi"][keep]), style, lw=0.9, label=label)
            ax[1, j].plot(x, np.degrees(run["theta"][keep]), style, lw=0.9, label=name)
            ax[2, j].plot(x, np.degrees((run["delta_s1"] + run["delta_s2"])[keep] / 2), style,
                          lw=0.9, label=name)
            ax[3, j].plot(x, np.degrees((run["delta_r1"] + run["delta_r2"])[keep] / 2), style,
                          lw=0.9, label=name)
        ax[0, j].set_title(f"communication step / control_dt {h} s")
        ax[3, j].set_xlabel("north x along the leg [m]")
    for i, y in enumerate(["roll phi [deg]", "pitch theta [deg]", "stern (mean) [deg]",
                           "rudder (mean) [deg]"]):
        ax[i, 0].set_ylabel(y)
    for i, a in enumerate(ax.flat):
        a.grid(True, alpha=0.3)
        a.legend(loc="lower right" if i < len(COUPLED_STEPS) else "best", fontsize=7)
    fig.suptitle("Third lawnmower leg (north along y = 100 m at 60 m), conventional controller:\n"
                 "AUVPlant + AUVAutopilot from AUVSystem.ssp's defaults in fmpy's simulate_ssp "
                 "(Jacobi) against AUVMission")
    save(fig, out / "coupled_ssp.png")


def main():
    report = Path(sys.argv[1] if len(sys.argv) > 1 else "report")
    data = report / "data"
    depth_step(data, report)
    ocean_current(data, report)
    lawnmower(data, report, "lawnmower", "Lawnmower in XY, nominal vehicle", "lawnmower.png")
    lawnmower(
        data,
        report,
        "lawnmower_combined",
        "Lawnmower in XY, combined case (x_g 8 mm, X_uu +50 %, 0.1 m/s current at 20 deg)",
        "lawnmower_combined.png",
    )
    chattering(data, report)
    coupled(report)


if __name__ == "__main__":
    main()
