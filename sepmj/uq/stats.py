"""Sample statistics for Monte Carlo campaigns (pure numpy/scipy).

* moments, E +- 3 sigma and percentiles;
* the order-statistic tolerance bound of Hanson & Beard (NASA/TP-2010-216447):
  the sample order statistic that bounds the p-quantile with confidence c,
  distribution-free, from the binomial law of the number of samples below it;
* Clopper-Pearson (exact binomial) intervals for probabilities;
* the running mean with its confidence band (convergence, paper Fig. 3).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats as st

PERCENTILES = (0.135, 2.5, 50.0, 97.5, 99.865)
THREE_SIGMA_P = 0.99865  # one-sided 3-sigma quantile of a normal law


def moments(x: np.ndarray) -> dict:
    """Mean, std (ddof=1), E-3s, E+3s, percentiles and count of finite values of x (n,)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return {"n": 0, "mean": None, "std": None, "minus3sigma": None, "plus3sigma": None}
    mean = float(np.mean(x))
    std = float(np.std(x, ddof=1)) if n > 1 else 0.0
    pct = {f"p{p:g}": float(np.percentile(x, p)) for p in PERCENTILES}
    return {
        "n": n,
        "mean": mean,
        "std": std,
        "minus3sigma": mean - 3 * std,
        "plus3sigma": mean + 3 * std,
        "min": float(x.min()),
        "max": float(x.max()),
        "percentiles": pct,
    }


def order_statistic_bound(
    x: np.ndarray, p: float = THREE_SIGMA_P, confidence: float = 0.90, upper: bool = True
) -> dict:
    """Distribution-free bound on the p-quantile (upper) or (1-p)-quantile (lower).

    Upper: the smallest order statistic X_(k) with P(X_(k) >= q_p) >= confidence,
    i.e. BinomCDF(k - 1; n, p) >= confidence. Lower: by symmetry, the largest
    X_(j) with P(X_(j) <= q_(1-p)) >= confidence.

    Returns:
        {"value", "rank" (1-based), "n", "p", "confidence", "side"}; value None
        if n is too small for the requested confidence.
    """
    x = np.sort(np.asarray(x, dtype=float)[np.isfinite(x)])
    n = len(x)
    k = np.arange(1, n + 1)
    cdf = st.binom.cdf(k - 1, n, p)
    ok = np.nonzero(cdf >= confidence)[0]
    out = {"n": n, "p": p, "confidence": confidence, "side": "upper" if upper else "lower"}
    if ok.size == 0:
        return out | {"value": None, "rank": None}
    rank = int(k[ok[0]])
    if upper:
        return out | {"value": float(x[rank - 1]), "rank": rank}
    return out | {"value": float(x[n - rank]), "rank": n - rank + 1}


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial confidence interval of a proportion k/n."""
    if n == 0:
        return (0.0, 1.0)
    a = 1 - level
    lo = 0.0 if k == 0 else float(st.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(st.beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def probability(event: np.ndarray, valid: np.ndarray, level: float = 0.95) -> dict:
    """P(event) among valid samples with its Clopper-Pearson interval.

    Also gives the conservative value counting every invalid (failed) sample
    as an event, so failures are never silently dropped.
    """
    event = np.asarray(event, bool)
    valid = np.asarray(valid, bool)
    n, k = int(valid.sum()), int((event & valid).sum())
    lo, hi = clopper_pearson(k, n, level)
    nf = int((~valid).sum())
    klo, khi = clopper_pearson(k + nf, n + nf, level)
    return {
        "p": k / n if n else None,
        "count": k,
        "n": n,
        "ci95": [lo, hi],
        "failed_counted_as_event": {
            "p": (k + nf) / (n + nf) if n + nf else None,
            "ci95": [klo, khi],
        },
    }


def running_mean(x: np.ndarray, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Running mean of the finite x (in sample order) and its half-width band.

    Returns:
        mean (n,), half-width (n,) = z * s_k / sqrt(k), nan for k < 2.
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    k = np.arange(1, len(x) + 1)
    c1 = np.cumsum(x)
    c2 = np.cumsum(x * x)
    mean = c1 / k
    with np.errstate(invalid="ignore", divide="ignore"):
        var = np.where(k > 1, (c2 - k * mean**2) / (k - 1), np.nan)
    z = st.norm.ppf(0.5 + level / 2)
    return mean, z * np.sqrt(np.maximum(var, 0.0)) / np.sqrt(k)


def mean_ci(x: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Confidence interval of the mean (normal approximation)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    z = st.norm.ppf(0.5 + level / 2)
    h = z * float(np.std(x, ddof=1)) / math.sqrt(len(x))
    m = float(np.mean(x))
    return m - h, m + h


def normal_below(x: float, mean: float, std: float) -> dict:
    """P(X <= x) for X normal(mean, std): {"p", "z"}; z is None when std is 0.

    A non-finite mean or std (an output that was never measured) gives p None.
    """
    from scipy.stats import norm

    if not (np.isfinite(mean) and np.isfinite(std)):
        return {"p": None, "z": None}
    if std == 0:
        return {"p": float(mean <= x), "z": None}
    z = (x - mean) / std
    return {"p": float(norm.cdf(z)), "z": float(z)}
