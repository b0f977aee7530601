"""The campaign tool (python/auvfmu, `python -m auvfmu.campaign spec.toml`).

- a 20-run campaign on a 2-worker LocalCluster equals the same campaign run serially, row for
  row and bit for bit (samples drawn up front, runs independent);
- failed runs are rows: an injected FMU error (inject_failure_at) and genuine FMU errors
  (sampled masses <= 0, which the FMU refuses with fmi2Error) are recorded, the campaign keeps
  its size;
- bad specs are refused before any run, naming the field;
- the outputs (Parquet, CSV, summary, plots) are written and read back.

The campaign runs are short AUVMission lawnmowers (2 legs of 50 m, both controllers, ~90 s
simulated each); the open-loop AUVPlant path ("metrics from outputs") and the spec checks use
AUVPlant.
"""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from auvfmu import campaign as cmp  # noqa: E402
from auvfmu.spec import SpecError, check  # noqa: E402


def plant_spec(fmu: Path, **extra) -> dict:
    spec = {
        "fmu": str(fmu),
        "runs": 20,
        "seed": 7,
        "scenario": {"stop_time": 20.0, "step": 0.2},
        "parameters": {
            "X_uu": {"dist": "uniform", "percent": 25},
            "buoyancy_excess_g": {"dist": "uniform", "low": 100, "high": 1000},
            "x_g": {"dist": "uniform", "low": -8, "high": 8, "unit": "mm"},
            "current.U_c0": {"dist": "normal", "mean": 0.2, "std": 0.05},
            "current.beta_c": {"dist": "uniform", "low": 0, "high": 360, "unit": "deg"},
        },
        "inject_failure_at": [3, 11],
    }
    spec.update(extra)
    return spec


def mission_spec(fmu: Path, **extra) -> dict:
    spec = {
        "fmu": str(fmu),
        "runs": 20,
        "seed": 7,
        "controllers": ["conventional", "smc"],
        "scenario": {"lawnmower.legs": 2, "lawnmower.leg_length": 50.0, "stop_time": 300.0, "step": 1.0},
        "parameters": {
            "X_uu": {"dist": "uniform", "percent": 25},
            "buoyancy_excess_g": {"dist": "uniform", "low": 100, "high": 1000},
            "x_g": {"dist": "uniform", "low": -8, "high": 8, "unit": "mm"},
            "current.U_c0": {"dist": "uniform", "low": 0.0, "high": 0.3},
            "current.beta_c": {"dist": "uniform", "low": 0, "high": 360, "unit": "deg"},
        },
        "inject_failure_at": [3, 11],
    }
    spec.update(extra)
    return spec


@pytest.fixture(scope="module")
def plant(fmu_path):
    return fmu_path("AUVPlant")


@pytest.fixture(scope="module")
def mission(fmu_path):
    return fmu_path("AUVMission")


@pytest.fixture(scope="module")
def campaign(mission):
    return check(mission_spec(mission))


@pytest.fixture(scope="module")
def serial(campaign):
    return cmp.run_campaign(campaign, serial=True)


@pytest.fixture(scope="module")
def parallel(campaign):
    return cmp.run_campaign(campaign, workers=2)


def test_samples_are_drawn_up_front_from_the_seed(campaign):
    rng = np.random.default_rng(7)
    x_uu = rng.uniform(-1.62 * 1.25, -1.62 * 0.75, size=20)
    grams = rng.uniform(100, 1000, size=20)
    s = campaign.samples()
    assert [r["X_uu"] for r in s] == list(x_uu)
    assert [r["buoyancy_excess_g"] for r in s] == list(grams)
    # B = W + g * grams / 1000 with the default m and g.
    assert s[0]["B"] == pytest.approx(30.5 * 9.81 + 9.81 * grams[0] / 1000, rel=1e-15)
    assert all(-0.008 <= r["x_g"] <= 0.008 for r in s)
    assert all(0 <= r["current.beta_c"] <= 2 * math.pi for r in s)


def test_two_workers_equal_serial_row_for_row(serial, parallel):
    # 20 samples x 2 controllers, in run order whatever order the workers finished in.
    assert len(serial) == len(parallel) == 40
    assert list(parallel["run_id"]) == list(range(40))
    assert list(parallel["controller"][:4]) == ["conventional", "smc"] * 2
    pd.testing.assert_frame_equal(serial, parallel, check_exact=True)


def test_injected_failures_are_rows_and_the_rest_ran(parallel):
    bad = parallel[parallel["status"] == "error"]
    assert list(bad["sample_id"]) == [3, 3, 11, 11]
    # The FMU itself refused (unknown value reference), and its message is kept.
    assert all("injected failure" in m and "unknown value reference" in m for m in bad["message"])
    assert bad["cross_track_rmse"].isna().all()
    good = parallel[parallel["status"] == "ok"]
    assert len(good) == 36 and good["completed"].all()
    assert (good["message"] == "").all()
    # The FMU's own metrics: 2 legs of 50 m and a turn of 25 m radius take ~90 s at 2 m/s.
    assert good["time_to_complete"].between(60, 150).all()
    assert (good["cross_track_rmse"] > 0).all() and (good["cross_track_rmse"] < 5).all()
    assert (good["energy"] > 0).all() and np.isfinite(good["max_depth_error"]).all()


def test_the_open_loop_plant_path_measures_from_outputs(plant):
    c = check(plant_spec(plant, runs=3, inject_failure_at=[]))
    assert c.mode == "plant" and list(c.controllers) == ["default"]
    df = cmp.run_campaign(c, serial=True)
    assert list(df["status"]) == ["ok"] * 3
    assert (df["time_to_complete"] == 20.0).all()
    assert (df["cross_track_rmse"] > 0).all() and (df["energy"] > 0).all()


def test_fmu_errors_from_absurd_samples_are_recorded(plant):
    # current.zeta ~ N(0.2, 0.3): about a quarter of the samples are < 0, which the FMU refuses
    # with fmi2Error (the rate of a Gauss-Markov process must be >= 0); the others run.
    c = check(plant_spec(plant, runs=12, seed=3, inject_failure_at=[],
                         parameters={"current.zeta": {"dist": "normal", "mean": 0.2, "std": 0.3}},
                         scenario={"stop_time": 2.0, "step": 0.5}))
    df = cmp.run_campaign(c, serial=True)
    assert len(df) == 12
    negative = df["current.zeta"] < 0
    assert negative.any() and (~negative).any()
    assert list(df["status"]) == ["error" if n else "ok" for n in negative]
    assert all("current.zeta" in m for m in df[negative]["message"]), list(df[negative]["message"])
    assert df[negative]["cross_track_rmse"].isna().all()


def test_outputs_are_written(tmp_path, campaign, serial):
    s = cmp.write(campaign, serial, tmp_path)
    back = pd.read_parquet(tmp_path / "results.parquet")
    pd.testing.assert_frame_equal(back, serial, check_exact=True)
    csv = pd.read_csv(tmp_path / "results.csv", keep_default_na=False)
    assert len(csv) == 40 and list(csv.columns) == list(serial.columns)
    assert list(s["controller"]) == ["conventional", "smc"]
    assert list(s["failed"]) == [2, 2] and list(s["runs"]) == [20, 20]
    for q in ("mean", "std", "p5", "p50", "p95"):
        assert math.isfinite(s[f"cross_track_rmse.{q}"][0])
    assert (tmp_path / "summary.csv").is_file() and (tmp_path / "rmse_hist.png").stat().st_size > 1000
    assert (tmp_path / "rmse_vs_current_beta_c.png").is_file()


BAD = [
    ({"parameters": {"X_uuu": {"dist": "uniform", "low": 0, "high": 1}}}, "parameters.X_uuu", "X_uu"),
    ({"parameters": {"X_uu": {"dist": "uniform", "low": 3, "high": 2}}}, "parameters.X_uu.low", "> high"),
    ({"parameters": {"m": {"dist": "normal", "mean": 30, "std": -1}}}, "parameters.m.std", ">= 0"),
    ({"parameters": {"x_g": {"dist": "uniform", "percent": 10}}}, "parameters.x_g.percent", "is 0"),
    ({"parameters": {"m": {"dist": "gamma", "low": 0, "high": 1}}}, "parameters.m.dist", "uniform"),
    ({"parameters": {"m": {"dist": "uniform", "low": 0}}}, "parameters.m.high", "missing"),
    ({"parameters": {"m": {"dist": "uniform", "low": 0, "hihg": 1}}}, "parameters.m.hihg", "unknown"),
    ({"parameters": {"x_g": {"low": -8, "high": 8, "unit": "furlong"}}}, "parameters.x_g.unit", "unknown unit"),
    ({"parameters": {"x": {"dist": "uniform", "low": 0, "high": 1}}}, "parameters.x", "not a parameter"),
    ({"parameters": {"B": {"low": 300, "high": 310}, "buoyancy_excess_g": {"low": 1, "high": 2}}},
     "parameters.buoyancy_excess_g", "B"),
    ({"parameters": {"X_uu": {"dist": "uniform", "low": "a", "high": 1}}}, "parameters.X_uu.low", "number"),
    ({"runs": 0}, "runs", ">= 1"),
    ({"seed": -1}, "seed", ">= 0"),
    ({"inject_failure_at": [20]}, "inject_failure_at", "not in 0..19"),
    ({"scenario": {"stop_time": -1.0}}, "scenario.stop_time", "> 0"),
    ({"scenario": {"stop_tme": 5.0}}, "scenario.stop_tme", "unknown"),
    ({"controllers": ["conventional", "smc"]}, "controllers", "no variable 'controller'"),
    ({"contollers": ["a"]}, "contollers", "did you mean controllers"),
    ({"fmu": "NoSuchModel"}, "fmu", "does not exist"),
]


BAD_MISSION = [
    ({"controllers": ["conventional", "pid"]}, "controllers[1]", "not an item of controller"),
    ({"scenario": {"lawnmower.legs": 2.5}}, "scenario.lawnmower.legs", "Integer"),
    ({"scenario": {"lawnmower.leg": 50.0}}, "scenario.lawnmower.leg", "lawnmower.legs"),
    ({"parameters": {"controller": {"low": 1, "high": 2}}}, "parameters.controller", "only Real"),
]


@pytest.mark.parametrize("change,field,words", BAD_MISSION, ids=[b[1] for b in BAD_MISSION])
def test_bad_mission_specs_are_refused_naming_the_field(mission, change, field, words):
    spec = mission_spec(mission)
    spec.update(change)
    with pytest.raises(SpecError) as e:
        check(spec)
    assert str(e.value).startswith(field + ":"), str(e.value)
    assert words in str(e.value), str(e.value)


@pytest.mark.parametrize("change,field,words", BAD, ids=[b[1] for b in BAD])
def test_bad_specs_are_refused_naming_the_field(plant, change, field, words):
    spec = plant_spec(plant)
    spec.update(change)
    with pytest.raises(SpecError) as e:
        check(spec)
    text = str(e.value)
    assert text.startswith(field + ":") or text.startswith(field + "["), text
    assert words in text, text


def test_cli_refuses_a_bad_spec_before_any_run(tmp_path, plant):
    spec = tmp_path / "bad.toml"
    spec.write_text(f'fmu = "{plant}"\nruns = 5\n[parameters]\nX_uu = {{ dist = "uniform", low = 1, high = 0 }}\n')
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "auvfmu.campaign", str(spec), "--out", str(out), "--serial"],
                       cwd=ROOT, env={"PYTHONPATH": str(ROOT / "python"), "PATH": "/usr/bin:/bin"},
                       capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert "parameters.X_uu.low" in r.stderr
    assert not out.exists()


def test_cli_runs_a_spec_file(tmp_path, plant):
    spec = tmp_path / "small.toml"
    spec.write_text(f'fmu = "{plant}"\nruns = 3\nseed = 1\n[scenario]\nstop_time = 2.0\nstep = 0.5\n'
                    '[parameters]\nX_uu = { dist = "uniform", percent = 10 }\n')
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "auvfmu.campaign", str(spec), "--out", str(out), "--serial",
                        "--no-progress"], cwd=ROOT, env={"PYTHONPATH": str(ROOT / "python"), "PATH": "/usr/bin:/bin"},
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    df = pd.read_parquet(out / "results.parquet")
    assert list(df["status"]) == ["ok"] * 3
