"""Robust operation of the campaign tool (python/auvfmu):

- flat memory: one library load per process, many runs, RSS bounded per run (fmpy's unload after
  every run cost ~80 KB a run);
- Ctrl-C keeps the finished runs (Parquet parts), --resume completes the campaign to the same
  rows as an uninterrupted one, and a larger `runs` extends a finished campaign;
- an unreachable scheduler is a clear message at once (exit 3), workers without auvfmu get the
  runner shipped, a worker that cannot import it is named (exit 3); no temporary folder is left;
- Sobol' indices of the Saltelli design match the Ishigami function's analytic values;
- the report page renders offline in headless Chromium (screenshot checked for content).
"""

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from auvfmu import campaign as cmp  # noqa: E402
from auvfmu import stats  # noqa: E402
from auvfmu.spec import check  # noqa: E402


def env(tmp: Path | None = None, pythonpath: str | None = str(ROOT / "python")) -> dict:
    e = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root")}
    if pythonpath:
        e["PYTHONPATH"] = pythonpath
    if tmp is not None:
        e["TMPDIR"] = str(tmp)
    return e


def cli(*args, tmp=None, **kw):
    return subprocess.run([sys.executable, "-m", "auvfmu.campaign", *map(str, args)], cwd=ROOT,
                          env=env(tmp), capture_output=True, text=True, **kw)


MEMORY_PROBE = """
import sys, psutil
sys.path.insert(0, {python!r})
from auvfmu import runner, campaign as cmp
from auvfmu.spec import check
c = check({{"fmu": {fmu!r}, "runs": 800, "seed": 1, "controllers": ["conventional", "smc"],
           "scenario": {{"stop_time": 3.0, "step": 1.0}},
           "parameters": {{"X_uu": {{"percent": 25}}, "x_g": {{"low": -8, "high": 8, "unit": "mm"}}}}}})
ts = cmp.tasks(c)
p = psutil.Process()
for t in ts[:200]:
    runner.run(t)
r0 = p.memory_info().rss
for t in ts[200:]:
    assert runner.run(t)["status"] in ("ok", "incomplete")
print(len(ts) - 200, r0, p.memory_info().rss, runner.LOADS)
"""


def test_memory_is_flat_over_many_runs_with_one_load(fmu_path):
    code = MEMORY_PROBE.format(python=str(ROOT / "python"), fmu=str(fmu_path("AUVMission")))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env())
    assert r.returncode == 0, r.stderr
    n, r0, r1, loads = map(int, r.stdout.split())
    assert n == 1400 and loads == 1
    per_run = (r1 - r0) / n
    # Page-granular RSS: allow 2 KB a run (a reload per run cost ~80 KB; the measured growth is 0).
    assert per_run < 2048, f"{per_run / 1024:.2f} KB per run"


def test_workers_load_the_fmu_once(fmu_path):
    c = check({"fmu": str(fmu_path("AUVPlant")), "runs": 60, "seed": 2, "scenario": {"stop_time": 1.0, "step": 0.5},
               "parameters": {"X_uu": {"percent": 10}}})
    cluster, client = cmp.local_cluster(2)
    try:
        df = cmp.run_campaign(c, client=client, batch=3)
        info = client.run(lambda: __import__("auvfmu.runner").runner.loaded())
    finally:
        client.close()
        cluster.close()
    assert (df["status"] == "ok").all() and len(df) == 60
    assert sum(1 for i in info.values() if i["loads"] == 1) >= 1
    assert all(i["loads"] <= 1 for i in info.values()), info


def slow_spec(path: Path, fmu: Path, runs: int) -> Path:
    path.write_text(f'fmu = "{fmu}"\nruns = {runs}\nseed = 5\n[scenario]\nstop_time = 30.0\nstep = 0.1\n'
                    '[parameters]\nX_uu = { percent = 20 }\nx_g = { low = -5, high = 5, unit = "mm" }\n')
    return path


def test_ctrl_c_keeps_finished_runs_and_resume_completes_them(tmp_path, fmu_path):
    plant = fmu_path("AUVPlant")
    spec = slow_spec(tmp_path / "s.toml", plant, 200)
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-m", "auvfmu.campaign", str(spec), "--out", str(out), "--serial",
                          "--no-progress", "--no-report"], cwd=ROOT, env=env(tmp_path), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not list((out / "parts").glob("part-*.parquet")):
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "--resume" in err
    saved = pd.read_parquet(out / "results.parquet")
    assert 0 < len(saved) < 200, len(saved)
    r = cli(spec, "--out", out, "--serial", "--no-progress", "--no-report", "--resume", tmp=tmp_path)
    assert r.returncode == 0, r.stderr
    assert f"{200 - len(saved)} runs in" in r.stdout
    done = pd.read_parquet(out / "results.parquet")
    fresh = cmp.run_campaign(check({"fmu": str(plant), "runs": 200, "seed": 5,
                                    "scenario": {"stop_time": 30.0, "step": 0.1},
                                    "parameters": {"X_uu": {"percent": 20},
                                                   "x_g": {"low": -5, "high": 5, "unit": "mm"}}}), serial=True)
    pd.testing.assert_frame_equal(done[list(fresh.columns)], fresh, check_exact=True)
    # More runs extend the finished campaign: only the new samples run.
    spec.write_text(spec.read_text().replace("runs = 200", "runs = 230"))
    r = cli(spec, "--out", out, "--serial", "--no-progress", "--no-report", "--resume", tmp=tmp_path)
    assert r.returncode == 0 and "30 runs in" in r.stdout, r.stdout + r.stderr
    ext = pd.read_parquet(out / "results.parquet")
    assert list(ext["run_id"]) == list(range(230))
    pd.testing.assert_frame_equal(ext.iloc[:200].reset_index(drop=True), done, check_exact=True)
    # A changed distribution is another campaign: refused.
    spec.write_text(spec.read_text().replace("percent = 20", "percent = 30"))
    r = cli(spec, "--out", out, "--serial", "--no-progress", "--no-report", "--resume", tmp=tmp_path)
    assert r.returncode == 2 and "different campaign" in r.stderr
    assert not list(tmp_path.glob("auvfmu-*"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_scheduler_is_a_clear_message(tmp_path, fmu_path):
    spec = slow_spec(tmp_path / "s.toml", fmu_path("AUVPlant"), 4)
    t0 = time.time()
    r = cli(spec, "--out", tmp_path / "o", "--scheduler", f"tcp://127.0.0.1:{free_port()}", "--no-progress")
    assert r.returncode == 3, r.stderr
    assert "cannot reach the Dask scheduler" in r.stderr and "Connection refused" in r.stderr
    assert "Traceback" not in r.stderr
    assert time.time() - t0 < 25  # not Dask's 30 s connect timeout
    assert not (tmp_path / "o").exists()


def _start(args, cwd, e, log):
    return subprocess.Popen(args, cwd=cwd, env=e, stdout=log, stderr=subprocess.STDOUT)


def test_external_cluster_gets_the_runner_shipped_and_a_broken_worker_is_named(tmp_path, fmu_path):
    plant = fmu_path("AUVPlant")
    port = free_port()
    addr = f"tcp://127.0.0.1:{port}"
    bindir = Path(sys.executable).parent
    # Scheduler and worker started outside the repository, without auvfmu on their path (the
    # README's cluster steps), with their own TMPDIR to check for leftovers.
    wtmp = tmp_path / "wtmp"
    wtmp.mkdir()
    log = open(tmp_path / "cluster.log", "w")
    procs = [_start([str(bindir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                     "--no-dashboard"], tmp_path, env(wtmp, None), log)]
    try:
        deadline = time.time() + 30
        while time.time() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.2)
        procs.append(_start([str(bindir / "dask"), "worker", addr, "--nthreads", "1", "--no-dashboard"],
                            tmp_path, env(wtmp, None), log))
        spec = slow_spec(tmp_path / "s.toml", plant, 6)
        r = cli(spec, "--out", tmp_path / "o", "--scheduler", addr, "--no-progress", "--no-report", tmp=wtmp)
        assert r.returncode == 0, r.stderr + (tmp_path / "cluster.log").read_text()[-3000:]
        got = pd.read_parquet(tmp_path / "o" / "results.parquet")
        ref = cmp.run_campaign(check({"fmu": str(plant), "runs": 6, "seed": 5,
                                      "scenario": {"stop_time": 30.0, "step": 0.1},
                                      "parameters": {"X_uu": {"percent": 20},
                                                     "x_g": {"low": -5, "high": 5, "unit": "mm"}}}), serial=True)
        pd.testing.assert_frame_equal(got[list(ref.columns)], ref, check_exact=True)
        # A worker whose fmpy is broken: named, with its error, before any run.
        shadow = tmp_path / "shadow" / "fmpy"
        shadow.mkdir(parents=True)
        (shadow / "__init__.py").write_text("raise ImportError('this fmpy is broken on purpose')\n")
        procs.append(_start([str(bindir / "dask"), "worker", addr, "--nthreads", "1", "--no-dashboard"],
                            tmp_path, env(wtmp, str(tmp_path / "shadow")), log))
        from dask.distributed import Client
        with Client(addr, timeout="20s") as watch:
            watch.wait_for_workers(2, timeout=60)
        r = cli(spec, "--out", tmp_path / "o2", "--scheduler", addr, "--no-progress", "--no-report", tmp=wtmp)
        assert r.returncode == 3, r.stdout + r.stderr
        assert "1 of 2 Dask workers cannot import the campaign runner" in r.stderr, r.stderr
        assert "this fmpy is broken on purpose" in r.stderr
        assert "Traceback" not in r.stderr
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
        log.close()
    assert not list(wtmp.glob("auvfmu-*"))


def test_sobol_indices_of_the_saltelli_design_match_ishigami(plant_spec_dict):
    # Ishigami, x_k uniform on [-pi, pi]: S1 = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424, 0.2437.
    c = check(plant_spec_dict(runs=2048, sensitivity={"method": "sobol"},
                              parameters={n: {"low": -np.pi, "high": np.pi} for n in ("X_uu", "Y_vv", "Z_ww")}))
    assert c.sampling == "saltelli" and c.runs == 2048 * 5
    s = pd.DataFrame(c.samples())
    x1, x2, x3 = s["X_uu"], s["Y_vv"], s["Z_ww"]
    y = np.sin(x1) + 7 * np.sin(x2) ** 2 + 0.1 * x3 ** 4 * np.sin(x1)
    df = pd.DataFrame({"run_id": range(len(s)), "sample_id": range(len(s)), "controller": "default",
                       "status": "ok", "cross_track_rmse": y, "max_depth_error": y, "time_to_complete": y,
                       "energy": y, "completed": True})
    table, notes = stats.sobol_indices(c, df)
    t = table[table["metric"] == "cross_track_rmse"].set_index("parameter")
    assert t["S1"].to_numpy() == pytest.approx([0.3139, 0.4424, 0.0], abs=0.04)
    assert t["ST"].to_numpy() == pytest.approx([0.5576, 0.4424, 0.2437], abs=0.04)
    assert (t["S1_conf"] > 0).all() and (t["S1_conf"] < 0.1).all()


@pytest.fixture
def plant_spec_dict(fmu_path):
    def make(**extra):
        return {"fmu": str(fmu_path("AUVPlant")), "seed": 3, "scenario": {"stop_time": 1.0, "step": 0.5}, **extra}
    return make


def chromium() -> str:
    exe = shutil.which("chromium")
    if exe is None:
        subprocess.run(["apt-get", "update", "-q"], check=True, capture_output=True)
        subprocess.run(["apt-get", "install", "-y", "-q", "chromium"], check=True, capture_output=True,
                       env={**os.environ, "DEBIAN_FRONTEND": "noninteractive"})
        exe = shutil.which("chromium")
    assert exe, "chromium could not be installed"
    return exe


def test_report_page_renders_offline(tmp_path, fmu_path):
    spec = tmp_path / "report.toml"
    spec.write_text(f'fmu = "{fmu_path("AUVMission")}"\nruns = 4\nseed = 11\ncontrollers = ["conventional", "smc"]\n'
                    '[scenario]\nname = "two short legs"\n"lawnmower.legs" = 2\n"lawnmower.leg_length" = 40.0\n'
                    'stop_time = 200.0\nstep = 1.0\n'
                    '[parameters]\nX_uu = { percent = 25 }\nx_g = { low = -8, high = 8, unit = "mm" }\n'
                    '"current.U_c0" = { low = 0.0, high = 0.4 }\n'
                    '[criteria]\ncross_track_rmse = { max = 30, unit = "cm" }\n'
                    'max_depth_error = { max = 5, unit = "cm" }\n'
                    '[sensitivity]\nmethod = "sobol"\n[report]\nworst_runs = 2\n')
    out = tmp_path / "out"
    r = cli(spec, "--out", out, "--serial", "--no-progress", tmp=tmp_path)
    assert r.returncode == 0, r.stderr
    page = (out / "report.html").read_text()
    assert "<script" not in page and "http://" not in page and "https://" not in page  # offline
    for title in ("Distributions per controller", "Paired differences", "Metrics against the varied parameters",
                  "Worst runs' trajectories", "Sensitivity: rank correlations", "Sensitivity: Sobol' indices"):
        assert f"<h2>{title}</h2>" in page, title
    assert page.count("data:image/png;base64,") == 6
    sob = pd.read_csv(out / "sobol.csv")
    assert set(sob["parameter"]) == {"X_uu", "x_g", "current.U_c0"} and sob["ST_conf"].notna().all()
    trajs = sorted((out / "trajectories").glob("run-*.csv"))
    assert len(trajs) == 4  # 2 worst samples x 2 controllers
    tr = pd.read_csv(trajs[0])
    assert {"t", "x", "y", "z", "delta_s1"} <= set(tr.columns) and tr["t"].iloc[-1] > 50
    shot = tmp_path / "report.png"
    r = subprocess.run([chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                        "--disable-component-update", "--disable-sync", "--no-first-run",
                        f"--user-data-dir={tmp_path / 'chrome'}", "--window-size=1400,4200",
                        f"--screenshot={shot}", (out / "report.html").as_uri()],
                       capture_output=True, text=True, timeout=120)
    assert shot.is_file(), r.stderr
    from PIL import Image
    img = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert img.shape == (4200, 1400)
    # Content down the page (figures, not a blank or error page): dark pixels in most bands.
    bands = [img[i:i + 300] for i in range(0, 4200, 300)]
    inked = sum(1 for b in bands if (b < 128).mean() > 0.002)
    assert inked >= 10, inked
    if os.environ.get("AUVFMU_KEEP_SCREENSHOT"):
        shutil.copy(shot, os.environ["AUVFMU_KEEP_SCREENSHOT"])


def test_runs_lost_with_a_worker_run_again_on_resume(tmp_path):
    from auvfmu.store import Store
    st = Store(tmp_path / "o")
    st.start("abc", 3, "spec.toml", resume=False, overwrite=False)
    cols = ["run_id", "status", "message"]
    st.write_part([{"run_id": 0, "status": "ok", "message": ""},
                   {"run_id": 1, "status": "error", "message": "task lost: KilledWorker: ..."},
                   {"run_id": 2, "status": "error", "message": "FMU: refused"}], cols)
    assert st.done_ids() == {0, 2}
    time.sleep(0.01)
    st.write_part([{"run_id": 1, "status": "ok", "message": ""}], cols)
    assert st.done_ids() == {0, 1, 2}
    assert list(st.read()["status"]) == ["ok", "ok", "error"]
    with pytest.raises(Exception, match="different campaign"):
        Store(tmp_path / "o").start("xyz", 3, "spec.toml", resume=True, overwrite=False)
