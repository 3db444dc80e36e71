"""Sample designs by index, the shared transform and randomized-QMC intervals."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as st
from scipy.stats import qmc

from sepmj.uq import samplers, uncertainty
from sepmj.uq.uncertainty import Param

ROUNDTRIP_TOL = 1e-9  # x -> z -> x through cdf/ppf pairs, double precision with margin
COVERAGE_MIN = 0.90  # of 100 nominal-95% intervals; P(Binomial(100, .95) < 90) = 0.6%


def params():
    """A normal, a truncated normal and a uniform law, as the scenario resolves them."""
    k = 2.0
    sig_t = float(st.truncnorm.std(-k, k, loc=5.0, scale=0.4))
    return [
        Param("a", "a", "normal", 2.0, 0.3, -np.inf, np.inf, 0.3),
        Param("b", "b", "truncnormal", 5.0, sig_t, 5.0 - k * 0.4, 5.0 + k * 0.4, 0.4),
        Param("c", "c", "uniform", 1.0, 0.5 / np.sqrt(3), 0.5, 1.5, 0.5),
    ]


CORR = np.array([[1.0, 0.6, -0.2], [0.6, 1.0, 0.1], [-0.2, 0.1, 1.0]])


def test_random_sampler_bit_identical_to_uncertainty_sample():
    idx = np.array([0, 5, 3, 1000, 17])
    got = samplers.physical("random", params(), CORR, seed=11, index=idx)
    want = uncertainty.sample(params(), CORR, 11, idx)
    assert np.array_equal(got, want)


@pytest.mark.parametrize("sampler", ["sobol", "lhs"])
def test_designs_are_chunk_independent(sampler):
    n = 256
    kw = dict(seed=3, dim=4, replicate=2, n_per_replicate=n)
    whole = samplers.uniforms(sampler, index=np.arange(n), **kw)
    parts = [samplers.uniforms(sampler, index=np.arange(a, b), **kw) for a, b in ((0, 37), (37, n))]
    assert np.array_equal(np.concatenate(parts), whole)
    odd = np.array([200, 3, 77])
    assert np.array_equal(samplers.uniforms(sampler, index=odd, **kw), whole[odd])
    other = samplers.uniforms(sampler, index=np.arange(n), **(kw | {"replicate": 3}))
    assert not np.array_equal(other, whole)


def test_sobol_is_the_scrambled_sequence_and_balanced():
    n, d = 512, 3
    u = samplers.uniforms("sobol", seed=1, index=np.arange(n), dim=d)
    # a power-of-2 prefix of a (0, m, d)-net puts exactly n/8 points in each octant-cell of
    # the first coordinate's dyadic intervals of length 1/8
    counts = np.bincount((u[:, 0] * 8).astype(int), minlength=8)
    assert np.all(counts == n // 8)
    assert qmc.discrepancy(u) < qmc.discrepancy(np.random.default_rng(0).random((n, d)))


def test_lhs_is_latin():
    n = 100
    u = samplers.uniforms("lhs", seed=5, index=np.arange(n), dim=3, n_per_replicate=n)
    for k in range(3):
        assert sorted((u[:, k] * n).astype(int)) == list(range(n))


def test_sampler_argument_errors():
    with pytest.raises(ValueError, match="no replicates"):
        samplers.uniforms("random", seed=0, index=[0], dim=2, replicate=1)
    with pytest.raises(ValueError, match="n_per_replicate"):
        samplers.uniforms("lhs", seed=0, index=[0], dim=2)
    with pytest.raises(ValueError, match="outside the design"):
        samplers.uniforms("lhs", seed=0, index=[10], dim=2, n_per_replicate=10)
    with pytest.raises(ValueError, match="unknown sampler"):
        samplers.uniforms("halton", seed=0, index=[0], dim=2)


def test_transform_roundtrip_and_far_tail():
    z = np.array([[0.0, 0.0, 0.0], [1.5, -2.0, 0.7], [-3.0, 2.5, -1.0], [9.0, 0.3, 0.2]])
    x = uncertainty.normal_to_physical(params(), CORR, z)
    assert np.all(np.isfinite(x))
    assert x[3, 0] > 2.0 + 8 * 0.3  # beyond where the normal CDF rounds to 1
    back = uncertainty.physical_to_normal(params(), CORR, x)
    assert back == pytest.approx(z, abs=ROUNDTRIP_TOL)


def test_transform_gives_the_laws_and_the_correlation():
    n = 4096
    x = samplers.physical("sobol", params(), CORR, seed=2, index=np.arange(n))
    p = params()
    for k, q in enumerate(p):
        # scrambled Sobol' means are accurate to well under 1% of a sigma at this n
        assert x[:, k].mean() == pytest.approx(q.nominal, abs=0.01 * q.sigma)
        assert x[:, k].std() == pytest.approx(q.sigma, rel=0.01)
        assert q.lo <= x[:, k].min() and x[:, k].max() <= q.hi
    z = uncertainty.physical_to_normal(p, CORR, x)
    zc = z @ np.linalg.cholesky(CORR).T
    assert np.corrcoef(zc.T) == pytest.approx(CORR, abs=0.02)  # 2% ~ 1/sqrt(n) margin


A = np.array([0.3, -0.2, 0.25, 0.1])
EXACT_MEAN = float(np.exp(0.5 * A @ A))  # E exp(a.z), z ~ N(0, I)
EXACT_VAR = float(np.exp(2 * A @ A) - np.exp(A @ A))  # Var exp(a.z)


def f_exp(z):
    return np.exp(z @ A)


def _replicates(sampler, seed, r, n):
    return np.stack(
        [
            f_exp(
                samplers.standard_normals(
                    sampler,
                    seed=seed,
                    index=np.arange(n),
                    dim=len(A),
                    replicate=k,
                    n_per_replicate=n,
                )
            )
            for k in range(r)
        ]
    )


@pytest.mark.parametrize("sampler", ["sobol", "lhs"])
def test_rqmc_interval_coverage(sampler):
    hits = 0
    for seed in range(100):
        est = samplers.rqmc_mean(_replicates(sampler, seed, 8, 128))
        hits += est.ci95[0] <= EXACT_MEAN <= est.ci95[1]
    print(f"{sampler}: RQMC 95% CI covered the exact mean in {hits}/100 seeds")
    assert hits >= COVERAGE_MIN * 100


def test_rqmc_error_decays_faster_than_monte_carlo():
    ns = 2 ** np.arange(6, 13)
    rmse = []
    for n in ns:
        means = _replicates("sobol", 7, 16, int(n)).mean(axis=1)
        rmse.append(np.sqrt(np.mean((means - EXACT_MEAN) ** 2)))
    slope = np.polyfit(np.log(ns), np.log(rmse), 1)[0]
    gain = EXACT_VAR / ns[-1] / rmse[-1] ** 2  # plain-MC variance of the mean over RQMC's
    print(f"scrambled Sobol' RMSE slope vs N: {slope:.2f} (plain MC: -0.5); "
          f"variance reduction at N = {ns[-1]}: {gain:.0f}x")  # fmt: skip
    # smooth integrand: theory gives about -1.5; -0.8 leaves room for the noise of 16 replicates
    assert slope < -0.8
    assert gain > 100  # measured ~4000 (about N): 100 fails any plain-MC-like design


def test_rqmc_mean_refuses_bad_input():
    with pytest.raises(ValueError, match="2 replicates"):
        samplers.rqmc_mean(np.ones((1, 10)))
    with pytest.raises(ValueError, match="non-finite"):
        samplers.rqmc_mean(np.array([[1.0, np.nan], [1.0, 2.0]]))
