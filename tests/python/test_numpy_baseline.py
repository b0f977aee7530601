"""The numpy re-implementation of the plant (benchmarks/numpy_plant.py, the benchmark's slow
baseline) integrates the same ODE as the Rust library: it reproduces `auv-fmu simulate` (rudder
step of 5 deg from the 4 kn trim, 10 s, RK4 h = 0.01 s, rows every 0.1 s) to 1e-9.

Why 1e-9: the two codes evaluate the same terms in the same order but not the same way (the
mass matrix inverse by numpy's LAPACK vs nalgebra's LU, the order of the 6x6 product's sums), so
they differ by rounding, ~1e-16 relative per step; over 1000 steps of this well-conditioned
turn that stays near 1e-14 (measured: ~5e-15 m, rad, m/s). A modelling difference does not hide
under 1e-9: the second test changes one coefficient by one part in a million and sees it.

Correctness only: no timing here (benchmarks/numpy_plant.py measures the cost).
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

import numpy_plant as npl  # noqa: E402

TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def rudder_csv(tmp_path_factory):
    # Always through cargo, so the binary is never older than the source (a no-op when fresh).
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "auv-fmu"], cwd=ROOT, check=True)
    out = tmp_path_factory.mktemp("numpy") / "rudder.csv"
    npl.run_cli(10.0, 0.1, out)
    return npl.read_csv(out)


def test_numpy_plant_reproduces_the_cli_trajectory(rudder_csv):
    ref = rudder_csv[:, npl.OUTPUT_COLUMNS]
    mine = npl.simulate_like_csv(rudder_csv)
    assert ref.shape == mine.shape == (101, 12)
    diff = np.abs(ref - mine).max(axis=0)
    worst = {n: float(d) for n, d in zip(npl.OUTPUT_NAMES, diff)}
    assert diff.max() <= TOLERANCE, worst
    # The run is not trivial: the vehicle has turned (heading changed by > 0.5 rad) and moved.
    assert abs(ref[-1, 5] - ref[0, 5]) > 0.5 and np.hypot(ref[-1, 0], ref[-1, 1]) > 1.0


def test_a_one_ppm_change_of_one_coefficient_is_seen(rudder_csv):
    ref = rudder_csv[:, npl.OUTPUT_COLUMNS]
    plant = npl.NumpyPlant({"N_uudr": npl.DEFAULTS["N_uudr"] * (1 + 1e-6)})
    mine = npl.simulate_like_csv(rudder_csv, plant=plant)
    assert np.abs(ref - mine).max() > 100 * TOLERANCE
