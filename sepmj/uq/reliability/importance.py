"""Importance sampling around a design point, in standard normal space.

Sample i is U_i = c + Z_i, Z_i from its own generator Philox(key=(seed, i)),
so the estimate does not depend on how the samples are chunked. With the
weight w(u) = phi(u) / phi(u - c) = exp(-c.u + |c|^2 / 2) the estimate

    p = (1/n) sum_i w(U_i) 1[g(U_i) < 0]

is unbiased for P(g(U) < 0), U ~ N(0, I). Its 95% interval is the normal one
on the sample variance of w 1[g < 0], its coefficient of variation the
standard error over p. A failed (NaN) evaluation is counted both ways: as safe
(`p`) and as a failure (`p_failed_as_failure`); both are reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as st

from sepmj.uq.reliability.form import LimitState

Z95 = float(st.norm.ppf(0.975))


def shifted_normals(seed: int, index: np.ndarray, dim: int) -> np.ndarray:
    """(len(index), dim) standard normals; row r from Philox keyed by (seed, index[r])."""
    index = np.asarray(index, dtype=np.int64)
    z = np.empty((len(index), dim))
    for r, i in enumerate(index):
        z[r] = np.random.Generator(np.random.Philox(key=[int(seed), int(i)])).standard_normal(dim)
    return z


@dataclass(frozen=True)
class IsResult:
    """An importance-sampling estimate of P(g(U) < 0).

    Attributes:
        p: estimate with failed evaluations counted as safe.
        ci95: (lo, hi) normal 95% interval of p (lo clipped at 0).
        cov: coefficient of variation of p (std error / p); inf when p = 0.
        std_error: standard error of p.
        p_failed_as_failure, ci95_failed_as_failure, cov_failed_as_failure:
            the same with failed evaluations counted as failures.
        runs: samples evaluated. failures: samples with g < 0. failed: NaN samples.
        center: (P,) the shift c, standard normal space.
        seed: the seed of the draws.
        message: one sentence; says when no sample failed (p = 0 is then no estimate).
    """

    p: float
    ci95: tuple[float, float]
    cov: float
    std_error: float
    p_failed_as_failure: float
    ci95_failed_as_failure: tuple[float, float]
    cov_failed_as_failure: float
    runs: int
    failures: int
    failed: int
    center: np.ndarray
    seed: int
    message: str


def _estimate(y: np.ndarray) -> tuple[float, tuple[float, float], float, float]:
    n = len(y)
    p = float(y.mean())
    se = float(y.std(ddof=1) / np.sqrt(n)) if n > 1 else float("inf")
    cov = se / p if p > 0 else float("inf")
    return p, (max(0.0, p - Z95 * se), p + Z95 * se), cov, se


def importance_sampling(
    g: LimitState,
    center: np.ndarray,
    *,
    runs: int,
    seed: int,
    start: int = 0,
    chunk: int | None = None,
) -> IsResult:
    """IS estimate of P(g(U) < 0) with the standard normal shifted to `center`.

    Args:
        g: vectorized limit state, (n, P) -> (n,); NaN marks a failed evaluation.
        center: (P,) shift, usually FORM's design point.
        runs: number of samples n (>= 2).
        seed: the draws' seed; sample i uses Philox(key=(seed, i)).
        start: index of the first sample (samples start .. start + runs - 1).
        chunk: evaluate g on at most this many points at a time (default all).
    """
    c = np.asarray(center, dtype=float)
    if c.ndim != 1:
        raise ValueError(f"center must be (P,), got shape {c.shape}")
    if runs < 2:
        raise ValueError(f"importance sampling needs at least 2 runs, got {runs}")
    chunk = runs if chunk is None else int(chunk)
    gv = np.empty(runs)
    logw = np.empty(runs)
    for a in range(0, runs, chunk):
        b = min(runs, a + chunk)
        u = c + shifted_normals(seed, np.arange(start + a, start + b), len(c))
        v = np.asarray(g(u), dtype=float)
        if v.shape != (b - a,):
            raise ValueError(f"the limit state returned shape {v.shape} for {b - a} points")
        gv[a:b] = v
        logw[a:b] = -u @ c + 0.5 * c @ c
    w = np.exp(logw)
    bad = np.isnan(gv)  # an infinite margin (e.g. a clearance never sensed) is a value
    fail = np.where(bad, False, gv < 0)
    p, ci, cov, se = _estimate(w * fail)
    pf, cif, covf, _ = _estimate(w * (fail | bad))
    k = int(fail.sum())
    msg = f"{k} of {runs} samples in the failure domain, {int(bad.sum())} failed (NaN)"
    if k == 0:
        msg = (
            f"no sample of {runs} fell in the failure domain: p = 0 is no estimate; "
            "check the shift (FORM's design point) or sample more"
        )
    return IsResult(p, ci, cov, se, pf, cif, covf, runs, k, int(bad.sum()), c, int(seed), msg)
