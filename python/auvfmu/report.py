"""The campaign's report page: one offline HTML file (figures embedded as PNG), from the results.

Every figure has a title and axis labels with units; sampled parameters are shown in the spec's
units (mm, deg, g, ...) and metrics in the criteria's units (else m, s, kJ):
- the resolved spec, the pass/fail summary with failure probabilities and intervals;
- distributions of every metric per controller (side by side, not on top of each other);
- paired differences per sample (other controller minus the first);
- every metric against each varied parameter, with the criterion limit;
- the worst runs' trajectories (track and depth, every controller on the same sample);
- sensitivity bars: Spearman's rho with 95 % intervals, Sobol' S1/ST when computed.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import numpy as np
import pandas as pd

from . import units
from .runner import METRICS

NAMES = {"cross_track_rmse": "cross-track RMSE", "max_depth_error": "max depth error",
         "time_to_complete": "time to complete", "energy": "propulsion energy"}
DEFAULT_UNITS = {"cross_track_rmse": "m", "max_depth_error": "m", "time_to_complete": "s", "energy": "kJ"}
SI = {"cross_track_rmse": "m", "max_depth_error": "m", "time_to_complete": "s", "energy": "J"}
MARKERS = ["o", "s", "^", "D", "v"]


def metric_unit(c, m: str) -> tuple[str, float]:
    """(unit, factor: shown value = SI value * factor) of a metric in the report."""
    for crit in c.criteria:
        if crit.metric == m:
            return crit.unit, 1.0 / crit.factor
    u = DEFAULT_UNITS[m]
    return u, 1.0 / units.TABLE[u].factor * units.TABLE[SI[m]].factor


def _label(c, m: str) -> str:
    return f"{NAMES[m]} [{metric_unit(c, m)[0]}]"


def _param(c, name: str) -> tuple[str, float]:
    d = next(x for x in c.distributions if x.name == name)
    return d.unit, d.spec_factor


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def _table(df: pd.DataFrame, fmt: str = "{:.4g}") -> str:
    def cell(v):
        if isinstance(v, (float, np.floating)):
            return "" if math.isnan(v) else fmt.format(v)
        return html.escape(str(v))
    head = "".join(f"<th>{html.escape(str(k))}</th>" for k in df.columns)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in r) + "</tr>" for r in df.itertuples(index=False))
    return f"<table><tr>{head}</tr>{body}</table>"


def figures(c, a: dict, trajs: dict) -> list[tuple[str, str]]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    df = a["rows"]
    ok = df[df["status"] == "ok"]
    labels = list(c.controllers)
    colors = {k: f"C{i}" for i, k in enumerate(labels)}
    figs = []

    # distributions per controller
    fig, axes = plt.subplots(1, len(METRICS), figsize=(4 * len(METRICS), 4))
    for ax, m in zip(axes, METRICS):
        u, f = metric_unit(c, m)
        data = [ok[ok["controller"] == k][m].dropna().to_numpy(float) * f for k in labels]
        if any(len(d) for d in data):
            ax.boxplot([d if len(d) else [np.nan] for d in data], tick_labels=labels, showfliers=False)
            rng = np.random.default_rng(0)
            for i, d in enumerate(data):
                ax.scatter(i + 1 + rng.uniform(-0.15, 0.15, len(d)), d, s=8, alpha=0.5, color=colors[labels[i]])
        for crit in c.criteria:
            if crit.metric == m and crit.max is not None:
                ax.axhline(crit.max * f, color="r", ls="--", lw=1, label="criterion")
                ax.legend(fontsize=8)
        ax.set_title(NAMES[m])
        ax.set_ylabel(_label(c, m))
        ax.set_xlabel("controller")
    fig.suptitle(f"Distributions of the metrics per controller (finished runs, n = {len(ok)})")
    fig.tight_layout()
    figs.append(("Distributions per controller", _png(fig)))

    # paired differences
    if len(labels) >= 2:
        base = labels[0]
        fig, axes = plt.subplots(len(labels) - 1, len(METRICS), figsize=(4 * len(METRICS), 3.6 * (len(labels) - 1)),
                                 squeeze=False)
        w = {k: ok[ok["controller"] == k].set_index("sample_id") for k in labels}
        for row, other in enumerate(labels[1:]):
            both = w[base].index.intersection(w[other].index)
            for ax, m in zip(axes[row], METRICS):
                u, f = metric_unit(c, m)
                d = ((w[other].loc[both, m] - w[base].loc[both, m]) * f).dropna()
                if len(d):
                    ax.hist(d, bins=min(30, max(5, len(d) // 4)), color="C2", alpha=0.8)
                ax.axvline(0, color="k", lw=1)
                mean = d.mean() if len(d) else math.nan
                ax.set_title(f"{NAMES[m]}: {other} - {base}\nmean {mean:+.3g} {u}, n = {len(d)} pairs", fontsize=9)
                ax.set_xlabel(f"difference [{u}]")
                ax.set_ylabel("samples")
        fig.suptitle("Paired differences on the same samples (negative: the other controller is lower)")
        fig.tight_layout()
        figs.append(("Paired differences", _png(fig)))

    # metric vs each parameter
    names = c.sampled_names
    if names:
        fig, axes = plt.subplots(len(METRICS), len(names), figsize=(3.6 * len(names), 3.0 * len(METRICS)),
                                 squeeze=False)
        for i, m in enumerate(METRICS):
            u, f = metric_unit(c, m)
            for j, p in enumerate(names):
                ax = axes[i][j]
                pu, pf = _param(c, p)
                for k, label in enumerate(labels):
                    g = ok[ok["controller"] == label]
                    ax.scatter(g[p] * pf, g[m] * f, s=9, alpha=0.55, marker=MARKERS[k % len(MARKERS)],
                               color=colors[label], label=label)
                for crit in c.criteria:
                    if crit.metric == m and crit.max is not None:
                        ax.axhline(crit.max * f, color="r", ls="--", lw=1)
                ax.set_xlabel(f"{p} [{pu}]")
                ax.set_ylabel(_label(c, m))
                ax.set_title(f"{NAMES[m]} vs {p}", fontsize=9)
                if i == 0 and j == 0:
                    ax.legend(fontsize=8)
        fig.suptitle("Every metric against each varied parameter (finished runs; dashed: criterion)")
        fig.tight_layout()
        figs.append(("Metrics against the varied parameters", _png(fig)))

    # worst runs' trajectories
    if trajs:
        by_sample: dict = {}
        for rid, tr in trajs.items():
            r = df[df["run_id"] == rid]
            if len(r):
                by_sample.setdefault(int(r["sample_id"].iloc[0]), []).append((r.iloc[0], tr))
        n = len(by_sample)
        fig, axes = plt.subplots(n, 3, figsize=(15, 3.6 * n), squeeze=False)
        for i, (sid, items) in enumerate(by_sample.items()):
            ax_xy, ax_z, ax_f = axes[i]
            for r, tr in items:
                if tr.empty or "x" not in tr:
                    continue
                lab = f"{r['controller']} (run {r['run_id']}, {r['status']})"
                ax_xy.plot(tr["y"], tr["x"], color=colors.get(r["controller"]), lw=1, label=lab)
                ax_z.plot(tr["t"], tr["z"], color=colors.get(r["controller"]), lw=1, label=lab)
                for fin, ls in (("delta_s1", "-"), ("delta_r1", ":")):
                    if fin in tr:
                        ax_f.plot(tr["t"], np.degrees(tr[fin]), color=colors.get(r["controller"]), lw=0.8, ls=ls,
                                  label=f"{r['controller']} {'stern plane' if fin == 'delta_s1' else 'rudder'}")
            ax_xy.set_xlabel("east y [m]")
            ax_xy.set_ylabel("north x [m]")
            ax_xy.set_title(f"sample {sid}: track (north-east)", fontsize=9)
            ax_xy.set_aspect("equal", adjustable="datalim")
            ax_xy.legend(fontsize=7)
            ax_z.set_xlabel("time [s]")
            ax_z.set_ylabel("depth z [m] (down)")
            ax_z.invert_yaxis()
            ax_z.ticklabel_format(useOffset=False)
            ax_z.set_title(f"sample {sid}: depth", fontsize=9)
            ax_z.legend(fontsize=7)
            ax_f.set_xlabel("time [s]")
            ax_f.set_ylabel("fin angle [deg]")
            ax_f.set_title(f"sample {sid}: stern plane delta_s1 (solid), rudder delta_r1 (dotted)", fontsize=9)
            ax_f.legend(fontsize=7)
        fig.suptitle("The worst samples' runs re-run with every output recorded (trajectories/)")
        fig.tight_layout()
        figs.append(("Worst runs' trajectories", _png(fig)))

    # sensitivity bars
    ranks = a["ranks"]
    if names and not ranks.empty:
        fig, axes = plt.subplots(1, len(METRICS), figsize=(4 * len(METRICS), 3.8), squeeze=False)
        width = 0.8 / max(1, len(labels))
        for ax, m in zip(axes[0], METRICS):
            for k, label in enumerate(labels):
                r = ranks[(ranks["controller"] == label) & (ranks["metric"] == m)].set_index("parameter").reindex(names)
                x = np.arange(len(names)) + (k - (len(labels) - 1) / 2) * width
                err = np.vstack([r["rho"] - r["low"], r["high"] - r["rho"]]).astype(float)
                ax.bar(x, r["rho"].astype(float), width, yerr=err, capsize=2, color=colors[label], label=label)
            ax.axhline(0, color="k", lw=0.8)
            ax.set_xticks(np.arange(len(names)), names, rotation=30, ha="right", fontsize=8)
            ax.set_ylim(-1, 1)
            ax.set_ylabel("Spearman rho (95 % CI)")
            ax.set_title(f"rank correlation: {NAMES[m]}", fontsize=9)
            ax.legend(fontsize=7)
        fig.suptitle("Sensitivity: rank correlation of each metric with each parameter")
        fig.tight_layout()
        figs.append(("Sensitivity: rank correlations", _png(fig)))
    sob = a["sobol"]
    if not sob.empty:
        ms = [m for m in METRICS if m in set(sob["metric"])]
        fig, axes = plt.subplots(len(labels), len(ms), figsize=(4 * len(ms), 3.6 * len(labels)), squeeze=False)
        for i, label in enumerate(labels):
            for ax, m in zip(axes[i], ms):
                r = sob[(sob["controller"] == label) & (sob["metric"] == m)].set_index("parameter").reindex(names)
                x = np.arange(len(names))
                ax.bar(x - 0.2, r["S1"], 0.4, yerr=r["S1_conf"], capsize=2, label="S1 (first order)")
                ax.bar(x + 0.2, r["ST"], 0.4, yerr=r["ST_conf"], capsize=2, label="ST (total)")
                ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
                ax.set_ylabel("Sobol' index (95 % CI)")
                ax.set_title(f"{label}: {NAMES[m]}", fontsize=9)
                ax.legend(fontsize=7)
        fig.suptitle("Sensitivity: Sobol' indices (SALib, Saltelli design)")
        fig.tight_layout()
        figs.append(("Sensitivity: Sobol' indices", _png(fig)))
    return figs


CSS = """body{font-family:sans-serif;margin:1.5em;max-width:1500px} table{border-collapse:collapse;font-size:13px}
td,th{border:1px solid #bbb;padding:2px 6px;text-align:right} th{background:#eee} img{max-width:100%}
pre{background:#f6f6f6;padding:.6em;font-size:12px;overflow-x:auto} h2{border-bottom:1px solid #ccc}"""


def write(c, a: dict, trajs: dict, path: Path, elapsed: float | None = None) -> Path:
    s = a["summary"]
    keep = ["controller", "runs", "ok", "incomplete", "errors", "judged", "failed_criteria",
            "p_fail", "p_fail.low", "p_fail.high"] + [k for k in s.columns if k.startswith("fails.")]
    stats_cols = ["controller"]
    shown = s[["controller"]].copy()
    for m in METRICS:
        u, f = metric_unit(c, m)
        for q in ("mean", "p50", "p95"):
            col = f"{NAMES[m]} {q} [{u}]"
            shown[col] = s[f"{m}.{q}"] * f
            stats_cols.append(col)
    parts = [f"<h1>Campaign report: {html.escape(c.scenario_name)} ({html.escape(c.fmu.name)})</h1>",
             f"<p>{len(a['rows'])} runs" + (f" in {elapsed:.1f} s" if elapsed else "") + "; failure probability "
             "with its exact 95 % (Clopper-Pearson) interval; runs that errored are not judged.</p>",
             "<h2>Spec (resolved)</h2>", f"<pre>{html.escape(c.table())}</pre>",
             "<h2>Pass/fail</h2>", _table(s[keep]),
             "<h2>Metrics (finished runs)</h2>", _table(shown)]
    if not a["paired"].empty:
        parts += ["<h2>Paired comparison (SI units)</h2>", _table(a["paired"])]
    for n in a["notes"]:
        parts.append(f"<p>{html.escape(n)}</p>")
    for title, png in figures(c, a, trajs):
        parts += [f"<h2>{html.escape(title, quote=False)}</h2>", f'<img alt="{html.escape(title)}" src="data:image/png;base64,{png}">']
    doc = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>Campaign report</title><style>{CSS}</style>"
           f"</head><body>{''.join(parts)}</body></html>")
    path.write_text(doc)
    return path
