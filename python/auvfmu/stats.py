"""Statistics of a campaign's rows: pass/fail judgement, failure probability with its confidence
interval, paired controller comparison, rank correlations and Sobol' indices.

- failure probability: k failed of n judged runs, with the exact (Clopper-Pearson) 95 % interval
  (scipy.stats.binomtest); runs that errored are not judged (they are counted apart and make the
  exit code non-zero);
- paired differences: per sample, other controller minus the first, over samples where both ran
  to completion; mean with a 95 % t interval, and the Wilcoxon signed-rank p-value;
- rank correlations: Spearman's rho of each metric against each sampled parameter, 95 % interval
  from Fisher's z with the Bonett-Wright standard error sqrt((1 + rho^2 / 2) / (n - 3));
- Sobol' indices: SALib.analyze.sobol (first-order S1 and total ST with bootstrap 95 % intervals)
  on the Saltelli design, when the spec asks for them.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from .runner import METRICS

CONFIDENCE = 0.95


def judge(c, df: pd.DataFrame) -> pd.DataFrame:
    """Adds `passed` (True/False; None for runs that errored) and `fail_reasons` to the rows."""
    passed, reasons = [], []
    for r in df.to_dict("records"):
        if r["status"] == "error":
            passed.append(None)
            reasons.append("")
            continue
        why = []
        if c.require_complete and not r["completed"]:
            why.append("mission not complete")
        for crit in c.criteria:
            text = crit.check(r[crit.metric])
            if text:
                why.append(text)
        passed.append(not why)
        reasons.append("; ".join(why))
    df = df.copy()
    df["passed"] = pd.array(passed, dtype="boolean")
    df["fail_reasons"] = reasons
    return df


def failure_probability(failed: int, judged: int) -> tuple[float, float, float]:
    """(estimate, low, high) of the failure probability: exact Clopper-Pearson interval."""
    if judged == 0:
        return math.nan, math.nan, math.nan
    ci = stats.binomtest(failed, judged).proportion_ci(confidence_level=CONFIDENCE, method="exact")
    return failed / judged, float(ci.low), float(ci.high)


QUANTILES = [("p5", 0.05), ("p50", 0.50), ("p95", 0.95)]


def summary(c, df: pd.DataFrame) -> pd.DataFrame:
    """Per controller: counts, failure probability and its interval, then mean/std/p5/p50/p95 of
    each metric over the runs that finished (status ok: an incomplete run's partial metrics are
    not mixed in)."""
    out = []
    for label in c.controllers:
        g = df[df["controller"] == label]
        done = g[g["status"] == "ok"]
        judged = g[g["passed"].notna()]
        n_fail = int((~judged["passed"].astype(bool)).sum())
        p, lo, hi = failure_probability(n_fail, len(judged))
        rec = {"controller": label, "runs": len(g), "ok": len(done),
               "incomplete": int((g["status"] == "incomplete").sum()),
               "errors": int((g["status"] == "error").sum()), "judged": len(judged),
               "failed_criteria": n_fail, "p_fail": p, "p_fail.low": lo, "p_fail.high": hi}
        for crit in c.criteria:
            k = sum(1 for v in judged[crit.metric] if crit.check(v))
            rec[f"fails.{crit.metric}"] = k
        for m in METRICS:
            v = done[m].dropna().to_numpy(dtype=float)
            rec[f"{m}.mean"] = float(v.mean()) if v.size else math.nan
            rec[f"{m}.std"] = float(v.std(ddof=1)) if v.size > 1 else math.nan
            for q, pq in QUANTILES:
                rec[f"{m}.{q}"] = float(np.quantile(v, pq)) if v.size else math.nan
        out.append(rec)
    return pd.DataFrame(out)


def paired(c, df: pd.DataFrame) -> pd.DataFrame:
    """Per other controller and metric: the per-sample difference (other - first)."""
    labels = list(c.controllers)
    if len(labels) < 2:
        return pd.DataFrame()
    ok = df[df["status"] == "ok"]
    wide = {k: ok[ok["controller"] == k].set_index("sample_id") for k in labels}
    out = []
    base = labels[0]
    for other in labels[1:]:
        both = wide[base].index.intersection(wide[other].index)
        for m in METRICS:
            d = (wide[other].loc[both, m] - wide[base].loc[both, m]).dropna().to_numpy(float)
            rec = {"comparison": f"{other} - {base}", "metric": m, "pairs": len(d)}
            if len(d) >= 2:
                mean, sd = float(d.mean()), float(d.std(ddof=1))
                t = stats.t.ppf(0.5 + CONFIDENCE / 2, len(d) - 1)
                half = t * sd / math.sqrt(len(d))
                rec.update({"mean": mean, "low": mean - half, "high": mean + half,
                            "median": float(np.median(d)), "other_lower": float((d < 0).mean())})
                rec["wilcoxon_p"] = (float(stats.wilcoxon(d).pvalue) if np.any(d != 0) else 1.0)
            out.append(rec)
    return pd.DataFrame(out)


def rank_correlations(c, df: pd.DataFrame) -> pd.DataFrame:
    """Spearman's rho of every metric against every sampled parameter, per controller."""
    out = []
    ok = df[df["status"] == "ok"]
    z = stats.norm.ppf(0.5 + CONFIDENCE / 2)
    for label in c.controllers:
        g = ok[ok["controller"] == label]
        for m in METRICS:
            for p in c.sampled_names:
                sel = g[[p, m]].dropna()
                rec = {"controller": label, "metric": m, "parameter": p, "n": len(sel)}
                if len(sel) >= 4 and sel[p].nunique() > 1 and sel[m].nunique() > 1:
                    rho = float(stats.spearmanr(sel[p], sel[m]).statistic)
                    se = math.sqrt((1 + rho * rho / 2) / (len(sel) - 3))
                    zr = math.atanh(max(-0.999999, min(0.999999, rho)))
                    rec.update({"rho": rho, "low": math.tanh(zr - z * se), "high": math.tanh(zr + z * se)})
                else:
                    rec.update({"rho": math.nan, "low": math.nan, "high": math.nan})
                out.append(rec)
    return pd.DataFrame(out)


def sobol_indices(c, df: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """SALib Sobol' indices per controller and metric on the Saltelli design; (table, notes on
    what could not be computed, e.g. runs that errored)."""
    if c.sensitivity != "sobol":
        return pd.DataFrame(), []
    from SALib.analyze import sobol

    d = len(c.distributions)
    n_base = c.runs // (d + 2)
    problem = {"num_vars": d, "names": c.sampled_names, "bounds": [[0.0, 1.0]] * d}
    out, notes = [], []
    for label in c.controllers:
        g = df[df["controller"] == label].set_index("sample_id").sort_index()
        for m in METRICS:
            y = g[m].reindex(range(n_base * (d + 2)))
            bad = (~np.isfinite(y.to_numpy(float))) | (g["status"].reindex(y.index) != "ok").to_numpy()
            if bad.any():
                notes.append(f"{label} {m}: not computed, {int(bad.sum())} of {len(y)} runs did not finish")
                continue
            if np.ptp(y.to_numpy(float)) == 0:
                notes.append(f"{label} {m}: constant over the runs, no indices")
                continue
            res = sobol.analyze(problem, y.to_numpy(float), calc_second_order=False,
                                conf_level=CONFIDENCE, seed=c.seed)
            for k, p in enumerate(c.sampled_names):
                out.append({"controller": label, "metric": m, "parameter": p,
                            "S1": float(res["S1"][k]), "S1_conf": float(res["S1_conf"][k]),
                            "ST": float(res["ST"][k]), "ST_conf": float(res["ST_conf"][k])})
    return pd.DataFrame(out), notes
