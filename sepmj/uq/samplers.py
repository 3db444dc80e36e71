"""Deterministic sample designs by index: random, scrambled Sobol', Latin hypercube.

Every design gives the uniforms u (n, P) of the samples `index`; the one
transform of `sepmj.uq.uncertainty` (Gaussian copula, marginal quantiles) turns
them into physical inputs, so correlations and truncated laws behave the same
whatever the design. Sample i depends only on:

* ``random``: (seed, i). It is the Philox (seed, i) stream of
  `uncertainty.sample`, bit for bit; there are no replicates.
* ``sobol``: (seed, replicate, i). Replicate r is one Owen-scrambled Sobol'
  sequence whose scramble is seeded by (seed, r); point i is point i of that
  sequence (the block [min(index), max(index)] is drawn after `fast_forward`),
  so a chunk of any size gives the same points. Use N a power of 2 per
  replicate: Sobol' balance holds for those prefixes.
* ``lhs``: (seed, replicate, n_per_replicate, i). A Latin hypercube is a
  design of N points fixed in advance: replicate r is the whole design of
  `n_per_replicate` points drawn from a generator seeded by (seed, r), and
  sample i is its row i. Each chunk regenerates the design (N x P numbers,
  cheap next to a run) and keeps its rows.

Randomized QMC (sobol, lhs) gets its confidence interval from R independent
replicates (`rqmc_mean`), never from the plain Monte Carlo formula: the points
of one replicate are not independent.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from sepmj.uq import uncertainty
from sepmj.uq.uncertainty import Param

SAMPLERS = ("random", "sobol", "lhs")

# Tags that keep the scramble streams of the designs apart from each other and
# from the per-sample Philox (seed, i) streams of `random`.
_SOBOL_TAG = 0x50B01
_LHS_TAG = 0x1A7C


def _design_rng(seed: int, replicate: int, tag: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(replicate), tag]))


def uniforms(
    sampler: str,
    *,
    seed: int,
    index: np.ndarray,
    dim: int,
    replicate: int = 0,
    n_per_replicate: int | None = None,
) -> np.ndarray:
    """Uniform points in (0, 1)^dim of the samples `index`, (len(index), dim).

    Args:
        sampler: "random", "sobol" or "lhs".
        seed: campaign seed.
        index: (n,) sample indices (>= 0), any order.
        dim: P, the number of inputs.
        replicate: RQMC replicate r (>= 0); must be 0 for "random".
        n_per_replicate: the design size N of "lhs" (required there; index < N).
    """
    index = np.asarray(index, dtype=np.int64)
    if index.ndim != 1:
        raise ValueError(f"index must be 1-D, got shape {index.shape}")
    if index.size and index.min() < 0:
        raise ValueError("sample indices must be >= 0")
    if replicate < 0:
        raise ValueError(f"replicate must be >= 0, got {replicate}")
    if sampler == "random":
        if replicate != 0:
            raise ValueError("the random sampler has no replicates (its samples are independent)")
        return uncertainty.philox_uniforms(seed, index, dim)
    if sampler == "sobol":
        return _sobol(seed, replicate, index, dim)
    if sampler == "lhs":
        if n_per_replicate is None or n_per_replicate < 1:
            raise ValueError("the lhs sampler needs n_per_replicate, the design size N >= 1")
        if index.size and index.max() >= n_per_replicate:
            raise ValueError(
                f"lhs sample index {int(index.max())} is outside the design of "
                f"{n_per_replicate} points"
            )
        from scipy.stats import qmc

        d = qmc.LatinHypercube(dim, seed=_design_rng(seed, replicate, _LHS_TAG))
        return d.random(n_per_replicate)[index]
    raise ValueError(f"unknown sampler {sampler!r}; choose one of {', '.join(SAMPLERS)}")


def _sobol(seed: int, replicate: int, index: np.ndarray, dim: int) -> np.ndarray:
    if not index.size:
        return np.empty((0, dim))
    from scipy.stats import qmc

    lo, hi = int(index.min()), int(index.max()) + 1
    s = qmc.Sobol(dim, scramble=True, seed=_design_rng(seed, replicate, _SOBOL_TAG))
    if lo:  # scipy's fast_forward(0) overflows
        s.fast_forward(lo)
    with warnings.catch_warnings():
        # the power-of-2 balance concerns the whole prefix, the caller's N, not a chunk
        warnings.simplefilter("ignore", UserWarning)
        block = s.random(hi - lo)
    return block[index - lo]


def standard_normals(sampler: str, **kw) -> np.ndarray:
    """The same points as independent standard normals, (n, dim): Phi^-1 of `uniforms`."""
    u = uniforms(sampler, **kw)
    return uncertainty.norm_ppf(np.clip(u, uncertainty.U_FLOOR, uncertainty.U_CEIL))


def physical(
    sampler: str,
    params: list[Param],
    corr: np.ndarray,
    *,
    seed: int,
    index: np.ndarray,
    replicate: int = 0,
    n_per_replicate: int | None = None,
) -> np.ndarray:
    """Physical inputs x (n, P) of the samples `index` through the copula and marginals.

    `physical("random", ...)` equals `uncertainty.sample(params, corr, seed, index)`.
    """
    u = uniforms(
        sampler,
        seed=seed,
        index=index,
        dim=len(params),
        replicate=replicate,
        n_per_replicate=n_per_replicate,
    )
    return uncertainty.uniform_to_physical(params, corr, u)


@dataclass(frozen=True)
class RqmcEstimate:
    """Mean of a quantity from R independent randomized-QMC replicates.

    Attributes:
        mean: the mean of the replicate means.
        ci95: (lo, hi) Student-t 95% interval on R - 1 degrees of freedom.
        std_error: standard deviation of the replicate means / sqrt(R).
        replicate_means: (R,) each replicate's mean.
        n_per_replicate: N, points per replicate.
    """

    mean: float
    ci95: tuple[float, float]
    std_error: float
    replicate_means: np.ndarray
    n_per_replicate: int


def rqmc_mean(values: np.ndarray, level: float = 0.95) -> RqmcEstimate:
    """Mean and confidence interval from replicate samples.

    Args:
        values: (R, N) the quantity at the N points of each of R >= 2
            independent replicates. Non-finite values (failed runs) are
            refused: decide first how they count (e.g. an event indicator
            with failures as 0 or as 1).
        level: confidence level of the interval.
    """
    v = np.asarray(values, dtype=float)
    if v.ndim != 2:
        raise ValueError(f"values must be (R, N), got shape {v.shape}")
    r, n = v.shape
    if r < 2 or n < 1:
        raise ValueError(f"need at least 2 replicates of at least 1 point, got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("values hold non-finite entries: count failed runs explicitly first")
    means = v.mean(axis=1)
    m = float(means.mean())
    se = float(means.std(ddof=1) / np.sqrt(r))
    from scipy.stats import t as student_t

    h = float(student_t.ppf(0.5 + level / 2, r - 1)) * se
    return RqmcEstimate(m, (m - h, m + h), se, means, n)
