"""Monte-Carlo campaigns over the project's FMUs: `python -m auvfmu.campaign spec.toml`.

Reads a spec (see auvfmu.spec and campaigns/*.toml), checks it against the FMU's
modelDescription before any run, draws every sample up front (numpy default_rng(seed)), runs
each (sample, controller) pair as one fmpy task on Dask, and writes into the output directory:
- results.parquet, results.csv: one row per run (run_id, sample_id, controller, the sampled
  parameters, cross_track_rmse, max_depth_error, time_to_complete, energy, completed, status,
  message), in run order whatever order the workers finished in;
- summary.csv (also printed): per controller, runs, ok, failed, and mean, std, p5, p50, p95 of
  every metric over the runs that did not fail;
- rmse_hist.png (cross-track RMSE histogram per controller) and rmse_vs_<parameter>.png.

Scheduling: by default a LocalCluster with one single-threaded worker process per core,
started and closed here; `--scheduler tcp://HOST:8786` uses a running cluster instead (its
workers must be able to import auvfmu and read the FMU at the same path); `--serial` runs
in-process without Dask (the reference the tests compare against).
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import re
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from . import runner
from .spec import Campaign, SpecError, load

QUANTILES = [("p5", 0.05), ("p50", 0.50), ("p95", 0.95)]


def tasks(c: Campaign) -> list[runner.RunTask]:
    """Every (sample, controller) run, in run order: run_id = sample_id * controllers + k."""
    out = []
    samples = c.samples()
    for i, s in enumerate(samples):
        fmu_values = {k: v for k, v in s.items() if k != "buoyancy_excess_g"}
        for label, sets in c.controllers.items():
            values = {**c.scenario_values, **sets, **fmu_values}
            out.append(runner.RunTask(
                run_id=len(out), sample_id=i, controller=label, fmu=str(c.fmu), mode=c.mode,
                stop_time=c.stop_time, step=c.step, values=values,
                inject_failure=i in c.inject_failure_at, record=dict(s)))
    return out


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # the bar is a nicety, not a requirement
        return None
    return tqdm(total=total, unit="run", desc="campaign", file=sys.stderr, dynamic_ncols=True)


def run_serial(ts: list[runner.RunTask], progress: bool = False) -> list[dict]:
    bar = _progress(len(ts), progress)
    rows = []
    for t in ts:
        rows.append(runner.run(t))
        if bar:
            bar.update()
    if bar:
        bar.close()
    return rows


def local_cluster(workers: int | None = None):
    """A LocalCluster of single-threaded worker processes (default: one per core) and its client."""
    from dask.distributed import Client, LocalCluster

    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    return cluster, Client(cluster)


def _lost_row(t: runner.RunTask, e: Exception) -> dict:
    row = {"run_id": t.run_id, "sample_id": t.sample_id, "controller": t.controller, **t.record}
    row.update({m: math.nan for m in runner.METRICS})
    row.update({"completed": False, "status": "error",
                "message": f"task lost: {type(e).__name__}: {e}"})
    return row


def run_batch(ts: list[runner.RunTask]) -> list[dict]:
    """One Dask task: a few runs in order (runner.run never raises)."""
    return [runner.run(t) for t in ts]


def auto_batch(n_runs: int, n_workers: int) -> int:
    """Runs per Dask task: about 8 tasks per worker, at most 20 runs each (a task lost with a
    crashed worker takes its batch with it)."""
    return max(1, min(20, n_runs // (8 * max(1, n_workers))))


def run_dask(ts: list[runner.RunTask], scheduler: str | None = None, workers: int | None = None,
             progress: bool = False, client=None, batch: int | None = None) -> list[dict]:
    """Runs the tasks on a Dask cluster, `batch` runs per Dask task; a task lost with its worker
    gives error rows for its runs, the others are unaffected.

    `client`: an existing dask.distributed Client to use (left open); else a client to
    `scheduler`, else a LocalCluster of `workers` processes, both closed at the end."""
    from dask.distributed import Client, as_completed

    cluster = None
    own_client = client is None
    if client is not None:
        pass
    elif scheduler:
        client = Client(scheduler)
    else:
        cluster, client = local_cluster(workers)
    rows: list[dict | None] = [None] * len(ts)
    bar = _progress(len(ts), progress)
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or (workers or 1))
        size = batch or auto_batch(len(ts), n_workers)
        chunks = [list(range(i, min(i + size, len(ts)))) for i in range(0, len(ts), size)]
        # pure=False: random keys, so two campaigns on one scheduler never share results.
        futures = [client.submit(run_batch, [ts[i] for i in idx], pure=False) for idx in chunks]
        index = {f.key: idx for f, idx in zip(futures, chunks)}
        for fut in as_completed(futures):
            idx = index[fut.key]
            try:
                for i, row in zip(idx, fut.result()):
                    rows[i] = row
            except Exception as e:  # the worker died (segfault, out of memory) or Dask failed
                for i in idx:
                    rows[i] = _lost_row(ts[i], e)
            if bar:
                bar.update(len(idx))
    finally:
        if bar:
            bar.close()
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()
    return rows  # type: ignore[return-value]


def frame(c: Campaign, rows: list[dict]) -> pd.DataFrame:
    cols = ["run_id", "sample_id", "controller", *c.sampled_names]
    if "buoyancy_excess_g" in c.sampled_names:
        cols.append("B")
    cols += [*runner.METRICS, "completed", "status", "message"]
    df = pd.DataFrame(rows, columns=cols)
    df["completed"] = df["completed"].astype(bool)
    return df


def summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per controller: counts, then mean/std/p5/p50/p95 of each metric over the non-failed runs."""
    out = []
    for label, g in df.groupby("controller", sort=False):
        good = g[g["status"] != "error"]
        rec = {"controller": label, "runs": len(g), "ok": int((g["status"] == "ok").sum()),
               "incomplete": int((g["status"] == "incomplete").sum()),
               "failed": int((g["status"] == "error").sum())}
        for m in runner.METRICS:
            v = good[m].dropna().to_numpy(dtype=float)
            rec[f"{m}.mean"] = float(v.mean()) if v.size else math.nan
            rec[f"{m}.std"] = float(v.std(ddof=1)) if v.size > 1 else math.nan
            for q, p in QUANTILES:
                rec[f"{m}.{q}"] = float(np.quantile(v, p)) if v.size else math.nan
        out.append(rec)
    return pd.DataFrame(out)


def print_summary(s: pd.DataFrame, file=sys.stdout) -> None:
    for _, r in s.iterrows():
        print(f"{r['controller']}: {r['runs']} runs, {r['ok']} ok, {r['incomplete']} incomplete, "
              f"{r['failed']} failed", file=file)
        print(f"  {'metric':<18} {'mean':>11} {'std':>11} {'p5':>11} {'p50':>11} {'p95':>11}", file=file)
        for m in runner.METRICS:
            vals = [r[f"{m}.{k}"] for k in ("mean", "std", "p5", "p50", "p95")]
            print(f"  {m:<18} " + " ".join(f"{v:11.4g}" for v in vals), file=file)


def plots(c: Campaign, df: pd.DataFrame, out: Path) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    good = df[df["status"] != "error"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    data = [good[good["controller"] == k]["cross_track_rmse"].dropna() for k in c.controllers]
    finite = pd.concat(data) if data else pd.Series(dtype=float)
    bins = np.histogram_bin_edges(finite, bins=20) if len(finite) else 10
    for label, d in zip(c.controllers, data):
        ax.hist(d, bins=bins, alpha=0.6, label=f"{label} (n={len(d)})")
    ax.set_xlabel("cross-track RMSE [m]")
    ax.set_ylabel("runs")
    ax.set_title(f"{c.fmu.stem}: {c.scenario_name}, {c.runs} samples, seed {c.seed}")
    ax.legend()
    fig.tight_layout()
    p = out / "rmse_hist.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    written.append(p)
    for name in c.sampled_names:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for label in c.controllers:
            g = good[good["controller"] == label]
            ax.scatter(g[name], g["cross_track_rmse"], s=12, alpha=0.7, label=label)
        ax.set_xlabel(name)
        ax.set_ylabel("cross-track RMSE [m]")
        ax.legend()
        fig.tight_layout()
        p = out / f"rmse_vs_{re.sub(r'[^A-Za-z0-9_]+', '_', name)}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        written.append(p)
    return written


def run_campaign(c: Campaign, scheduler: str | None = None, workers: int | None = None,
                 serial: bool = False, progress: bool = False, client=None,
                 batch: int | None = None) -> pd.DataFrame:
    ts = tasks(c)
    if serial:
        rows = run_serial(ts, progress)
    else:
        rows = run_dask(ts, scheduler, workers or c.workers, progress, client=client, batch=batch)
    return frame(c, rows)


def write(c: Campaign, df: pd.DataFrame, out: Path, with_plots: bool = True) -> pd.DataFrame:
    out.mkdir(parents=True, exist_ok=True)
    df.to_parquet(out / "results.parquet", engine="pyarrow", index=False)
    df.to_csv(out / "results.csv", index=False)
    s = summary(df)
    s.to_csv(out / "summary.csv", index=False)
    if with_plots:
        plots(c, df, out)
    return s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m auvfmu.campaign", description=__doc__.splitlines()[0])
    ap.add_argument("spec", type=Path, help="campaign spec (TOML)")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786")
    ap.add_argument("--workers", type=int, help="LocalCluster workers (default: spec's workers, else one per core)")
    ap.add_argument("--serial", action="store_true", help="run in this process, without Dask")
    ap.add_argument("--out", type=Path, help="output directory (default: spec's output, else results/<spec name>)")
    ap.add_argument("--runs", type=int, help="override the spec's number of samples")
    ap.add_argument("--batch", type=int, help="runs per Dask task (default: ~8 tasks per worker, <= 20 runs)")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    try:
        c = load(a.spec, {"runs": a.runs} if a.runs is not None else None)
    except SpecError as e:
        print(f"error: spec {a.spec}: {e}", file=sys.stderr)
        return 2
    out = a.out or c.output or Path("results") / a.spec.stem
    n_ctrl = len(c.controllers)
    print(f"campaign {a.spec}: {c.fmu.name} ({c.mode}), {c.scenario_name}, {c.runs} samples x "
          f"{n_ctrl} controller(s) = {c.runs * n_ctrl} runs, seed {c.seed}, "
          f"sampled: {', '.join(c.sampled_names) or 'nothing'}")
    t0 = time.perf_counter()
    df = run_campaign(c, a.scheduler, a.workers, a.serial, progress=not a.no_progress, batch=a.batch)
    wall = time.perf_counter() - t0
    s = write(c, df, out, with_plots=not a.no_plots)
    print_summary(s)
    print(f"{len(df)} runs in {wall:.1f} s ({len(df) / wall:.1f} runs/s); results in {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
