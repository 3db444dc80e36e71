"""FOSM and Monte Carlo sampling on functions with known moments."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as st

from sepmj.uq import stats, uncertainty
from sepmj.uq.uncertainty import Param

EXACT_TOL = 1e-10  # central differences are exact for polynomials up to degree 2


def normal(nominal, sigma, path="p"):
    return Param(path, path, "normal", nominal, sigma, -np.inf, np.inf, sigma)


PARAMS = [normal(2.0, 0.3, "a"), normal(-1.0, 0.5, "b"), normal(10.0, 2.0, "c")]
SIG = np.array([q.sigma for q in PARAMS])
MU = np.array([q.nominal for q in PARAMS])


def test_fosm_linear_exact():
    w = np.array([1.5, -2.0, 0.25])

    def f(x):
        return 3.0 + x @ w

    pts = uncertainty.fosm_points(PARAMS)
    mo = uncertainty.fosm_moments(f(pts), SIG)
    assert mo.mean == pytest.approx(3.0 + MU @ w, abs=EXACT_TOL)
    assert mo.std**2 == pytest.approx(np.sum((w * SIG) ** 2), rel=EXACT_TOL)
    assert mo.grad == pytest.approx(w, rel=1e-9)


def test_fosm_quadratic_second_order_mean_exact():
    c = np.array([0.7, -1.2, 0.05])
    b = np.array([1.0, 0.5, -0.3])

    def f(x):
        return 1.0 + (x - 1.0) @ b + ((x - 1.0) ** 2) @ c

    pts = uncertainty.fosm_points(PARAMS)
    mo = uncertainty.fosm_moments(f(pts), SIG)
    exact_mean = 1.0 + (MU - 1.0) @ b + ((MU - 1.0) ** 2 + SIG**2) @ c
    assert mo.mean == pytest.approx(exact_mean, abs=EXACT_TOL)
    assert mo.curv == pytest.approx(2 * c, rel=1e-8)


def test_importance_factors_sum_to_one_and_vector_outputs():
    rng = np.random.default_rng(3)
    pts = uncertainty.fosm_points(PARAMS)
    f = np.sin(pts @ rng.normal(size=(3, 5)))  # 5 outputs at once
    mo = uncertainty.fosm_moments(f, SIG)
    assert mo.importance.shape == (3, 5)
    assert mo.importance.sum(axis=0) == pytest.approx(np.ones(5), abs=1e-12)


def test_fosm_correlated_linear_variance():
    w = np.array([1.0, 2.0, -1.0])
    r = np.array([[1, 0.5, 0], [0.5, 1, -0.3], [0, -0.3, 1.0]])
    pts = uncertainty.fosm_points(PARAMS)
    mo = uncertainty.fosm_moments(pts @ w, SIG, r)
    cov = np.outer(SIG, SIG) * r
    assert mo.std**2 == pytest.approx(w @ cov @ w, rel=1e-10)


N_MC = 20000


def test_mc_sampling_moments_within_confidence_intervals():
    r = np.array([[1, 0.6, 0], [0.6, 1, 0], [0, 0, 1.0]])
    x = uncertainty.sample(PARAMS, r, seed=11, index=np.arange(N_MC))
    for k, q in enumerate(PARAMS):
        lo, hi = stats.mean_ci(x[:, k], level=0.999)
        assert lo < q.nominal < hi
        # variance: chi-square interval at 99.9%
        s2 = np.var(x[:, k], ddof=1)
        a, b = st.chi2.ppf([0.0005, 0.9995], N_MC - 1)
        assert (N_MC - 1) * s2 / b < q.sigma**2 < (N_MC - 1) * s2 / a
    rho = np.corrcoef(x[:, 0], x[:, 1])[0, 1]
    z = np.arctanh(rho)  # Fisher: se 1/sqrt(n-3)
    assert abs(z - np.arctanh(0.6)) < 3.3 / np.sqrt(N_MC - 3)


def test_mc_uniform_and_truncated_laws():
    from sepmj.core.schema import Dispersion
    from sepmj.uq.uncertainty import _resolve_one
    from tests.conftest import variant

    sc = variant()
    u = _resolve_one(
        sc, Dispersion(path="spring.stiffness_n_m", law="uniform", half_width_pct=10.0)
    )
    t = _resolve_one(
        sc,
        Dispersion(path="thrust.level_n", law="truncnormal", three_sigma=300.0, truncate_sigma=2.0),
    )
    x = uncertainty.sample([u, t], np.eye(2), seed=5, index=np.arange(N_MC))
    assert x[:, 0].min() >= u.lo and x[:, 0].max() <= u.hi
    assert x[:, 1].min() >= t.lo and x[:, 1].max() <= t.hi
    for k, q in enumerate((u, t)):
        lo, hi = stats.mean_ci(x[:, k], level=0.999)
        assert lo < q.nominal < hi
        assert np.std(x[:, k]) == pytest.approx(q.sigma, rel=0.03)


def test_samples_keyed_by_index_not_by_batch():
    x_all = uncertainty.sample(PARAMS, np.eye(3), 7, np.arange(100))
    x_part = uncertainty.sample(PARAMS, np.eye(3), 7, np.arange(37, 61))
    assert np.array_equal(x_all[37:61], x_part)
    assert not np.array_equal(uncertainty.sample(PARAMS, np.eye(3), 8, np.arange(100)), x_all)


def test_order_statistic_bound_and_clopper_pearson():
    # Hanson & Beard: with n = 1712 samples the maximum... use the binomial rule directly
    x = np.arange(1.0, 3001.0)
    b = stats.order_statistic_bound(x, p=0.99865, confidence=0.90, upper=True)
    k = b["rank"]
    assert st.binom.cdf(k - 1, 3000, 0.99865) >= 0.90 > st.binom.cdf(k - 2, 3000, 0.99865)
    # too few samples for a 90% bound on the 99.865th percentile
    assert stats.order_statistic_bound(np.arange(100.0))["value"] is None
    lo, hi = stats.clopper_pearson(0, 100)
    assert lo == 0 and hi == pytest.approx(1 - 0.025 ** (1 / 100), rel=1e-9)
    lo, hi = stats.clopper_pearson(5, 100)
    assert lo < 0.05 < hi


def test_normal_law_is_scipy_stats_norm_bit_for_bit():
    """The scipy.special normal law the sampler uses instead of scipy.stats.norm
    (so that a worker starts without importing scipy.stats) gives the same bits,
    tails, ends and NaN included: the samples of every campaign are unchanged."""
    rng = np.random.default_rng(7)
    u = np.concatenate(
        [rng.random(20_000), [0.0, 1.0, 1e-300, 1e-17, 1 - 1e-16, 0.5, np.nan, -0.1, 1.1]]
    )
    z = np.concatenate(
        [rng.normal(size=20_000) * 4, [0.0, -0.0, 8.3, -8.3, 40.0, -40.0, np.inf, -np.inf, np.nan]]
    )
    for ours, ref, arg in [
        (uncertainty.norm_ppf, st.norm.ppf, u),
        (uncertainty.norm_isf, st.norm.isf, u),
        (uncertainty.norm_cdf, st.norm.cdf, z),
        (uncertainty.norm_sf, st.norm.sf, z),
    ]:
        np.testing.assert_array_equal(ours(arg), ref(arg), err_msg=ours.__name__)
