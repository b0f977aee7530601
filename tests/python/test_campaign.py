"""The campaign tool (python/auvfmu, `python -m auvfmu.campaign spec.toml`).

- a 20-run campaign on a 2-worker LocalCluster equals the same campaign run serially, row for
  row and bit for bit (run i's sample depends only on seed and i, runs independent);
- failed runs are rows: an injected FMU error (inject_failure_at) is recorded, the campaign
  keeps its size, and the exit code says so;
- bad specs are refused before any run, naming the field: units of another dimension, ranges
  beyond the FMU's min/max, normal distributions that would reach beyond them, bad criteria;
- derived quantities take the scenario's own values (B from the scenario's m);
- the outputs (Parquet, CSV, summary, paired, sensitivity, report) are written and read back.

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


def test_run_i_sample_depends_only_on_seed_and_i(campaign):
    s = campaign.samples()
    for i in (0, 7, 19):
        u = np.random.default_rng([7, i]).random(5)
        assert s[i]["X_uu"] == pytest.approx(-1.62 * 1.25 + u[0] * (-1.62 * 0.75 + 1.62 * 1.25), rel=1e-15)
        assert s[i]["buoyancy_excess_g"] == pytest.approx(100 + 900 * u[1], rel=1e-15)
        # B = m g + g * grams / 1000 with the default m and g.
        assert s[i]["B"] == pytest.approx(30.5 * 9.81 + 9.81 * s[i]["buoyancy_excess_g"] / 1000, rel=1e-15)
    assert all(-0.008 <= r["x_g"] <= 0.008 for r in s)
    assert all(0 <= r["current.beta_c"] <= 2 * math.pi for r in s)
    # More runs extend the campaign: the first 20 samples are unchanged; a slice is the same.
    more = check({**mission_spec(campaign.fmu), "runs": 45}).samples()
    assert more[:20] == s
    assert campaign.samples(5, 9) == s[5:9]


@pytest.mark.parametrize("design", ["sobol", "lhs"])
def test_qmc_designs_fill_the_ranges(plant, design):
    c = check(plant_spec(plant, runs=64, sampling=design, inject_failure_at=[]))
    s = pd.DataFrame(c.samples())
    # Each parameter's 64 values: one in each of 64 equal bins for LHS; for Sobol' (base 2),
    # one in each of 16 bins of 4 points at least (a (t, m, s)-net property, t small).
    for name, lo, hi in (("buoyancy_excess_g", 100, 1000), ("current.beta_c", 0, 2 * math.pi)):
        bins = 64 if design == "lhs" else 16
        counts = np.bincount(((s[name] - lo) / (hi - lo) * bins).astype(int), minlength=bins)
        assert (counts >= 1).all(), (name, counts)
    if design == "sobol":
        assert c.samples(10, 20) == c.samples()[10:20]
        longer = check(plant_spec(plant, runs=128, sampling=design, inject_failure_at=[])).samples()
        assert longer[:64] == c.samples()


def test_derived_buoyancy_uses_the_scenario_mass(plant):
    spec = plant_spec(plant, inject_failure_at=[])
    spec["scenario"] = {**spec["scenario"], "m": 40.0}
    s = check(spec).samples()
    for r in s:
        assert r["B"] == pytest.approx(40.0 * 9.81 + 9.81 * r["buoyancy_excess_g"] / 1000, rel=1e-15)
    # Sampled m: each sample's own.
    spec = plant_spec(plant, inject_failure_at=[])
    spec["parameters"] = {"m": {"low": 30, "high": 40}, **spec["parameters"]}
    for r in check(spec).samples():
        assert r["B"] == pytest.approx(r["m"] * 9.81 + 9.81 * r["buoyancy_excess_g"] / 1000, rel=1e-15)


def test_check_table_shows_spec_and_fmu_units(plant):
    t = check(plant_spec(plant, inject_failure_at=[])).table()
    assert "x_g" in t and "uniform [-8, 8] mm" in t and "[-0.008, 0.008]" in t
    assert "uniform [0, 360] deg" in t and "[0, 6.28319]" in t
    assert "m 30.5 (FMU default)" in t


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


def test_normal_beyond_the_fmu_minimum_is_refused_or_truncated(plant):
    # current.zeta >= 0 in the FMU: N(0.2, 0.3) would reach below it (every such run an FMU error).
    spec = plant_spec(plant, runs=200, seed=3, inject_failure_at=[],
                      parameters={"current.zeta": {"dist": "normal", "mean": 0.2, "std": 0.3}})
    with pytest.raises(SpecError, match=r"^parameters.current.zeta.truncate: .*\[0, inf\]"):
        check(spec)
    spec["parameters"]["current.zeta"]["truncate"] = True
    z = np.array([r["current.zeta"] for r in check(spec).samples()])
    assert (z >= 0).all()
    # A truncated normal's mean: mu + sigma phi(a) / (1 - Phi(a)), a = -mu / sigma.
    from scipy.stats import norm
    a = -0.2 / 0.3
    expected = 0.2 + 0.3 * norm.pdf(a) / (1 - norm.cdf(a))
    assert abs(z.mean() - expected) < 4 * z.std() / math.sqrt(len(z))


def test_outputs_are_written(tmp_path, campaign, serial):
    a = cmp.analyse(campaign, serial)
    cmp.write(campaign, a, tmp_path, report=False)
    back = pd.read_parquet(tmp_path / "results.parquet")
    pd.testing.assert_frame_equal(back, a["rows"], check_exact=True)
    pd.testing.assert_frame_equal(back[list(serial.columns)], serial, check_exact=True)
    csv = pd.read_csv(tmp_path / "results.csv", keep_default_na=False)
    assert len(csv) == 40 and list(csv.columns) == list(back.columns)
    s = pd.read_csv(tmp_path / "summary.csv")
    assert list(s["controller"]) == ["conventional", "smc"]
    assert list(s["errors"]) == [2, 2] and list(s["runs"]) == [20, 20] and list(s["judged"]) == [18, 18]
    for q in ("mean", "std", "p5", "p50", "p95"):
        assert math.isfinite(s[f"cross_track_rmse.{q}"][0])
    paired = pd.read_csv(tmp_path / "paired.csv")
    assert set(paired["metric"]) == {"cross_track_rmse", "max_depth_error", "time_to_complete", "energy"}
    assert (paired["pairs"] == 18).all()
    ranks = pd.read_csv(tmp_path / "sensitivity.csv")
    assert len(ranks) == 2 * 4 * 5 and ranks["rho"].between(-1, 1).any()


def test_criteria_judge_every_run_and_give_a_failure_probability(campaign, serial):
    # A depth criterion about at the median: some runs pass, some fail, independently recomputed.
    ok = serial[serial["status"] == "ok"]
    limit = float(ok["max_depth_error"].median())
    spec = mission_spec(campaign.fmu)
    spec["criteria"] = {"max_depth_error": {"max": limit * 100, "unit": "cm"},
                        "cross_track_rmse": {"max": 5.0}}
    c = check(spec)
    a = cmp.analyse(c, serial)
    rows = a["rows"]
    assert rows[serial["status"] == "error"]["passed"].isna().all()
    judged = rows[rows["passed"].notna()]
    expect = judged["max_depth_error"] <= limit * (1 + 1e-12)
    assert list(judged["passed"].astype(bool)) == list(expect)
    assert all("max_depth_error" in r and "cm" in r for r in judged[~expect]["fail_reasons"])
    from scipy.stats import beta
    for _, s in a["summary"].iterrows():
        g = judged[judged["controller"] == s["controller"]]
        k, n = int((~g["passed"].astype(bool)).sum()), len(g)
        assert s["failed_criteria"] == k and s["judged"] == n == 18 and s["p_fail"] == k / n
        # Clopper-Pearson from the beta quantiles.
        assert s["p_fail.low"] == pytest.approx(beta.ppf(0.025, k, n - k + 1) if k else 0.0, abs=1e-9)
        assert s["p_fail.high"] == pytest.approx(beta.ppf(0.975, k + 1, n - k) if k < n else 1.0, abs=1e-9)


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
    ({"parameters": {"x_g": {"low": -8, "high": 8, "unit": "deg"}}}, "parameters.x_g.unit", "not a unit of x_g"),
    ({"parameters": {"current.U_c0": {"low": 0, "high": 1, "unit": "mm"}}}, "parameters.current.U_c0.unit",
     "'mm' (m) is not a unit"),
    ({"parameters": {"m": {"low": -1, "high": 30}}}, "parameters.m.low", "outside the FMU's range"),
    ({"parameters": {"m": {"dist": "normal", "mean": 30, "std": 1}}}, "parameters.m.truncate", "truncate = true"),
    ({"parameters": {"x_g": {"dist": "normal", "mean": 0, "std": 1, "truncate": True}}}, "parameters.x_g.truncate",
     "nothing to truncate"),
    ({"parameters": {"m": {"low": 1, "high": 2, "truncate": True}}}, "parameters.m.truncate", "only for a normal"),
    ({"scenario": {"m": -3.0}}, "scenario.m", "outside the FMU's range"),
    ({"criteria": {"cross_track_rmse": {"max": 1, "unit": "s"}}}, "criteria.cross_track_rmse.unit", "not a unit"),
    ({"criteria": {"cross_track_rmsee": {"max": 1}}}, "criteria.cross_track_rmsee", "did you mean cross_track_rmse"),
    ({"criteria": {"energy": {"maximum": 1}}}, "criteria.energy.maximum", "unknown"),
    ({"criteria": {"completed": True}}, "criteria.completed", "no mission"),
    ({"sampling": "halton"}, "sampling", "random, sobol, lhs"),
    ({"sensitivity": {"method": "fast"}}, "sensitivity.method", "sobol"),
    ({"sampling": "lhs", "sensitivity": {"method": "sobol"}}, "sampling", "saltelli"),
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


def cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "auvfmu.campaign", *map(str, args)], cwd=ROOT,
                          env={"PYTHONPATH": str(ROOT / "python"), "PATH": "/usr/bin:/bin"},
                          capture_output=True, text=True, **kw)


def test_cli_runs_a_spec_file_and_exit_codes_tell_errors_and_failures(tmp_path, plant):
    spec = tmp_path / "small.toml"
    text = (f'fmu = "{plant}"\nruns = 3\nseed = 1\n[scenario]\nstop_time = 2.0\nstep = 0.5\n'
            '[parameters]\nX_uu = { dist = "uniform", percent = 10 }\n')
    spec.write_text(text)
    r = cli(spec, "--check")
    assert r.returncode == 0 and "uniform [-1.782, -1.458] kg/m" in r.stdout, r.stdout + r.stderr
    out = tmp_path / "out"
    r = cli(spec, "--out", out, "--serial", "--no-progress", "--no-report")
    assert r.returncode == 0, r.stderr
    df = pd.read_parquet(out / "results.parquet")
    assert list(df["status"]) == ["ok"] * 3 and df["passed"].all()
    # The same directory again: refused (no silent mix of two campaigns).
    r = cli(spec, "--out", out, "--serial", "--no-progress", "--no-report")
    assert r.returncode == 2 and "--resume" in r.stderr
    # Runs that error: exit 1.
    spec.write_text("inject_failure_at = [1]\n" + text)
    r = cli(spec, "--out", tmp_path / "o2", "--serial", "--no-progress", "--no-report")
    assert r.returncode == 1 and "1 of 3 runs errored" in r.stderr, r.stderr
    # A criterion no run meets: exit 0 by default, 4 with --fail-on-criteria.
    spec.write_text(text + "[criteria]\ncross_track_rmse = { max = 0.0, unit = \"mm\" }\n")
    r = cli(spec, "--out", tmp_path / "o3", "--serial", "--no-progress", "--no-report")
    assert r.returncode == 0 and "3 of 3 judged runs fail" in r.stdout, r.stdout
    r = cli(spec, "--out", tmp_path / "o4", "--serial", "--no-progress", "--no-report", "--fail-on-criteria")
    assert r.returncode == 4, r.stdout + r.stderr
