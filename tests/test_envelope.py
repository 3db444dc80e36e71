"""Tests for sepmj.uq.envelope against the exponential law's known quantiles."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as st

from sepmj.uq import envelope

# Empirical quantiles of n samples have a standard error sqrt(p (1 - p) / n) / f(q_p);
# 5 of them is a 1-in-a-million miss for a fixed seed that never reruns differently.
N_SE = 5.0
# Coverage measured over TRIALS independent intervals, binomial standard error
# sqrt(c (1 - c) / TRIALS): allow 3 of them below the nominal confidence.
TRIALS = 2000
COVERAGE_SE = 3.0


def exp_quantile(p):
    """The rate-1 exponential law's p-quantile."""
    return -np.log1p(-np.asarray(p))


def test_quantiles_of_exponential_samples():
    n = 50_000
    x = np.random.default_rng(1).exponential(size=n)
    env = envelope.percentile_envelope(x)
    q = exp_quantile(envelope.PROBABILITIES)
    se = np.sqrt(env.probabilities * (1 - env.probabilities) / n) / (1 - env.probabilities)
    np.testing.assert_array_less(np.abs(env.values[:, 0] - q), N_SE * se)
    # the intervals bracket the estimate, and exist for n = 50,000 at 0.135 %
    assert np.all(env.lower[:, 0] <= env.values[:, 0])
    assert np.all(env.values[:, 0] <= env.upper[:, 0])
    assert env.n.tolist() == [n]
    # an exponential is never negative: nor is its empirical lower envelope
    assert env.values[0, 0] > 0


@pytest.mark.parametrize("p", [0.05, 0.5, 0.9])
def test_interval_coverage(p):
    n = 200
    # one trial per column: (n, TRIALS)
    x = np.random.default_rng(2).exponential(size=(n, TRIALS))
    env = envelope.percentile_envelope(x, probabilities=(p,), confidence=0.95)
    q = exp_quantile(p)
    covered = (env.lower[0] <= q) & (q < env.upper[0])
    rate = covered.mean()
    assert rate >= 0.95 - COVERAGE_SE * np.sqrt(0.95 * 0.05 / TRIALS), rate


def test_ranks_are_the_binomial_ones():
    for n, p in [(200, 0.5), (1000, 0.99865), (20_000, 0.00135), (37, 0.1)]:
        lo, hi = envelope.quantile_ci_ranks(n, p, 0.95)
        f = st.binom(n, p).cdf
        assert f(hi - 1) - f(lo - 1) >= 0.95
        # the tightest such ranks: one step in on either side loses coverage
        assert f(lo - 1) <= 0.025 < f(lo)
        assert f(hi - 2) < 0.975 <= f(hi - 1)


def test_too_few_samples_give_no_bound():
    x = np.random.default_rng(3).exponential(size=(1000, 3))
    x[:, 2] = np.nan  # a grid point where every sample failed
    env = envelope.percentile_envelope(x)
    # 1000 samples cannot bound the 0.135 % quantile from below, nor 99.865 % from above
    assert np.all(np.isnan(env.lower[0, :2])) and np.all(np.isnan(env.upper[2, :2]))
    assert np.all(np.isfinite(env.upper[0, :2])) and np.all(np.isfinite(env.lower[2, :2]))
    assert np.all(np.isnan(env.values[:, 2])) and env.n.tolist() == [1000, 1000, 0]


def test_bad_input():
    with pytest.raises(ValueError, match="probabilities"):
        envelope.percentile_envelope(np.ones(5), probabilities=(0.0,))
    with pytest.raises(ValueError, match="shape"):
        envelope.percentile_envelope(np.ones((2, 2, 2)))


def test_all_finite_fast_path_equals_the_per_column_one():
    x = np.random.default_rng(4).exponential(size=(3000, 4))
    fast = envelope.percentile_envelope(x)
    # a NaN column sends the same columns through the per-column path
    slow = envelope.percentile_envelope(np.column_stack([x, np.full(3000, np.nan)]))
    for a, b in ((fast.values, slow.values), (fast.lower, slow.lower), (fast.upper, slow.upper)):
        np.testing.assert_array_equal(a, b[:, :4])
