"""Plots the turning runs of `cargo run --release --example profile_report -- DIR`:
`python scripts/plot_profile_turns.py DIR OUT.png` (track, depth, roll and pitch, speed and
shaft power of the paper and remus100 profiles at 0, 5 and 15 deg rudder)."""

import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path: Path) -> dict:
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main() -> None:
    src, out = Path(sys.argv[1]), Path(sys.argv[2])
    fig, ax = plt.subplots(2, 3, figsize=(15, 8.5))
    styles = {"paper": "-", "remus100": "--"}
    colours = {"0": "tab:gray", "5": "tab:blue", "15": "tab:red"}
    for profile, ls in styles.items():
        for rudder, c in colours.items():
            d = read(src / f"turn_{profile}_{rudder}deg.csv")
            label = f"{profile}, rudder {rudder} deg"
            ax[0, 0].plot(d["y_m"], d["x_m"], ls, color=c, label=label)
            ax[0, 1].plot(d["t_s"], d["z_m"], ls, color=c, label=label)
            ax[0, 2].plot(d["t_s"], d["phi_deg"], ls, color=c, label=f"roll, {label}")
            ax[1, 2].plot(d["t_s"], d["theta_deg"], ls, color=c, label=f"pitch, {label}")
            ax[1, 0].plot(d["t_s"], d["speed_mps"], ls, color=c, label=label)
            ax[1, 1].plot(d["t_s"], d["shaft_power_W"], ls, color=c, label=label)
    ax[0, 0].set(xlabel="east y (m)", ylabel="north x (m)", title="track")
    ax[0, 0].set_aspect("equal", "datalim")
    ax[0, 1].set(xlabel="t (s)", ylabel="depth z (m)", title="depth")
    ax[0, 1].invert_yaxis()
    ax[0, 2].set(xlabel="t (s)", ylabel="roll phi (deg)", title="roll")
    ax[1, 2].set(xlabel="t (s)", ylabel="pitch theta (deg)", title="pitch")
    ax[1, 0].set(xlabel="t (s)", ylabel="speed (m/s)", title="speed through water")
    ax[1, 1].set(xlabel="t (s)", ylabel="shaft power (W)", title="shaft power (trim rpm held)")
    for a in ax.flat:
        a.grid(True, alpha=0.3)
    ax[0, 0].legend(fontsize=7)
    fig.suptitle("Open-loop turns from the 2 m/s trim at 60 m (solid: paper profile, dashed: remus100)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print(out)


if __name__ == "__main__":
    main()
