"""Campaign throughput and memory: runs per second serially and with 1 and 2 Dask workers (the
speed-up of 2 workers over one serial process is the figure of merit), RSS per run of the runner
(one library load per process) against loading the FMU for every run (what fmpy's
freeInstance() does), and with --sweeps how the cost grows with N and with the mission length.

The runs: AUVMission's standard lawnmower (its defaults) if dist/AUVMission.fmu exists; else a
stand-in, AUVPlant open loop from trim for 780 s (the nominal survey's duration, MODEL.md 10),
with X_uu, buoyancy and x_g sampled and communication steps of 1 s (the plant's internal RK4
grid of 0.01 s is the same whatever the step). Cluster start-up is timed apart from the runs
(each measurement reuses one LocalCluster); the serial line is the same runs in-process.

    python benchmarks/campaign_scaling.py [--runs 1000] [--memory-runs 2000] [--sweeps [--quick]]
    python benchmarks/campaign_scaling.py --two-workers-only --runs 10000 [--repeat 2]

--two-workers-only times the 2-worker case alone (one LocalCluster, the 20-run warm-up, then
the runs, each of --repeat times), with each worker's CPU seconds: at 10 000 runs the serial
and 1-worker cases would add about 450 s.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "python"))

from auvfmu import campaign as cmp  # noqa: E402
from auvfmu.spec import check  # noqa: E402

NOMINAL_SURVEY_S = 780.0


def dist_dir() -> Path:
    return Path(os.environ.get("AUV_FMU_DIST", ROOT / "dist"))


def spec(runs: int, length: float | None = None, legs: int | None = None) -> tuple[dict, str]:
    """(spec dict, description). `length`: simulated seconds of the plant stand-in (None: the
    nominal survey); `legs`: survey legs of AUVMission (None: its default, 6)."""
    params = {
        "X_uu": {"dist": "uniform", "percent": 25},
        "buoyancy_excess_g": {"dist": "uniform", "low": 100, "high": 1000},
        "x_g": {"dist": "uniform", "low": -8, "high": 8, "unit": "mm"},
    }
    mission = dist_dir() / "AUVMission.fmu"
    if mission.exists():
        scen = {"step": 1.0, "stop_time": 6000.0}
        if legs is not None:
            scen["lawnmower.legs"] = legs
        return ({"fmu": str(mission), "runs": runs, "seed": 1, "parameters": params, "scenario": scen},
                "AUVMission, standard lawnmower" + (f" with {legs} legs" if legs else ""))
    length = length or NOMINAL_SURVEY_S
    return ({"fmu": str(dist_dir() / "AUVPlant.fmu"), "runs": runs, "seed": 1, "parameters": params,
             "scenario": {"stop_time": length, "step": 1.0}},
            f"AUVPlant open loop {length:.0f} s (stand-in: AUVMission.fmu not in dist)")


def timed(c, client=None, serial=False, batch=None) -> tuple[float, int]:
    t0 = time.perf_counter()
    df = cmp.run_campaign(c, serial=serial, client=client, batch=batch)
    return time.perf_counter() - t0, int((df["status"] == "error").sum())


def cpu_seconds() -> dict:
    """CPU time (user + system) of this process and of each of its child processes (the
    LocalCluster's nannies and workers): what the work costs whatever else loads the machine."""
    import psutil
    me = psutil.Process()
    out = {}
    for p in [me, *me.children(recursive=True)]:
        try:
            t = p.cpu_times()
            out[p.pid] = t.user + t.system
        except psutil.Error:
            pass
    return out


def _rss() -> int:
    import psutil
    return psutil.Process().memory_info().rss


def fit(xs, ys) -> tuple[float, float, float]:
    """(slope, intercept, R^2) of a least-squares line."""
    x, y = np.asarray(xs, float), np.asarray(ys, float)
    a, b = np.polyfit(x, y, 1)
    r2 = 1 - ((y - (a * x + b)) ** 2).sum() / ((y - y.mean()) ** 2).sum()
    return a, b, r2


MEMORY_PROBE = """
import sys, psutil
sys.path.insert(0, {python!r})
from auvfmu import runner, campaign as cmp
from auvfmu.spec import check
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
c = check({{"fmu": {fmu!r}, "runs": {n} + 200, "seed": 1, "scenario": {{"stop_time": 3.0, "step": 1.0}},
           "parameters": {{"X_uu": {{"percent": 25}}}}}})
ts = cmp.tasks(c)
p = psutil.Process()
if {reload!r}:
    # Load per run: a fresh FMU2Slave (dlopen) and fmpy's freeInstance() (dlclose) every run.
    md = read_model_description({fmu!r})
    import atexit, shutil, tempfile
    d = extract({fmu!r}, unzipdir=tempfile.mkdtemp(prefix="auvfmu-bench-"))
    atexit.register(shutil.rmtree, d, True)
    def one(t):
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        for k in range(3):
            s.doStep(currentCommunicationPoint=float(k), communicationStepSize=1.0)
        s.terminate()
        s.freeInstance()
else:
    one = runner.run
for t in ts[:200]:
    one(t)
r0 = p.memory_info().rss
import time
t0 = time.perf_counter()
for t in ts[200:]:
    one(t)
print(r0, p.memory_info().rss, time.perf_counter() - t0)
"""


def memory(n: int) -> None:
    """RSS growth per run in a fresh process: the runner against a load per run."""
    import subprocess
    fmu = dist_dir() / ("AUVMission.fmu" if (dist_dir() / "AUVMission.fmu").exists() else "AUVPlant.fmu")
    res = {}
    for reload in (False, True):
        code = MEMORY_PROBE.format(python=str(ROOT / "python"), fmu=str(fmu), n=n, reload=reload)
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        r0, r1, wall = r.stdout.split()
        res[reload] = (int(r1) - int(r0)) / 1024 / n
        what = "load per run (fmpy freeInstance)" if reload else "runner, one load per process"
        print(f"  {what:<34}: RSS {int(r0) / 1e6:6.1f} -> {int(r1) / 1e6:6.1f} MB over {n} runs of {fmu.stem} "
              f"(3 s each) = {res[reload]:.2f} KB/run, {float(wall) / n * 1e3:.2f} ms/run")


def two_workers(runs: int, repeat: int) -> None:
    """The 2-worker line alone: one LocalCluster of 2 workers, a 20-run warm-up (each worker
    loads the FMU), then `repeat` timings of the runs on it."""
    s, what = spec(runs)
    c = check(s)
    print(f"runs: {what}, {runs} runs, 2 workers only")
    cluster, client = cmp.local_cluster(2)
    try:
        client.wait_for_workers(2)
        timed(check(spec(20)[0]), client)
        for _ in range(repeat):
            cpu0 = cpu_seconds()
            wall, failed = timed(c, client)
            cpu1 = cpu_seconds()
            used = {pid: cpu1[pid] - cpu0[pid] for pid in cpu0 if pid in cpu1}
            main_cpu = used.pop(os.getpid())
            print(f"  2 workers: {wall:7.2f} s  {runs / wall:6.1f} runs/s  ({failed} failed); CPU s: "
                  f"client+scheduler {main_cpu:.2f}, per child process "
                  + ", ".join(f"{v:.2f}" for v in sorted(used.values(), reverse=True) if v > 0.05)
                  + f"; load average {os.getloadavg()[0]:.2f}")
    finally:
        client.close()
        cluster.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000, help="runs of the throughput comparison")
    ap.add_argument("--memory-runs", type=int, default=2000, help="runs of the RSS measurement (0: skip)")
    ap.add_argument("--sweeps", action="store_true", help="also the cost against N and mission length")
    ap.add_argument("--quick", action="store_true", help="smaller scaling sweeps")
    ap.add_argument("--target", type=int, default=0,
                    help="(benchmarks/run_all.py) 0: no sweeps; N > 0: sweeps as with --sweeps")
    ap.add_argument("--two-workers-only", action="store_true",
                    help="only the 2-worker timing (no memory, serial, 1-worker or sweeps)")
    ap.add_argument("--repeat", type=int, default=1, help="timings of --two-workers-only on one cluster")
    a = ap.parse_args(argv)
    if a.two_workers_only:
        print(f"load average before: {os.getloadavg()[0]:.2f} (2 cores)")
        two_workers(a.runs, a.repeat)
        return 0
    a.sweeps = a.sweeps or a.target > 0
    print(f"load average before: {os.getloadavg()[0]:.2f} (2 cores)")
    if a.memory_runs:
        print("memory:")
        memory(a.memory_runs)

    s, what = spec(a.runs)
    c = check(s)
    print(f"runs: {what}, {a.runs} runs")
    cpu0 = cpu_seconds()
    wall, failed = timed(c, serial=True)
    serial_cpu = cpu_seconds()[os.getpid()] - cpu0[os.getpid()]
    serial_rate = a.runs / wall
    print(f"  serial (no Dask)  : {wall:6.2f} s  {serial_rate:6.1f} runs/s  ({failed} failed; CPU {serial_cpu:.2f} s)")
    rates = {}
    for n in (1, 2):
        t0 = time.perf_counter()
        cluster, client = cmp.local_cluster(n)
        client.wait_for_workers(n)
        start = time.perf_counter() - t0
        if n == 2:
            timed(check(spec(20)[0]), client)  # warm-up: each worker loads the FMU
            rss0 = client.run(_rss)
        cpu0 = cpu_seconds()
        wall, failed = timed(c, client)
        cpu1 = cpu_seconds()
        rates[n] = a.runs / wall
        used = {pid: cpu1[pid] - cpu0[pid] for pid in cpu0 if pid in cpu1}
        main_cpu = used.pop(os.getpid())
        busiest = max(used.values())
        print(f"  {n} worker(s) CPU: client+scheduler {main_cpu:.2f} s, per child process "
              + ", ".join(f"{v:.2f}" for v in sorted(used.values(), reverse=True) if v > 0.05)
              + f" s; on {n} idle cores the wall would be about max(busiest worker, client) = "
              f"{max(busiest, main_cpu):.2f} s, {serial_cpu / max(busiest, main_cpu):.2f}x the serial CPU time")
        if n == 2:
            rss1 = client.run(_rss)
            per = ", ".join(f"{(rss1[w] - rss0[w]) / 1e6:+.2f} MB ({(rss1[w] - rss0[w]) / 1024 / (a.runs / 2):.2f} KB/run)"
                            for w in sorted(rss0))
            print(f"  worker RSS over the {a.runs} runs (about {a.runs // 2} each): {per}")
        print(f"  {n} worker(s)       : {wall:6.2f} s  {rates[n]:6.1f} runs/s  ({failed} failed; "
              f"cluster start {start:.1f} s, not included)")
        if n == 1:
            w1, _ = timed(c, client, batch=1)
            print(f"  1 worker, 1 run/task: {w1:6.2f} s  {a.runs / w1:6.1f} runs/s  (Dask's per-task cost)")
            client.close()
            cluster.close()
    print(f"  speed-up 2 workers vs serial: {rates[2] / serial_rate:.2f}; 2 vs 1 worker: {rates[2] / rates[1]:.2f}")
    t0 = time.perf_counter()
    cmp.run_campaign(c, workers=2)
    w2 = time.perf_counter() - t0
    print(f"  2 workers, cluster started and closed in the timing (what a user waits): {w2:6.2f} s, "
          f"speed-up vs serial {a.runs / w2 / serial_rate:.2f}")
    print(f"  load average now: {os.getloadavg()[0]:.2f}")

    try:
        if not a.sweeps:
            return 0
        ns = [25, 50, 100, 200] if a.quick else [50, 100, 200, 400]
        walls = [timed(check(spec(n)[0]), client)[0] for n in ns]
        slope, icpt, r2 = fit(ns, walls)
        print("cost vs N (2 workers): " + ", ".join(f"N={n}: {w:.2f} s" for n, w in zip(ns, walls)))
        print(f"  line: {slope * 1e3:.1f} ms/run + {icpt:.2f} s, R^2 = {r2:.4f}")

        n_len = 50 if a.quick else 100
        if (dist_dir() / "AUVMission.fmu").exists():
            # Mission length through the number of legs; the simulated time is what the runs took.
            lengths, lwalls = [], []
            for legs in (1, 2, 4, 8, 12):
                t0 = time.perf_counter()
                df = cmp.run_campaign(check(spec(n_len, legs=legs)[0]), client=client)
                lwalls.append(time.perf_counter() - t0)
                lengths.append(float(df["time_to_complete"].mean()))
        else:
            base = NOMINAL_SURVEY_S
            lengths = [base / 4, base / 2, base, 2 * base]
            lwalls = [timed(check(spec(n_len, L)[0]), client)[0] for L in lengths]
        lslope, licpt, lr2 = fit(lengths, lwalls)
        print(f"cost vs mission length ({n_len} runs, 2 workers): "
              + ", ".join(f"{L:.0f} s: {w:.2f} s" for L, w in zip(lengths, lwalls)))
        print(f"  line: {lslope * 1e3 / n_len:.3f} ms per simulated second per run + {licpt:.2f} s, R^2 = {lr2:.4f}")

    finally:
        client.close()
        cluster.close()
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
