"""Monte-Carlo campaigns over the project's FMUs: `python -m auvfmu.campaign spec.toml`.

Reads a spec (see auvfmu.spec and campaigns/*.toml) and checks it completely against the FMU's
modelDescription before any run (`--check` prints the resolved table and stops). Run i's sample
depends only on the seed and i (auvfmu.sampling), each (sample, controller) pair is one run, and
runs go to Dask workers in batches; every finished batch is written at once as a Parquet part
(auvfmu.store), so Ctrl-C keeps what is done and `--resume` continues. Each run is judged on
every criterion of the spec (auvfmu.stats). Output directory:
- results.parquet, results.csv: one row per run (run_id, sample_id, controller, the sampled
  parameters in FMU units, the metrics, completed, status, message, passed, fail_reasons), in
  run order;
- summary.csv (also printed): per controller, runs, errors, failure probability with its 95 %
  Clopper-Pearson interval, metric statistics over the finished runs; paired.csv (per sample,
  other controller minus the first), sensitivity.csv (Spearman), sobol.csv (if asked);
- report.html (offline, plots in the spec's units; auvfmu.report) and trajectories/ (the worst
  runs re-run with every output recorded).

Exit code: 0 all runs ran (and, with --fail-on-criteria, passed); 1 some runs errored; 2 bad
spec or output directory; 3 cluster problem (unreachable scheduler, workers without the runner);
4 runs failed criteria (only with --fail-on-criteria); 130 interrupted (what finished is saved).

Scheduling: by default a LocalCluster with one single-threaded worker process per core;
`--scheduler tcp://HOST:8786` uses a running cluster (checked first: auvfmu.cluster, which ships
the runner to workers that lack it); `--serial` runs in this process without Dask.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import pandas as pd

from . import runner, stats
from .cluster import ClusterError, connect, local_cluster, prepare_workers
from .spec import DERIVED, Campaign, SpecError, load
from .store import Store, StoreError

EXIT_OK, EXIT_ERRORS, EXIT_SPEC, EXIT_CLUSTER, EXIT_CRITERIA, EXIT_INTERRUPTED = 0, 1, 2, 3, 4, 130


def columns(c: Campaign) -> list[str]:
    cols = ["run_id", "sample_id", "controller", *c.sampled_names]
    cols += [v for k, v in DERIVED.items() if k in c.sampled_names]
    return cols + [*runner.METRICS, "completed", "status", "message"]


def tasks(c: Campaign, lo: int = 0, hi: int | None = None, skip: set | None = None,
          trajectory: bool = False) -> list[runner.RunTask]:
    """The runs of samples lo..hi-1, in run order: run_id = sample_id * controllers + k."""
    out = []
    hi = c.runs if hi is None else hi
    n_ctrl = len(c.controllers)
    for i, s in zip(range(lo, hi), c.samples(lo, hi)):
        fmu_values = {k: v for k, v in s.items() if k not in DERIVED}
        for k, (label, sets) in enumerate(c.controllers.items()):
            run_id = i * n_ctrl + k
            if skip and run_id in skip:
                continue
            values = {**c.scenario_values, **sets, **fmu_values}
            out.append(runner.RunTask(
                run_id=run_id, sample_id=i, controller=label, fmu=str(c.fmu), mode=c.mode,
                stop_time=c.stop_time, step=c.step, values=values,
                inject_failure=i in c.inject_failure_at, record=dict(s), trajectory=trajectory))
    return out


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # the bar is a nicety, not a requirement
        return None
    return tqdm(total=total, unit="run", desc="campaign", file=sys.stderr, dynamic_ncols=True)


def _lost_row(t: runner.RunTask, e: Exception) -> dict:
    row = {"run_id": t.run_id, "sample_id": t.sample_id, "controller": t.controller, **t.record}
    row.update({m: math.nan for m in runner.METRICS})
    row.update({"completed": False, "status": "error",
                "message": f"task lost: {type(e).__name__}: {e}"})
    return row


run_batch = runner.run_batch  # what a Dask task runs: workers import only auvfmu.runner (fmpy)


def auto_batch(n_runs: int, n_workers: int) -> int:
    """Runs per Dask task: about 8 tasks per worker, at most 20 runs each (a task lost with a
    crashed worker takes its batch with it; a batch is also the unit of writing)."""
    return max(1, min(20, n_runs // (8 * max(1, n_workers))))


def run_serial(ts: list[runner.RunTask], on_rows, progress: bool = False, batch: int = 20) -> None:
    bar = _progress(len(ts), progress)
    try:
        for i in range(0, len(ts), batch):
            on_rows(run_batch(ts[i:i + batch]))
            if bar:
                bar.update(min(batch, len(ts) - i))
    finally:
        if bar:
            bar.close()


def run_dask(ts: list[runner.RunTask], on_rows, scheduler: str | None = None, workers: int | None = None,
             progress: bool = False, client=None, batch: int | None = None) -> None:
    """Runs the tasks on a Dask cluster, `batch` runs per Dask task, giving each finished batch's
    rows to on_rows; a task lost with its worker gives error rows for its runs.

    `client`: an existing dask.distributed Client to use (left open); else a client to
    `scheduler` (checked first), else a LocalCluster of `workers` processes, both closed at the
    end (also on Ctrl-C, after which the unfinished tasks are cancelled)."""
    from dask.distributed import as_completed

    cluster = None
    own_client = client is None
    if client is not None:
        pass
    elif scheduler:
        client = connect(scheduler)
    else:
        cluster, client = local_cluster(workers)
    bar = None
    pending: dict = {}
    try:
        n_workers = prepare_workers(client, ts[0].fmu) if (scheduler and ts) else max(
            1, len(client.scheduler_info().get("workers", {})) or (workers or 1))
        size = batch or auto_batch(len(ts), n_workers)
        chunks = [ts[i:i + size] for i in range(0, len(ts), size)]
        bar = _progress(len(ts), progress)
        # pure=False: random keys, so two campaigns on one scheduler never share results.
        futures = [client.submit(run_batch, chunk, pure=False) for chunk in chunks]
        pending = {f.key: (f, chunk) for f, chunk in zip(futures, chunks)}
        done = as_completed(futures)
        del futures  # only `pending` holds them: a finished batch's result is released at once
        for fut in done:
            _, chunk = pending.pop(fut.key)
            try:
                rows = fut.result()
            except Exception as e:  # the worker died (segfault, out of memory) or Dask failed
                rows = [_lost_row(t, e) for t in chunk]
            fut.release()
            del fut
            on_rows(rows)
            if bar:
                bar.update(len(chunk))
    finally:
        if bar:
            bar.close()
        for f, _ in pending.values():
            f.cancel()
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()


def frame(c: Campaign, rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows, columns=columns(c))
    df["completed"] = df["completed"].astype(bool)
    return df.sort_values("run_id").reset_index(drop=True)


def run_campaign(c: Campaign, scheduler: str | None = None, workers: int | None = None,
                 serial: bool = False, progress: bool = False, client=None,
                 batch: int | None = None, on_rows=None, skip: set | None = None) -> pd.DataFrame:
    """Runs the campaign (the runs not in `skip`) and returns its rows in run order; `on_rows`
    also gets each finished batch (the store writes it)."""
    ts = tasks(c, skip=skip)
    rows: list[dict] = []

    def collect(batch_rows):
        rows.extend(batch_rows)
        if on_rows:
            on_rows(batch_rows)

    if not ts:
        return frame(c, [])
    if serial:
        run_serial(ts, collect, progress, batch or 20)
    else:
        run_dask(ts, collect, scheduler, workers or c.workers, progress, client=client, batch=batch)
    return frame(c, rows)


def analyse(c: Campaign, df: pd.DataFrame) -> dict:
    """Judged rows and every table of the summary."""
    df = stats.judge(c, df)
    sobol, notes = stats.sobol_indices(c, df)
    return {"rows": df, "summary": stats.summary(c, df), "paired": stats.paired(c, df),
            "ranks": stats.rank_correlations(c, df), "sobol": sobol, "notes": notes}


def worst_samples(c: Campaign, df: pd.DataFrame, k: int) -> list[int]:
    """The k samples whose worst run is furthest beyond the criteria (an incomplete run counts as
    worst); without criteria, the largest cross-track RMSE."""
    def score(r) -> float:
        if r["status"] == "error":
            return -math.inf
        s = 0.0 if r["completed"] or not c.require_complete else 1e9
        for crit in c.criteria:
            v = r[crit.metric]
            if crit.max is not None and math.isfinite(v) and crit.max > 0:
                s = max(s, v / crit.max)
        if not c.criteria:
            s = max(s, r["cross_track_rmse"] if math.isfinite(r["cross_track_rmse"]) else 0.0)
        return s
    if k <= 0 or df.empty:
        return []
    sc = df.assign(score=[score(r) for r in df.to_dict("records")])
    sc = sc[sc["score"] > -math.inf]
    by_sample = sc.groupby("sample_id")["score"].max().sort_values(ascending=False, kind="stable")
    return [int(i) for i in by_sample.index[:k]]


def trajectories(c: Campaign, samples: list[int], out: Path) -> dict:
    """Re-runs the given samples with every controller in this process, recording the outputs;
    writes trajectories/run-<id>.csv and returns {run_id: DataFrame}."""
    out_dir = out / "trajectories"
    out_dir.mkdir(parents=True, exist_ok=True)
    res = {}
    for i in samples:
        for t in tasks(c, i, i + 1, trajectory=True):
            row = runner.run(t)
            tr = pd.DataFrame(row.get("trajectory") or [])
            tr.to_csv(out_dir / f"run-{t.run_id:07d}.csv", index=False)
            res[t.run_id] = tr
    runner.clear_cache()
    return res


def print_summary(c: Campaign, a: dict, file=sys.stdout) -> None:
    s = a["summary"]
    units = {"cross_track_rmse": "m", "max_depth_error": "m", "time_to_complete": "s", "energy": "J"}
    crit = "; ".join([x.describe() for x in c.criteria] + (["mission complete"] if c.require_complete else []))
    print(f"criteria: {crit or 'none'}", file=file)
    for _, r in s.iterrows():
        p = (f"P(fail) = {r['p_fail']:.3f} [{r['p_fail.low']:.3f}, {r['p_fail.high']:.3f}] (95 % exact)"
             if r["judged"] else "P(fail) = n/a")
        print(f"{r['controller']}: {r['runs']} runs, {r['ok']} ok, {r['incomplete']} incomplete, "
              f"{r['errors']} errors; {r['failed_criteria']} of {r['judged']} judged runs fail the "
              f"criteria, {p}", file=file)
        print(f"  {'metric (finished runs)':<26} {'mean':>11} {'std':>11} {'p5':>11} {'p50':>11} {'p95':>11}",
              file=file)
        for m in runner.METRICS:
            vals = [r[f"{m}.{k}"] for k in ("mean", "std", "p5", "p50", "p95")]
            print(f"  {m + ' [' + units[m] + ']':<26} " + " ".join(f"{v:11.4g}" for v in vals), file=file)
    pr = a["paired"]
    if not pr.empty:
        print("paired (same samples), mean difference [95 % CI], Wilcoxon p:", file=file)
        for _, r in pr.iterrows():
            if r["pairs"] >= 2:
                print(f"  {r['comparison']:<26} {r['metric'] + ' [' + units[r['metric']] + ']':<24} "
                      f"{r['mean']:+.4g} [{r['low']:+.4g}, {r['high']:+.4g}] over {r['pairs']} pairs, "
                      f"p = {r['wilcoxon_p']:.2g}", file=file)
    for n in a["notes"]:
        print(f"sensitivity: {n}", file=file)


def write(c: Campaign, a: dict, out: Path, report: bool = True, elapsed: float | None = None) -> None:
    out.mkdir(parents=True, exist_ok=True)
    df = a["rows"]
    df.to_parquet(out / "results.parquet", engine="pyarrow", index=False)
    df.to_csv(out / "results.csv", index=False)
    a["summary"].to_csv(out / "summary.csv", index=False)
    a["paired"].to_csv(out / "paired.csv", index=False)
    a["ranks"].to_csv(out / "sensitivity.csv", index=False)
    if not a["sobol"].empty:
        a["sobol"].to_csv(out / "sobol.csv", index=False)
    if report:
        from . import report as rep
        trajs = trajectories(c, worst_samples(c, df, c.worst_runs), out)
        rep.write(c, a, trajs, out / "report.html", elapsed=elapsed)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m auvfmu.campaign", description=__doc__.splitlines()[0],
                                 epilog="exit codes: 0 ok, 1 runs errored, 2 bad spec/output, 3 cluster, "
                                        "4 runs failed criteria (--fail-on-criteria), 130 interrupted")
    ap.add_argument("spec", type=Path, help="campaign spec (TOML)")
    ap.add_argument("--check", action="store_true", help="check the spec, print the resolved table, run nothing")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786")
    ap.add_argument("--workers", type=int, help="LocalCluster workers (default: spec's workers, else one per core)")
    ap.add_argument("--serial", action="store_true", help="run in this process, without Dask")
    ap.add_argument("--out", type=Path, help="output directory (default: spec's output, else results/<spec name>)")
    ap.add_argument("--runs", type=int, help="override the spec's number of samples (more: extends a campaign)")
    ap.add_argument("--resume", action="store_true", help="continue the campaign in --out: run only what is missing")
    ap.add_argument("--overwrite", action="store_true", help="replace the results in --out")
    ap.add_argument("--fail-on-criteria", action="store_true", help="exit 4 when runs fail the spec's criteria")
    ap.add_argument("--batch", type=int, help="runs per Dask task (default: ~8 tasks per worker, <= 20 runs)")
    ap.add_argument("--no-report", action="store_true", help="no report.html and trajectories")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    try:
        c = load(a.spec, {"runs": a.runs} if a.runs is not None else None)
    except SpecError as e:
        print(f"error: spec {a.spec}: {e}", file=sys.stderr)
        return EXIT_SPEC
    if a.check:
        print(c.table())
        return EXIT_OK
    out = a.out or c.output or Path("results") / a.spec.stem
    store = Store(out)
    try:
        store.start(c.fingerprint(), c.runs, str(a.spec), a.resume, a.overwrite)
    except StoreError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_SPEC
    done = store.done_ids() if a.resume else set()
    n_ctrl = len(c.controllers)
    total = c.runs * n_ctrl
    print(f"campaign {a.spec}: {c.fmu.name} ({c.mode}), {c.scenario_name}, {c.runs} samples x "
          f"{n_ctrl} controller(s) = {total} runs, seed {c.seed}, design {c.sampling}, "
          f"sampled: {', '.join(c.sampled_names) or 'nothing'}"
          + (f"; resuming: {len(done & set(range(total)))} done" if a.resume else ""))
    cols = columns(c)
    t0 = time.perf_counter()
    interrupted = False
    try:
        run_campaign(c, a.scheduler, a.workers, a.serial, progress=not a.no_progress, batch=a.batch,
                     on_rows=lambda rows: store.write_part(rows, cols), skip=done)
    except KeyboardInterrupt:
        interrupted = True
    except ClusterError as e:
        print(f"error: {e}", file=sys.stderr)
        if not a.resume:
            store.discard_if_empty()  # nothing ran: leave no half-started campaign behind
        return EXIT_CLUSTER
    wall = time.perf_counter() - t0
    df = store.read()
    df = frame(c, []) if df is None else df[df["run_id"] < total].reset_index(drop=True)
    if interrupted:
        an = analyse(c, df)
        write(c, an, out, report=False)
        print(f"interrupted: {len(df)} of {total} runs saved in {out}/; continue with --resume",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    an = analyse(c, df)
    write(c, an, out, report=not a.no_report, elapsed=wall)
    print_summary(c, an)
    new = total - len(done & set(range(total)))
    print(f"{new} runs in {wall:.1f} s ({new / wall:.1f} runs/s); results in {out}/")
    errors = int((df["status"] == "error").sum())
    failed = int(an["rows"]["passed"].eq(False).sum())
    if errors:
        print(f"error: {errors} of {len(df)} runs errored (see status/message in results.csv)", file=sys.stderr)
        return EXIT_ERRORS
    if failed and a.fail_on_criteria:
        print(f"{failed} of {len(df)} runs fail the criteria", file=sys.stderr)
        return EXIT_CRITERIA
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
