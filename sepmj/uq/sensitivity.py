"""Global sensitivity: first-order and total Sobol' indices with bootstrap intervals.

`scipy.stats.sobol_indices` (Saltelli 2010 estimators) works on the model at
the n (P + 2) points of a scrambled Sobol' design of n base points. Here the
points come first (`sobol_points`, deterministic from the seed), the model
runs once on all of them (with the batch engine, one campaign of n (P + 2)
worlds, chunked as the caller likes), and `sobol_from_values` passes the values
to scipy and bootstraps them with a seeded generator (scipy's own
`SobolResult.bootstrap` is not seedable).

The inputs are the independent standard normal scores u of the one transform
(`uncertainty.normal_to_physical`): for independent dispersions the indices
of u_i are those of x_i. With correlations they are the indices of the
independent scores in the Cholesky order (x_1 carries u_1, x_2 mixes u_1 and
u_2, ...), the usual caveat of variance-based indices with dependent inputs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import stats as st
from scipy.stats import qmc

from sepmj.core.vschema import VehicleScenario
from sepmj.uq import uncertainty
from sepmj.uq.uncertainty import Param

BOOTSTRAP_RESAMPLES = 999  # scipy.stats.bootstrap's default
_DESIGN_TAG, _BOOT_TAG = 0x5E75, 0xB007  # keep the design and bootstrap streams apart


@dataclass(frozen=True)
class SobolIndices:
    """Sobol' indices of S outputs with respect to P inputs.

    Attributes:
        first_order, total_order: (P, S) indices (NaN where an output failed).
        first_order_ci95, total_order_ci95: (2, P, S) bootstrap 95% bounds (lo, hi).
        n_base: n, base points of the Sobol' design (a power of 2).
        runs: model evaluations, n (P + 2).
        failed: evaluations with a non-finite output.
        message: one sentence; says why indices are NaN if any run failed.
    """

    first_order: np.ndarray
    total_order: np.ndarray
    first_order_ci95: np.ndarray
    total_order_ci95: np.ndarray
    n_base: int
    runs: int
    failed: int
    message: str


def sobol_points(dim: int, *, n: int, seed: int) -> np.ndarray:
    """The n (P + 2) standard normal points of the Saltelli design, (n (P + 2), P).

    Rows: A (n), then B (n), then AB_i (n each, A with column i from B), for
    i = 0 .. P - 1; A and B are the two halves of one scrambled Sobol' design
    of dimension 2P seeded by `seed`, as `scipy.stats.sobol_indices` draws them.
    """
    if n < 2 or n & (n - 1):
        raise ValueError(f"n must be a power of 2 (Sobol' balance), got {n}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), _DESIGN_TAG]))
    u = qmc.Sobol(d=2 * dim, scramble=True, seed=rng, bits=64).random(n)
    z = st.norm.ppf(np.clip(u, uncertainty.U_FLOOR, uncertainty.U_CEIL))
    a, b = z[:, :dim], z[:, dim:]
    ab = []
    for i in range(dim):
        m = a.copy()
        m[:, i] = b[:, i]
        ab.append(m)
    return np.concatenate([a, b, *ab])


def sobol_from_values(
    y: np.ndarray, dim: int, *, n: int, seed: int, n_resamples: int = BOOTSTRAP_RESAMPLES
) -> SobolIndices:
    """Indices and bootstrap intervals from the model at `sobol_points`.

    Args:
        y: (n (P + 2),) or (n (P + 2), S) outputs in `sobol_points` order; NaN a failed run.
        dim: P. n: base size.
        seed: seeds the bootstrap. It is a percentile bootstrap: BCa's jackknife
            needs n - 1 points, which scipy's power-of-2 check refuses.
        n_resamples: bootstrap resamples.
    """
    y = np.asarray(y, dtype=float)
    y = y.reshape(len(y), -1)
    if len(y) != n * (dim + 2):
        raise ValueError(f"y must have n (P + 2) = {n * (dim + 2)} rows, got {len(y)}")
    runs = len(y)
    bad = int(np.count_nonzero(~np.all(np.isfinite(y), axis=1)))
    s = y.shape[1]
    if bad:
        nan = np.full((dim, s), np.nan)
        msg = f"{bad} of {runs} runs failed: the estimators need every run, so the indices are NaN"
        ci = np.full((2, dim, s), np.nan)
        return SobolIndices(nan, nan.copy(), ci, ci.copy(), n, runs, bad, msg)
    f_a, f_b = y[:n].T, y[n : 2 * n].T  # (S, n)
    f_ab = y[2 * n :].reshape(dim, n, s).transpose(0, 2, 1)  # (P, S, n)

    def indices(idx: np.ndarray) -> np.ndarray:
        r = st.sobol_indices(
            func={"f_A": f_a[:, idx], "f_B": f_b[:, idx], "f_AB": f_ab[..., idx]}, n=n
        )
        return np.stack([np.atleast_2d(r.first_order), np.atleast_2d(r.total_order)])

    est = indices(np.arange(n))  # (2, S, P)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), _BOOT_TAG]))
    boot = st.bootstrap(
        [np.arange(n)], indices, method="percentile", n_resamples=n_resamples, rng=rng,
        vectorized=False,
    )  # fmt: skip
    lo, hi = boot.confidence_interval
    ci = np.stack([lo, hi]).transpose(1, 0, 3, 2)  # (2 kinds, 2 bounds, P, S)
    return SobolIndices(est[0].T, est[1].T, ci[0], ci[1], n, runs, 0, "indices computed")


def sobol_normal(
    f: Callable[[np.ndarray], np.ndarray],
    dim: int,
    *,
    n: int,
    seed: int,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
) -> SobolIndices:
    """Sobol' indices of f(U), U ~ N(0, I_P): one call of f on n (P + 2) points.

    Args:
        f: vectorized model, (m, P) -> (m,) or (m, S); NaN marks a failed run.
        dim: P.
        n: base sample size, a power of 2.
        seed: seeds the scrambled Sobol' design and the bootstrap.
        n_resamples: bootstrap resamples.
    """
    pts = sobol_points(dim, n=n, seed=seed)
    y = np.asarray(f(pts), dtype=float)
    return sobol_from_values(y, dim, n=n, seed=seed, n_resamples=n_resamples)


def sobol_physical(
    f: Callable[[np.ndarray], np.ndarray],
    params: list[Param],
    corr: np.ndarray,
    *,
    n: int,
    seed: int,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
) -> SobolIndices:
    """Sobol' indices of a model of physical inputs x (m, P), through the one transform."""

    def g(u: np.ndarray) -> np.ndarray:
        return f(uncertainty.normal_to_physical(params, corr, u))

    return sobol_normal(g, len(params), n=n, seed=seed, n_resamples=n_resamples)


# The batch engine on the paper case: outputs and chunking of a study.
STUDY_CHUNK = 1024  # worlds per engine batch: bounds memory, results do not depend on it


def output_name(q) -> str:
    """A quantity's key in sensitivity.json: today's names for d_rel and the clearance
    after the stroke (d_rel_m@0.6, min_clearance_after_stroke_m), else its text."""
    if q.pair is not None:  # a vehicle's pair quantity: PAIR:QUANTITY
        return q.text
    if q.name == "d_rel":
        return f"d_rel_m@{q.time_s:g}"
    if q.name == "min_clearance_after_stroke":
        return "min_clearance_after_stroke_m"
    return q.text


def run_sensitivity(
    sc, *, runs: int, seed: int, nthread: int = 0, outputs: tuple[str, ...] = ()
) -> dict:
    """Sobol' indices of the outputs beside FOSM's importance factors; the
    sensitivity.json content. The default outputs are d_rel at every analysis
    time and the minimum clearance after the stroke.

    Args:
        sc: the scenario (a `sepmj.core.scenario.Scenario`).
        runs: world budget; the base size n is the largest power of 2 with n (P + 2) <= runs.
        seed: seeds the Sobol' design and the bootstrap.
        nthread: batch threads (0: all CPUs).
        outputs: QUANTITY strings (`sepmj.uq.quantities`); empty: the default.
    """
    from sepmj.core.errors import SepmjError
    from sepmj.uq import fosm as fosm_method
    from sepmj.uq import mc, quantities

    params = uncertainty.resolve(sc)
    p = len(params)
    if not p:
        raise SepmjError("the scenario has no [[dispersions]]: nothing to disperse")
    n = 1 << max(0, int(np.floor(np.log2(max(runs, 1) / (p + 2)))))
    if n < 2:
        raise SepmjError(f"--runs must be at least {2 * (p + 2)} (2 (P + 2)), got {runs}")
    corr = uncertainty.correlation_matrix(sc)
    u = sobol_points(p, n=n, seed=seed)
    x = uncertainty.normal_to_physical(params, corr, u)
    if outputs:
        texts = list(outputs)
    elif isinstance(sc, VehicleScenario):  # each pair's smallest clearance
        texts = [f"{pr.name}:min_clearance" for pr in sc.pairs]
    else:
        texts = [f"d_rel@{t:g}" for t in sc.analysis.times_after_release_s] + [
            "min_clearance_after_stroke"
        ]
    qs = [quantities.parse_quantity(t, sc) for t in texts]
    names = [output_name(q) for q in qs]
    if len(set(names)) < len(names):
        raise SepmjError(f"--output: a quantity is given twice ({', '.join(texts)})")
    y = np.empty((len(x), len(names)))
    for a in range(0, len(x), STUDY_CHUNK):
        res = mc.run_samples(sc, params, x[a : a + STUDY_CHUNK], nthread=nthread)
        cols = np.column_stack([q.values(res) for q in qs])
        y[a : a + STUDY_CHUNK] = np.where(res.failed[:, None], np.nan, cols)
    si = sobol_from_values(y, p, n=n, seed=seed)
    fosm = fosm_method.run_fosm(sc, nthread=nthread)
    fosm_imp = {}
    for q, name in zip(qs, names, strict=True):
        if q.name == "d_rel" and q.pair is None:
            fosm_imp[name] = fosm["outputs"]["d_rel_m"][f"{q.time_s:g}"]["importance"]
        elif q.text in fosm["quantities"]:
            fosm_imp[name] = fosm["quantities"][q.text].get("importance")
    outputs = {}
    for k, name in enumerate(names):
        outputs[name] = {
            "first_order": {q.path: float(si.first_order[i, k]) for i, q in enumerate(params)},
            "first_order_ci95": {
                q.path: [float(si.first_order_ci95[0, i, k]), float(si.first_order_ci95[1, i, k])]
                for i, q in enumerate(params)
            },
            "total_order": {q.path: float(si.total_order[i, k]) for i, q in enumerate(params)},
            "total_order_ci95": {
                q.path: [float(si.total_order_ci95[0, i, k]), float(si.total_order_ci95[1, i, k])]
                for i, q in enumerate(params)
            },
            "fosm_importance": fosm_imp.get(name),
        }
    return {
        "method": "sobol",
        "estimator": "saltelli_2010 (scipy.stats.sobol_indices), percentile bootstrap 95%",
        "scenario": sc.name,
        "runs": int(si.runs),
        "fosm_runs": int(fosm["runs"]),
        "n_base": int(n),
        "seed": int(seed),
        "failed": int(si.failed),
        "message": si.message,
        "parameters": [q.path for q in params],
        "labels": {q.path: q.label for q in params},
        "inputs_correlated": bool(np.any(corr != np.eye(p))),
        "outputs": outputs,
    }
