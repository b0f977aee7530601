"""The AUV plant in pure Python/numpy, with the same RK4: the "what if it were a script" baseline.

Written from the Rust source (src/params.rs defaults, src/kinematics.rs, src/dynamics.rs,
src/integrate.rs, src/sim.rs), term by term in the same order, so that it integrates the same
ODE: 13 states [x y z | q_w q_x q_y q_z | u_r v_r w_r p q r], the quaternion-norm constraint
term, fins and propeller clamped to their limits, a constant NED current, fixed-step RK4.

Run as a script, it
1. runs `auv-fmu simulate --from-trim --knots 4 --rudder 5 --at 0 --duration 10 --dt 0.1`
   (the release binary), integrates the same run here from the CSV's first row, and prints the
   largest difference per state (the correctness check, also tests/python/test_numpy_baseline.py);
2. times both per simulated second: numpy in-process; the native plant as the CLI's wall time
   for a long run minus that of a zero-length run (process start, trim and CSV cancel out).

    python benchmarks/numpy_plant.py [--seconds 20] [--native-seconds 3600]
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

# --- src/params.rs defaults -------------------------------------------------------------------
DEFAULTS = dict(
    m=30.5, rho=1030.0, g=9.81, B=30.5 * 9.81 + 3.336166,
    Ixx=0.177, Iyy=3.45, Izz=3.45,
    x_g=0.0, y_g=0.0, z_g=0.0192, x_b=0.0, y_b=0.0, z_b=0.0,
    X_uu=-1.62, X_udot=-0.93, X_wq=-35.5, X_qq=1.93, X_vr=35.5, X_rr=-1.93,
    Y_vv=-131.0, Y_rr=0.632, Y_uv=-28.6, Y_vdot=-35.5, Y_rdot=1.93, Y_ur=5.22, Y_wp=35.5,
    Y_pq=1.93, Y_uudr=9.64,
    Z_ww=-131.0, Z_qq=-0.632, Z_uw=-28.6, Z_wdot=-35.5, Z_qdot=-1.93, Z_uq=-5.22, Z_vp=-35.5,
    Z_rp=1.93, Z_uuds=-9.64,
    K_pp=-0.001, K_pdot=-0.014, K_uudroll=1.30,
    M_ww=3.18, M_qq=-9.4, M_wdot=-1.93, M_uw=24.0, M_qdot=-4.88, M_uq=-2.0, M_vp=-1.93,
    M_rp=4.86, M_uuds=-6.15,
    N_vv=-3.18, N_rr=-9.4, N_uv=-24.0, N_vdot=1.93, N_rdot=-4.88, N_ur=-2.0, N_wp=-1.93,
    N_pq=-4.86, N_uudr=-6.15,
    a1=0.012438, a2=0.0, a3=0.0, b1=-4.6878e-4, b2=0.0, b3=0.0,
    fin_limit=math.radians(15.0), rpm_limit=2000.0,
)

QUATERNION_NORM_GAIN = 1.0  # src/kinematics.rs


def mass_matrix(p: dict) -> np.ndarray:
    """M = M_RB + M_A (src/dynamics.rs mass_matrix)."""
    m = p["m"]
    xg, yg, zg = p["x_g"], p["y_g"], p["z_g"]
    return np.array([
        [m - p["X_udot"], 0.0, 0.0, 0.0, m * zg, -m * yg],
        [0.0, m - p["Y_vdot"], 0.0, -m * zg, 0.0, m * xg - p["Y_rdot"]],
        [0.0, 0.0, m - p["Z_wdot"], m * yg, -m * xg - p["Z_qdot"], 0.0],
        [0.0, -m * zg, m * yg, p["Ixx"] - p["K_pdot"], 0.0, 0.0],
        [m * zg, 0.0, -m * xg - p["M_wdot"], 0.0, p["Iyy"] - p["M_qdot"], 0.0],
        [-m * yg, m * xg - p["N_vdot"], 0.0, 0.0, 0.0, p["Izz"] - p["N_rdot"]],
    ])


def quaternion_from_euler(phi: float, theta: float, psi: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of zyx Euler angles (as nalgebra's from_euler_angles)."""
    sr, cr = math.sin(phi * 0.5), math.cos(phi * 0.5)
    sp, cp = math.sin(theta * 0.5), math.cos(theta * 0.5)
    sy, cy = math.sin(psi * 0.5), math.cos(psi * 0.5)
    return np.array([
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ])


def rotation_from_quaternion(q: np.ndarray) -> np.ndarray:
    """Body -> NED rotation of a quaternion, normalised first."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (w * y + x * z)],
        [2 * (w * z + x * y), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (w * x + y * z), w * w - x * x - y * y + z * z],
    ])


def euler_from_rotation(r: np.ndarray) -> tuple[float, float, float]:
    """zyx Euler angles (phi, theta, psi) of a rotation matrix (away from +-90 deg pitch)."""
    return (math.atan2(r[2, 1], r[2, 2]), math.asin(max(-1.0, min(1.0, -r[2, 0]))),
            math.atan2(r[1, 0], r[0, 0]))


class NumpyPlant:
    """The 6-DOF model of src/dynamics.rs with the parameter dict `p` (defaults: DEFAULTS)."""

    def __init__(self, params: dict | None = None):
        self.p = dict(DEFAULTS, **(params or {}))
        self.m_inv = np.linalg.inv(mass_matrix(self.p))

    def acceleration(self, nu_r: np.ndarray, down: np.ndarray, controls) -> np.ndarray:
        """nu_r' (src/dynamics.rs acceleration: clamp, propeller, fins, hydro, statics, rigid body)."""
        p = self.p
        lim, rpm_lim = p["fin_limit"], p["rpm_limit"]
        n_rpm, ds1, ds2, dr1, dr2 = controls
        n_rpm = min(max(n_rpm, -rpm_lim), rpm_lim)
        ds1, ds2, dr1, dr2 = (min(max(d, -lim), lim) for d in (ds1, ds2, dr1, dr2))
        u, v, w, pr, q, r = nu_r
        m, x_g, y_g, z_g = p["m"], p["x_g"], p["y_g"], p["z_g"]

        n = n_rpm / 60.0
        x_prop = p["a1"] * n * abs(n) + p["a2"] * n + p["a3"]
        k_prop = p["b1"] * n * abs(n) + p["b2"] * n + p["b3"]

        uu = u * abs(u)
        delta_s = ds1 + ds2
        delta_r = dr1 + dr2
        delta_roll = (ds1 - ds2) + (dr1 - dr2)

        w_n = m * p["g"]
        b_n = p["B"]
        s_th_neg, cth_sphi, cth_cphi = down
        zw = z_g * w_n - p["z_b"] * b_n
        xw = x_g * w_n - p["x_b"] * b_n
        yw = y_g * w_n - p["y_b"] * b_n
        x_hs = (w_n - b_n) * s_th_neg
        y_hs = (w_n - b_n) * cth_sphi
        z_hs = (w_n - b_n) * cth_cphi
        k_hs = yw * cth_cphi - zw * cth_sphi
        m_hs = zw * s_th_neg - xw * cth_cphi
        n_hs = xw * cth_sphi - yw * s_th_neg

        fx = (x_hs + p["X_uu"] * uu + p["X_wq"] * w * q + p["X_qq"] * q * q + p["X_vr"] * v * r
              + p["X_rr"] * r * r + x_prop)
        fy = (y_hs + p["Y_vv"] * v * abs(v) + p["Y_rr"] * r * abs(r) + p["Y_ur"] * u * r
              + p["Y_wp"] * w * pr + p["Y_pq"] * pr * q + p["Y_uv"] * u * v + p["Y_uudr"] * uu * delta_r)
        fz = (z_hs + p["Z_ww"] * w * abs(w) + p["Z_qq"] * q * abs(q) + p["Z_uq"] * u * q
              + p["Z_vp"] * v * pr + p["Z_rp"] * r * pr + p["Z_uw"] * u * w + p["Z_uuds"] * uu * delta_s)
        mk = k_hs + p["K_pp"] * pr * abs(pr) + k_prop + p["K_uudroll"] * uu * delta_roll
        mm = (m_hs + p["M_ww"] * w * abs(w) + p["M_qq"] * q * abs(q) + p["M_uq"] * u * q
              + p["M_vp"] * v * pr + p["M_rp"] * r * pr + p["M_uw"] * u * w + p["M_uuds"] * uu * delta_s)
        mn = (n_hs + p["N_vv"] * v * abs(v) + p["N_rr"] * r * abs(r) + p["N_ur"] * u * r
              + p["N_wp"] * w * pr + p["N_pq"] * pr * q + p["N_uv"] * u * v + p["N_uudr"] * uu * delta_r)

        ixx, iyy, izz = p["Ixx"], p["Iyy"], p["Izz"]
        rb = np.array([
            m * (-v * r + w * q - x_g * (q * q + r * r) + y_g * pr * q + z_g * pr * r),
            m * (-w * pr + u * r - y_g * (r * r + pr * pr) + z_g * q * r + x_g * q * pr),
            m * (-u * q + v * pr - z_g * (pr * pr + q * q) + x_g * r * pr + y_g * r * q),
            (izz - iyy) * q * r + m * (y_g * (-u * q + v * pr) - z_g * (-w * pr + u * r)),
            (ixx - izz) * r * pr + m * (z_g * (-v * r + w * q) - x_g * (-u * q + v * pr)),
            (iyy - ixx) * pr * q + m * (x_g * (-w * pr + u * r) - y_g * (-v * r + w * q)),
        ])
        return self.m_inv @ (np.array([fx, fy, fz, mk, mm, mn]) - rb)

    def derivative(self, s: np.ndarray, controls, current_ned: np.ndarray) -> np.ndarray:
        """State derivative (src/dynamics.rs Plant::derivative)."""
        quat = s[3:7]
        rot = rotation_from_quaternion(quat)
        nu_r = s[7:13]
        pos_rate = rot @ nu_r[:3] + current_ned
        qw, qx, qy, qz = quat
        pp, qq, rr = nu_r[3:]
        corr = QUATERNION_NORM_GAIN * (1.0 - quat @ quat)
        quat_rate = np.array([
            0.5 * (-qx * pp - qy * qq - qz * rr) + corr * qw,
            0.5 * (qw * pp + qy * rr - qz * qq) + corr * qx,
            0.5 * (qw * qq + qz * pp - qx * rr) + corr * qy,
            0.5 * (qw * rr + qx * qq - qy * pp) + corr * qz,
        ])
        acc = self.acceleration(nu_r, rot[2, :], controls)
        return np.concatenate((pos_rate, quat_rate, acc))

    def rk4_step(self, s: np.ndarray, controls, current_ned: np.ndarray, h: float) -> np.ndarray:
        """Classical RK4 (src/integrate.rs rk4_step)."""
        f = self.derivative
        k1 = f(s, controls, current_ned)
        k2 = f(s + k1 * (0.5 * h), controls, current_ned)
        k3 = f(s + k2 * (0.5 * h), controls, current_ned)
        k4 = f(s + k3 * h, controls, current_ned)
        return s + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)


def state_from_row(row: np.ndarray) -> np.ndarray:
    """13-state vector from a CSV row of `auv-fmu simulate` (columns as CSV_HEADER)."""
    s = np.zeros(13)
    s[0:3] = row[1:4]
    s[3:7] = quaternion_from_euler(*row[4:7])
    s[7:13] = row[10:16]
    return s


def outputs(s: np.ndarray) -> np.ndarray:
    """[x y z phi theta psi u_r v_r w_r p q r] of a state, for comparison with the CSV."""
    phi, theta, psi = euler_from_rotation(rotation_from_quaternion(s[3:7]))
    return np.concatenate((s[0:3], [phi, theta, psi], s[7:13]))


OUTPUT_NAMES = ["x", "y", "z", "phi", "theta", "psi", "u_r", "v_r", "w_r", "p", "q", "r"]
OUTPUT_COLUMNS = [1, 2, 3, 4, 5, 6, 10, 11, 12, 13, 14, 15]  # in the CLI's CSV


def simulate_like_csv(csv: np.ndarray, h: float = 0.01, plant: NumpyPlant | None = None,
                      current_ned=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Integrates from the CSV's first row with the CSV's controls held over each output
    interval (the CLI sets the commands of row k after writing it); returns outputs per row."""
    plant = plant or NumpyPlant()
    cur = np.asarray(current_ned, dtype=float)
    s = state_from_row(csv[0])
    out = [outputs(s)]
    for k in range(1, len(csv)):
        dt = csv[k, 0] - csv[k - 1, 0]
        controls = tuple(csv[k - 1, 16:21])
        steps = int(round(dt / h))
        if abs(steps * h - dt) > 1e-9 * h:
            raise ValueError("output interval must be a multiple of h for this baseline")
        for _ in range(steps):
            s = plant.rk4_step(s, controls, cur, h)
        out.append(outputs(s))
    return np.array(out)


def cli_binary() -> Path:
    return ROOT / "target" / "release" / "auv-fmu"


def ensure_cli() -> Path:
    exe = cli_binary()
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "auv-fmu"], cwd=ROOT, check=True)
    return exe


RUDDER_STEP_ARGS = ["simulate", "--from-trim", "--knots", "4", "--rudder", "5", "--at", "0"]


def run_cli(duration: float, dt: float, out: Path) -> float:
    """Runs the CLI's rudder-step experiment; returns its wall time, s."""
    exe = ensure_cli()
    args = [str(exe), *RUDDER_STEP_ARGS, "--duration", repr(duration), "--dt", repr(dt), "--out", str(out)]
    t0 = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def read_csv(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def compare(duration: float = 10.0, dt: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """(CSV outputs, numpy outputs) of the rudder-step run."""
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "rudder.csv"
        run_cli(duration, dt, path)
        csv = read_csv(path)
    return csv[:, OUTPUT_COLUMNS], simulate_like_csv(csv)


def time_numpy(seconds: float, h: float = 0.01) -> float:
    """Wall time per simulated second of numpy RK4 from trim with the rudder step, s/s."""
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "row.csv"
        run_cli(0.0, 0.1, path)
        row = read_csv(path)[0]
    plant = NumpyPlant()
    s = state_from_row(row)
    controls = tuple(row[16:21])
    cur = np.zeros(3)
    steps = int(round(seconds / h))
    t0 = time.perf_counter()
    for _ in range(steps):
        s = plant.rk4_step(s, controls, cur, h)
    return (time.perf_counter() - t0) / seconds


def time_native(seconds: float, repeats: int = 3) -> float:
    """Native wall time per simulated second, s/s: best CLI run of `seconds` minus best of 0 s
    (output every 1 s, so the CSV is small)."""
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "run.csv"
        zero = min(run_cli(0.0, 1.0, out) for _ in range(repeats))
        full = min(run_cli(seconds, 1.0, out) for _ in range(repeats))
    return max(full - zero, 1e-9) / seconds


def measure(seconds: float = 20.0, native_seconds: float = 3600.0) -> dict:
    ref, mine = compare()
    diff = np.abs(ref - mine).max(axis=0)
    numpy_cost = time_numpy(seconds)
    native_cost = time_native(native_seconds)
    return {"diff": dict(zip(OUTPUT_NAMES, diff.tolist())), "max_diff": float(diff.max()),
            "numpy_s_per_s": numpy_cost, "native_s_per_s": native_cost,
            "ratio": numpy_cost / native_cost, "seconds": seconds, "native_seconds": native_seconds}


def report(r: dict) -> None:
    print("numpy vs `auv-fmu simulate` (rudder 5 deg at 0 s, 10 s, dt 0.1 s), max |difference|:")
    print("  " + "  ".join(f"{n}={d:.1e}" for n, d in r["diff"].items()))
    print(f"  overall {r['max_diff']:.2e} (test tolerance 1e-9)")
    print(f"numpy  : {r['numpy_s_per_s'] * 1e3:9.3f} ms per simulated second ({r['seconds']:.0f} s simulated, h = 0.01 s)")
    print(f"native : {r['native_s_per_s'] * 1e6:9.3f} us per simulated second "
          f"(CLI, {r['native_seconds']:.0f} s run minus a 0 s run)")
    print(f"ratio numpy/native: {r['ratio']:.0f}x")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds timed in numpy")
    ap.add_argument("--native-seconds", type=float, default=3600.0,
                    help="simulated seconds timed with the native CLI")
    a = ap.parse_args(argv)
    report(measure(a.seconds, a.native_seconds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
