"""Designs: the points u in [0, 1)^d of runs lo..hi-1, from which each distribution's inverse CDF
gives the sample (auvfmu.spec.Distribution.ppf).

- "random": run i's point is numpy default_rng([seed, i]).random(d): it depends only on seed and
  i, so raising `runs` extends a campaign and keeps every earlier sample;
- "sobol": point i of a scrambled Sobol' sequence (scipy.stats.qmc.Sobol, scrambled by the seed);
  also extends (its balance is best at powers of two);
- "lhs": a Latin hypercube of `runs` points (scipy.stats.qmc.LatinHypercube): a point depends on
  seed, i AND runs, so such a campaign cannot be extended (--resume refuses a changed `runs`);
- "saltelli": the design SALib's Sobol' analysis needs (calc_second_order=False): base point j
  of a scrambled Sobol' sequence in 2d dimensions gives d + 2 runs, A_j, AB_j^1..AB_j^d, B_j
  (AB_j^k: A_j with column k from B_j), in SALib's order; also extends, by whole blocks.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.stats import qmc

KINDS = ("random", "sobol", "lhs", "saltelli")


def _sobol(d: int, seed: int, lo: int, hi: int) -> np.ndarray:
    eng = qmc.Sobol(d, scramble=True, rng=np.random.default_rng(seed))
    if lo:
        eng.fast_forward(lo)
    with warnings.catch_warnings():  # "balance ... power of 2": known, and said in the docs
        warnings.simplefilter("ignore", UserWarning)
        return eng.random(hi - lo)


def points(kind: str, d: int, seed: int, runs: int, lo: int = 0, hi: int | None = None) -> np.ndarray:
    """The design's points of runs lo..hi-1 (default: all `runs`), shape (hi - lo, d)."""
    hi = runs if hi is None else hi
    if d == 0 or hi <= lo:
        return np.zeros((max(0, hi - lo), d))
    if kind == "random":
        return np.array([np.random.default_rng([seed, i]).random(d) for i in range(lo, hi)])
    if kind == "sobol":
        return _sobol(d, seed, lo, hi)
    if kind == "lhs":
        return qmc.LatinHypercube(d, rng=np.random.default_rng(seed)).random(runs)[lo:hi]
    if kind == "saltelli":
        k = d + 2
        j0, j1 = lo // k, (hi - 1) // k + 1
        base = _sobol(2 * d, seed, j0, j1)
        out = np.empty((hi - lo, d))
        for r, i in enumerate(range(lo, hi)):
            j, pos = divmod(i, k)
            a, b = base[j - j0, :d], base[j - j0, d:]
            if pos == 0:
                out[r] = a
            elif pos == k - 1:
                out[r] = b
            else:
                row = a.copy()
                row[pos - 1] = b[pos - 1]
                out[r] = row
        return out
    raise ValueError(f"unknown design {kind!r}")
