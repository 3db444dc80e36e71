"""The empirical percentile envelope of sampled curves, distribution-free (no drawing).

A Monte Carlo campaign gives n samples of d_rel(t) on a time grid. E +- 3 sigma
of a normal law is the wrong envelope for a skewed output: it runs below zero
for a distance. This module gives instead, at each grid time, the empirical
p-quantiles of the samples (by default 0.135 %, 50 % and 99.865 %, the normal
law's +-3 sigma probabilities, so the band keeps its meaning) and, for each,
a confidence interval from order statistics:

    the number B of samples below the true quantile q_p is Binomial(n, p), so
    P(X_(l) <= q_p < X_(u)) = F(u - 1) - F(l - 1), F the Binomial(n, p) CDF,

for the 1-based ranks l = F^-1(a/2), u = F^-1(1 - a/2) + 1, a = 1 - confidence.
The interval covers q_p with probability >= confidence whatever the law
(continuous). Where the rank falls outside 1..n (a 0.135 % quantile from fewer
than about 2,700 samples) that bound does not exist and is NaN: the sample is
too small to bound it, which is the honest answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as st

PROBABILITIES = (0.00135, 0.5, 0.99865)  # the normal law's -3 sigma, median, +3 sigma
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Envelope:
    """Empirical quantiles of sampled curves with their order-statistic intervals.

    Attributes:
        probabilities: (P,) quantile probabilities in (0, 1).
        values: (P, G) the empirical quantiles (linear interpolation between order
            statistics, numpy's default), in the samples' unit; NaN where n = 0.
        lower: (P, G) lower bound of each quantile's confidence interval; NaN where
            n is too small for it to exist.
        upper: (P, G) upper bound, likewise.
        n: (G,) finite samples at each grid point.
        confidence: the intervals' confidence level.
    """

    probabilities: np.ndarray
    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    n: np.ndarray
    confidence: float


def quantile_ci_ranks(n: int, p: float, confidence: float = CONFIDENCE) -> tuple[int, int]:
    """1-based ranks (l, u) of the order statistics bracketing the p-quantile.

    P(X_(l) <= q_p < X_(u)) >= confidence for any continuous law. l < 1 or u > n
    means that side has no bound from n samples.

    Raises:
        ValueError: p or confidence outside (0, 1), or n < 0.
    """
    if not (0.0 < p < 1.0 and 0.0 < confidence < 1.0) or n < 0:
        raise ValueError(f"need 0 < p, confidence < 1 and n >= 0, got {p}, {confidence}, {n}")
    a = 1.0 - confidence
    lo = int(st.binom.ppf(a / 2, n, p))
    hi = int(st.binom.ppf(1 - a / 2, n, p)) + 1
    # ppf is the smallest k with F(k) >= a/2; l - 1 must have F(l - 1) <= a/2, so
    # step down by one unless the CDF lands exactly on a/2.
    if st.binom.cdf(lo, n, p) > a / 2:
        lo -= 1
    return lo + 1, hi


def percentile_envelope(
    samples: np.ndarray,
    probabilities: tuple[float, ...] = PROBABILITIES,
    confidence: float = CONFIDENCE,
) -> Envelope:
    """The empirical percentile envelope of sampled curves.

    Args:
        samples: (n,) or (n, G) sample values, one row per sample; NaN (a failed
            sample) is left out per grid point.
        probabilities: quantile probabilities, each in (0, 1).
        confidence: confidence level of each quantile's interval.

    Returns:
        The Envelope, with G = 1 for 1-D samples.

    Raises:
        ValueError: samples is not 1-D or 2-D, or a probability is outside (0, 1).
    """
    x = np.asarray(samples, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2:
        raise ValueError(f"samples must be (n,) or (n, G), got shape {x.shape}")
    p = np.asarray(probabilities, dtype=float)
    if np.any((p <= 0) | (p >= 1)):
        raise ValueError(f"probabilities must lie in (0, 1), got {probabilities}")
    g = x.shape[1]
    values = np.full((len(p), g), np.nan)
    lower = np.full((len(p), g), np.nan)
    upper = np.full((len(p), g), np.nan)
    counts = np.zeros(g, dtype=np.int64)
    ranks: dict[int, list[tuple[int, int]]] = {}  # n -> (l, u) per probability
    if np.all(np.isfinite(x)) and len(x):  # the usual case, all columns at once
        col = np.sort(x, axis=0)
        n = len(col)
        counts[:] = n
        values[:] = np.quantile(col, p, axis=0)
        for i, pi in enumerate(p):
            lo, hi = quantile_ci_ranks(n, float(pi), confidence)
            if lo >= 1:
                lower[i] = col[lo - 1]
            if hi <= n:
                upper[i] = col[hi - 1]
        return Envelope(p, values, lower, upper, counts, float(confidence))
    for j in range(g):
        col = np.sort(x[np.isfinite(x[:, j]), j])
        n = len(col)
        counts[j] = n
        if n == 0:
            continue
        values[:, j] = np.quantile(col, p)
        if n not in ranks:
            ranks[n] = [quantile_ci_ranks(n, float(pi), confidence) for pi in p]
        for i, (lo, hi) in enumerate(ranks[n]):
            if lo >= 1:
                lower[i, j] = col[lo - 1]
            if hi <= n:
                upper[i, j] = col[hi - 1]
    return Envelope(p, values, lower, upper, counts, float(confidence))


def label(p: float) -> str:
    """A quantile probability as a short percent label, e.g. 0.00135 -> "P0.135"."""
    return f"P{100 * p:.6g}"
