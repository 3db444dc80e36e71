"""Rare events with no design point: subset simulation and NAIS through OpenTURNS.

Known answers on the four-branch series system, failed worlds counted both
ways, determinism, and `sepmj reliability --method subset|nais` end to end
with its bad input.
"""

from __future__ import annotations

import json

import numpy as np
import openturns as ot
import pytest
from scipy import integrate
from scipy import stats as st

from sepmj.cli.main import main
from sepmj.core.errors import SepmjError
from sepmj.uq.reliability import rare

SHORT = [
    "--set",
    "analysis.times_after_release_s=[0.6]",
    "--set",
    "analysis.end_after_release_s=0.6",
]
# published: 2.2228e-3 for k = 7 (otbenchmark's FourBranchSerialSystemReliability;
# Echard et al. 2011, 1e6 Monte Carlo runs)
FOUR_BRANCH_PUBLISHED = 0.2222795066194439887e-2


def four_branch(x, k=7.0):
    """The four-branch series system (Waarts 2000; UQLab, OpenTURNS benchmark), x ~ N(0, I2)."""
    x1, x2 = x[:, 0], x[:, 1]
    q = 3 + 0.1 * (x1 - x2) ** 2
    s = (x1 + x2) / np.sqrt(2)
    return np.min([q - s, q + s, (x1 - x2) + k / np.sqrt(2), (x2 - x1) + k / np.sqrt(2)], axis=0)


def four_branch_exact(k=7.0) -> float:
    """In v = ((x1 + x2), (x1 - x2)) / sqrt 2 the safe set is |v1| < 3 + 0.2 v2^2, |v2| < k / 2."""
    inner = integrate.quad(
        lambda u: (st.norm.cdf(3 + 0.2 * u * u) - 0.5) * st.norm.pdf(u),
        0.0, k / 2, epsabs=1e-15, epsrel=1e-13,
    )[0]  # fmt: skip
    return 1.0 - 4.0 * inner


def test_four_branch_reference():
    assert four_branch_exact(7.0) == pytest.approx(FOUR_BRANCH_PUBLISHED, rel=1e-9)


@pytest.mark.parametrize(
    ("method", "opts"),
    [
        ("subset", rare.RareOptions(runs_per_level=2000)),
        ("nais", rare.RareOptions(runs_per_level=1000)),
    ],
)
def test_four_branch_ci_covers_the_known_value(method, opts):
    """100 independent seeds through the command's entry (`rare.estimate`): the 95%
    interval covers the known P in at least 90 of them."""
    ref = four_branch_exact(7.0)
    dist = ot.Normal(2)
    runs = [rare.estimate(method, four_branch, dist, opts, seed=s) for s in range(100)]
    covered = sum(r.ci95[0] <= ref <= r.ci95[1] for r in runs)
    ps = np.array([r.p for r in runs])
    assert covered >= 90, covered
    assert abs(ps.mean() - ref) < 3 * ps.std(ddof=1) / 10  # no bias beyond the noise
    assert all(r.runs == r.levels * r.runs_per_level for r in runs)


def test_failed_worlds_steer_as_failures_and_are_reported_safe():
    """A NaN region on the safe side: counted as failure it adds its mass, counted as
    safe the estimate is the four-branch one."""

    def g(x):
        y = four_branch(x)
        y[(x[:, 0] > 2.2) & (x[:, 1] > 2.2)] = np.nan  # P(region) = sf(2.2)^2 = 1.9e-4
        return y

    mass = st.norm.sf(2.2) ** 2
    ref = four_branch_exact(7.0)
    for method in rare.METHODS:
        r = rare.estimate(method, g, ot.Normal(2), seed=11)
        assert r.failed > 0
        assert r.p_failed_as_safe < r.p
        assert r.ci95_failed_as_safe[0] <= ref <= r.ci95_failed_as_safe[1]
        assert r.ci95[0] <= ref + mass <= r.ci95[1]


def test_same_seed_same_answer():
    a = rare.estimate("subset", four_branch, ot.Normal(2), seed=5)
    b = rare.estimate("subset", four_branch, ot.Normal(2), seed=5)
    c = rare.estimate("subset", four_branch, ot.Normal(2), seed=6)
    assert a == b and a.p != c.p
    a = rare.estimate("nais", four_branch, ot.Normal(2), seed=5)
    assert a == rare.estimate("nais", four_branch, ot.Normal(2), seed=5)


def test_unreachable_event_is_said():
    opts = rare.RareOptions(runs_per_level=200, max_levels=4)
    for method in rare.METHODS:  # g >= 1 everywhere: levels creep towards 1, never 0
        with pytest.raises(SepmjError, match="did not reach the event within 800 runs"):
            rare.estimate(method, lambda x: 1.0 + (x**2).sum(1), ot.Normal(2), opts, seed=1)
    r = rare.estimate("subset", lambda x: 1.0 + 0 * x[:, 0], ot.Normal(2), opts, seed=1)
    assert r.p == 0.0 and "p = 0 is no estimate" in r.message
    # a margin held at one value (recontact's, where every world separates) is said
    assert "every run's margin was 1: a margin held at one value" in r.message
    with pytest.raises(SepmjError, match="NAIS failed: every run's margin was 1: a margin held"):
        rare.estimate("nais", lambda x: 1.0 + 0 * x[:, 0], ot.Normal(2), opts, seed=1)


def test_ties_that_stop_openturns_short_of_the_event_are_said():
    """g >= 0.7 everywhere, held at 0.7 beyond x1 = 2 (23% of the first level's
    seeds): the second level's quantile is 0.7 and no run lies below it, where
    OpenTURNS ends and reports p0 = 0.1; that is no estimate of P = 0."""

    def g(x):
        return np.where(x[:, 0] >= 2.0, 0.7, 1.0 - 0.1 * x[:, 0])

    for seed in (1, 2):
        with pytest.raises(SepmjError, match="stopped at a level threshold of 0.8"):
            rare.estimate("subset", g, ot.Normal(2), rare.RareOptions(runs_per_level=500),
                          seed=seed)  # fmt: skip


@pytest.mark.parametrize(
    ("p0", "n", "msg"),
    [
        (0.6, 2000, r"must be in \(0, 0.5\]"),
        (0.0, 2000, r"must be in \(0, 0.5\]"),
        (0.1, 99, "too few to estimate anything"),
        (0.5, 19, "at least 10 runs below"),
    ],
)
def test_options_that_estimate_nothing(p0, n, msg):
    with pytest.raises(SepmjError, match=msg):
        rare.check_options("subset", rare.RareOptions(level_probability=p0, runs_per_level=n))


# --- the command ---------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("method", rare.METHODS)
def test_reliability_rare_method_writes_json(tmp_path, method):
    out = tmp_path / "rel"
    argv = ["reliability", "--event", "d_rel@0.6<30", "--method", method]
    argv += ["--runs-per-level", "100", "--seed", "3", *SHORT, "--out", str(out), "--quiet"]
    assert main(argv) == 0
    r = json.loads((out / "reliability.json").read_text())
    for key in ("event", "method", "p", "ci95", "cov", "runs", "failed", "seed"):
        assert key in r
    d = r[method]
    assert r["runs"] == d["levels"] * d["runs_per_level"] == r["runs_by_stage"][method]
    assert r["ci95"][0] <= r["p"] <= r["ci95"][1] and 0 < r["p"] < 0.5
    assert d["thresholds"][-1] == 0.0 and r["failed"] == 0
    assert d["failed_counted_as_safe"]["p"] == r["p"]
    assert r["beta"] == pytest.approx(-st.norm.ppf(r["p"]))


@pytest.mark.parametrize(
    ("args", "msg"),
    [
        (["--method", "subset", "--runs", "500"], "--runs is the importance-sampling"),
        (["--method", "nais", "--runs", "500"], "--runs is the importance-sampling"),
        (["--method", "subset", "--level-probability", "0.6"], r"in \(0, 0.5\]"),
        (["--method", "subset", "--level-probability", "0"], r"in \(0, 0.5\]"),
        (["--method", "nais", "--level-probability", "-0.1"], r"in \(0, 0.5\]"),
        (["--method", "subset", "--runs-per-level", "50"], "too few to estimate anything"),
        (["--method", "nais", "--runs-per-level", "0"], "too few to estimate anything"),
        (["--method", "form", "--runs-per-level", "500"], "uses none"),
        (["--method", "is", "--level-probability", "0.2"], "uses none"),
        (["--method", "form", "--workers", "2"], "runs its FORM batches in process"),
        (["--method", "subset", "--seed", "-1"], "--seed must be >= 0"),
    ],
)
def test_reliability_rare_bad_input_exit_2_nothing_written(tmp_path, capsys, args, msg):
    out = tmp_path / "rel"
    assert main(["reliability", "--event", "d_rel@0.6<30", *args, *SHORT, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sepmj: error: ") and "\n" not in err.strip()
    assert pytest.importorskip("re").search(msg, err)
    assert not out.exists()


@pytest.mark.slow
def test_subset_inside_plain_monte_carlo_on_our_model():
    """The reduced version of tools/bench_subset_mc.py: on the paper case cut to +0.6 s,
    d_rel@0.6<28 (p ~ 1e-2): the subset estimate (500 runs per level) lies inside the
    Clopper-Pearson 95% interval of 2,000 plain Monte Carlo runs."""
    from sepmj.core import scenario
    from sepmj.uq import otbridge, uncertainty

    sc = scenario.load(None, SHORT[1::2])
    model = otbridge.EngineModel(sc, "d_rel@0.6<28")
    params = uncertainty.resolve(sc)
    x = uncertainty.sample(params, uncertainty.correlation_matrix(sc), 7, np.arange(2000))
    k = int(np.count_nonzero(model(x) < 0))
    lo, hi = st.beta.ppf(0.025, k, 2000 - k + 1), st.beta.ppf(0.975, k + 1, 2000 - k)
    opts = rare.RareOptions(runs_per_level=500)
    r = rare.estimate("subset", model, otbridge.joint_distribution(sc), opts, seed=1)
    assert 5 <= k <= 60 and r.levels >= 2
    assert lo <= r.p <= hi, (k, r.p, (lo, hi))
    assert model.runs == 2000 + r.runs
