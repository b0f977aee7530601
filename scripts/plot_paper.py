"""Figures of report/paper.md from report/data/*.csv (written by the `paper` binary).

Usage: python scripts/plot_paper.py [REPORT_DIR]   (default: report)
`cargo xtask paper` runs it with the project's venv (.venv, matplotlib pinned in
requirements-test.txt). Each CSV column carries its unit in its header: "name [unit]".
"""

import csv
import sys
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
    ax[1].plot(t, w["rudder SMC Phi=0.1 [deg]"], "g-", label="SMC, Phi = 0.1 rad/s")
    ax[1].plot(t, w["rudder conventional [deg]"], "b--", lw=1, label="conventional")
    ax[1].set_ylabel("rudder command [deg]")
    ax[1].set_xlabel("time t [s] (entry into the first turn)")
    for x in ax:
        x.grid(True, alpha=0.3)
        x.legend(loc="upper left", fontsize=8)
    fig.suptitle("Nominal lawnmower: rudder command (mean of both rudders) over 20 s")
    save(fig, out / "smc_chattering.png")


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


if __name__ == "__main__":
    main()
