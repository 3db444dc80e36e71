"""Rare events without a design point, through OpenTURNS: subset simulation and NAIS.

Both need only g(x) < 0, never its gradient, so they hold for non-smooth
events (minima over time and geometry, "any pair" events) where FORM and IS at
its design point do not. Both run on OpenTURNS (`ot.SubsetSampling`,
`ot.NAIS`) with the limit state of `sepmj.uq.otbridge`, or any vectorized g:

* **subset simulation** (Au & Beck 2001): levels of N runs; each level's
  threshold is the p0-quantile of its runs, and the next level's runs are
  Markov chains (component-wise Metropolis, proposal uniform of width
  `proposal_range` in standard space) grown from the p0 N runs below it. The
  chains advance one step per batch of p0 N worlds (OpenTURNS' block size = the
  number of seeds, so that every state depends on the chain's previous one).
  P = p0^(m-1) P_m; its CoV is Au & Beck's sqrt(sum delta_i^2),
  delta_i^2 = (1 + gamma_i)(1 - p_i) / (p_i N), with the first level's Monte
  Carlo term that OpenTURNS' own figure leaves out; the bound with fully
  correlated levels (sum delta_i) is reported beside it.
* **NAIS** (Morio 2015; non-parametric adaptive importance sampling): in
  standard normal space, iterations of N runs drawn from a Gaussian-kernel
  density fitted to the weighted runs below the rho-quantile, until that
  quantile reaches the threshold; P is the importance-sampling mean on the
  last N runs, its CI the normal one on their sample variance.

Failed worlds (NaN margin) steer both methods as failures (the conservative
reading: a world that cannot be computed is not called safe); the estimate
with them counted as safe is reported too, from the same runs (the last
level's, or the last IS sample's, failures split by their cause).

Determinism: `ot.RandomGenerator.SetSeed(seed)` before the run; the engine is
deterministic, so the same seed gives the same answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import openturns as ot

from sepmj.core.errors import SepmjError
from sepmj.uq import otbridge

METHODS = ("subset", "nais")
Z95 = 1.959963984540054
# Stands in for a failed world's NaN margin: below every threshold, far from
# overflow in OpenTURNS' quantile interpolation.
FAILED_MARGIN = -1e100
# The fewest runs below a level's threshold: the level's conditional
# probability from fewer than 10 counts has a CoV above sqrt((1 - p0) / 10)
# ~ 0.3 on its own, and the next level's chains (or NAIS's kernel) would
# grow from a handful of points.
MIN_SEEDS = 10
MAX_LEVELS = 30  # subset levels or NAIS iterations: p0^30 is below any probability asked
DEFAULT_RUNS_PER_LEVEL = {"subset": 2000, "nais": 1000}
DEFAULT_LEVEL_PROBABILITY = 0.1
PROPOSAL_RANGE = 2.0  # OpenTURNS' default: a uniform step of +-1 standard normal unit


@dataclass(frozen=True)
class RareOptions:
    """Parameters of a subset or NAIS run.

    Attributes:
        level_probability: p0 in (0, 0.5]: subset's conditional probability per
            level; NAIS's quantile level rho.
        runs_per_level: N, runs per level or iteration (None: the method's default).
        proposal_range: subset's Metropolis step width, standard normal units.
        max_levels: give up after this many levels or iterations.
    """

    level_probability: float = DEFAULT_LEVEL_PROBABILITY
    runs_per_level: int | None = None
    proposal_range: float = PROPOSAL_RANGE
    max_levels: int = MAX_LEVELS

    def n(self, method: str) -> int:
        if self.runs_per_level is None:
            return DEFAULT_RUNS_PER_LEVEL[method]
        return int(self.runs_per_level)


def check_options(method: str, opts: RareOptions) -> None:
    """SepmjError (one sentence) for options that cannot give an estimate."""
    if method not in METHODS:
        raise SepmjError(f"unknown rare-event method {method!r}; choose {' or '.join(METHODS)}")
    p0 = opts.level_probability
    if not (isinstance(p0, float | int) and 0.0 < p0 <= 0.5):
        raise SepmjError(
            f"--level-probability must be in (0, 0.5], got {p0!r}: each level keeps that "
            "fraction of its runs, and above one half a level learns nothing"
        )
    n = opts.n(method)
    need = math.ceil(MIN_SEEDS / p0)
    if n < need:
        raise SepmjError(
            f"--runs-per-level {n} is too few to estimate anything at level probability "
            f"{p0:g}: a level needs at least {MIN_SEEDS} runs below its threshold "
            f"({MIN_SEEDS} / {p0:g} = {need} runs), or its conditional probability has a "
            "CoV above 0.3 on its own and the next level grows from a handful of points"
        )


@dataclass(frozen=True)
class RareResult:
    """A subset or NAIS estimate of P(g(X) < 0).

    Attributes:
        method: "subset" or "nais".
        p: the estimate, failed worlds counted as failures.
        ci95: (lo, hi) normal 95% interval (lo clipped at 0).
        cov: coefficient of variation (std error / p; inf when p = 0).
        std_error: of p.
        p_failed_as_safe, ci95_failed_as_safe: the same with failed worlds safe.
        runs: limit-state evaluations (worlds run). failed: those that were NaN.
        levels: subset levels, or NAIS iterations.
        runs_per_level: N as run.
        thresholds: (levels,) each level's threshold on g (the last is 0).
        conditional_p: (levels,) subset's P(F_i | F_i-1); NAIS: empty.
        gamma: (levels,) subset's chain correlation factors; NAIS: empty.
        cov_correlated_levels: subset's CoV bound with fully correlated levels.
        seed: the OpenTURNS seed.
        message: one sentence on the outcome.
    """

    method: str
    p: float
    ci95: tuple[float, float]
    cov: float
    std_error: float
    p_failed_as_safe: float
    ci95_failed_as_safe: tuple[float, float]
    runs: int
    failed: int
    levels: int
    runs_per_level: int
    thresholds: tuple[float, ...]
    seed: int
    message: str
    conditional_p: tuple[float, ...] = field(default_factory=tuple)
    gamma: tuple[float, ...] = field(default_factory=tuple)
    cov_correlated_levels: float | None = None


def _ci(p: float, se: float) -> tuple[float, float]:
    return (max(0.0, p - Z95 * se), p + Z95 * se)


class _Steered:
    """g with NaN margins replaced by FAILED_MARGIN; counts runs and failures, and
    keeps the range of the margins seen (lo, hi)."""

    def __init__(self, g: Callable[[np.ndarray], np.ndarray]) -> None:
        self.g, self.runs, self.failed = g, 0, 0
        self.lo, self.hi = math.inf, -math.inf

    def __call__(self, x: np.ndarray) -> np.ndarray:
        y = np.asarray(self.g(x), dtype=float).reshape(-1)
        bad = np.isnan(y)
        self.runs += len(y)
        self.failed += int(np.count_nonzero(bad))
        if not bad.all():
            self.lo = min(self.lo, float(np.min(y[~bad])))
            self.hi = max(self.hi, float(np.max(y[~bad])))
        return np.where(bad, FAILED_MARGIN, y)

    def held(self) -> str:
        """A sentence when every margin seen was one value ("" otherwise)."""
        if self.lo != self.hi:
            return ""
        return (
            f"every run's margin was {self.lo:.6g}: a margin held at one value gives the "
            "levels nothing to steer by (recontact's is the clamped gap in every world "
            "that separates; give a clearance window opening after the spring stroke, "
            "min_clearance@T0..T1<0)"
        )


def _run(algo, steered: _Steered, budget: int, what: str) -> None:
    # OpenTURNS keeps a borrowed reference to the callback: hold it for the run
    steered.stop = lambda: steered.runs >= budget
    algo.setStopCallback(steered.stop)
    try:
        algo.run()
    except Exception as e:  # OpenTURNS raises its own exception types through SWIG
        if steered.runs >= budget:
            raise SepmjError(
                f"{what} did not reach the event within {budget} runs: it may be "
                "unreachable, or rarer than the levels allowed (raise --runs-per-level "
                "or --level-probability)"
            ) from None
        if steered.held():
            raise SepmjError(f"{what} failed: {steered.held()}") from None
        raise SepmjError(f"{what} failed in OpenTURNS: {str(e).strip()}") from None


def _stopped_short(algo, levels: int, threshold: float) -> bool:
    """Whether OpenTURNS ended its levels short of the event.

    It ends them, keeping the product so far as its estimate, when a new level's
    indicator has no variance: no run strictly below the new quantile (ties, a
    margin held at one value, or chains stuck in a thin set), or every run in
    the event (then the estimate stands). The last completed level's runs below
    its threshold seeded that new level: if one of them is outside the event,
    the new level was not all in it, and the stop was short.
    """
    y = np.array(algo.getOutputSample(levels - 1, ot.SubsetSampling.BOTH)).ravel()
    seeds = y[y < threshold]
    return seeds.size == 0 or bool(np.any(seeds >= 0.0))


def subset_simulation(
    g: Callable[[np.ndarray], np.ndarray],
    distribution: ot.Distribution,
    opts: RareOptions = RareOptions(),
    *,
    seed: int = 0,
) -> RareResult:
    """Subset simulation of P(g(X) < 0), X ~ distribution (`ot.SubsetSampling`).

    Args:
        g: vectorized limit state of physical inputs, (n, P) -> (n,), NaN failed.
        distribution: the inputs' joint law (`otbridge.joint_distribution`).
        opts: p0, N and the chains' step (`check_options` is applied).
        seed: OpenTURNS seed.
    """
    check_options("subset", opts)
    p0, dim = float(opts.level_probability), distribution.getDimension()
    seeds = int(p0 * opts.n("subset"))
    chains = math.ceil(opts.n("subset") / seeds)
    n = seeds * chains  # N as run: one batch of `seeds` worlds per chain step
    steered = _Steered(g)
    f, _ = otbridge.vectorized_function(steered, dim)
    event = ot.ThresholdEvent(ot.CompositeRandomVector(f, ot.RandomVector(distribution)),
                              ot.Less(), 0.0)  # fmt: skip
    ot.RandomGenerator.SetSeed(int(seed))
    algo = ot.SubsetSampling(event, float(opts.proposal_range), p0)
    algo.setBlockSize(seeds)
    algo.setMaximumOuterSampling(chains)
    algo.setKeepSample(True)
    _run(algo, steered, opts.max_levels * n, "subset simulation")
    r = algo.getResult()
    p = float(r.getProbabilityEstimate())
    cum = np.array(algo.getProbabilityEstimatePerStep())
    pc = np.r_[cum[0], cum[1:] / cum[:-1]]
    gam = np.array(algo.getGammaPerStep())
    with np.errstate(divide="ignore", invalid="ignore"):
        di = np.sqrt((1.0 + gam) * (1.0 - pc) / (pc * n))
    cov = float(np.sqrt(np.sum(di**2))) if p > 0 else math.inf
    bound = float(np.sum(di)) if p > 0 else math.inf
    se = cov * p if p > 0 else math.inf
    levels = int(algo.getStepsNumber())
    thresholds = tuple(float(t) for t in algo.getThresholdPerStep())
    if p > 0.0 and thresholds[-1] > 0.0 and _stopped_short(algo, levels, thresholds[-1]):
        raise SepmjError(
            f"subset simulation stopped at a level threshold of {thresholds[-1]:.6g}, "
            f"above the event's 0, after {steered.runs} runs: no run of the next level "
            "fell below its p0 quantile (ties in the margin: it holds one value over a "
            "region, as a minimum held at its start does), so the "
            f"{p:.3g} it would report is no estimate of P; give an event whose margin "
            "varies where it is safe (a clearance window starting after the spring "
            "stroke, min_clearance@T0..T1<0, for recontact)"
        )
    ratio, note = 1.0, ""
    if steered.failed:
        y = np.array(algo.getOutputSample(levels - 1, ot.SubsetSampling.BOTH)).ravel()
        below = np.count_nonzero(y < 0)
        if thresholds[-1] == 0.0 and below:
            ratio = float(np.count_nonzero((y < 0) & (y > FAILED_MARGIN))) / below
        else:
            ratio, note = math.nan, "; the estimate with failed worlds safe is not available"
    ps = p * ratio
    msg = (
        f"{levels} level(s) of {n} runs, p0 = {p0:g}; {steered.failed} failed world(s), "
        f"counted as failures{note}"
    )
    if p == 0.0:
        msg += "; no run reached the event: p = 0 is no estimate"
        if steered.held():
            msg += "; " + steered.held()
    return RareResult(
        "subset", p, _ci(p, se), cov, se, ps, _ci(ps, se * ratio) if ratio == ratio else
        (math.nan, math.nan), steered.runs, steered.failed, levels, n, thresholds,
        int(seed), msg, tuple(float(v) for v in pc), tuple(float(v) for v in gam), bound,
    )  # fmt: skip


def nais(
    g: Callable[[np.ndarray], np.ndarray],
    distribution: ot.Distribution,
    opts: RareOptions = RareOptions(),
    *,
    seed: int = 0,
) -> RareResult:
    """NAIS estimate of P(g(X) < 0), X ~ distribution (`ot.NAIS`, in standard normal space).

    The kernel density lives in the standard space of the distribution's
    iso-probabilistic transform, so no run is drawn outside a bounded law's
    support. Arguments as `subset_simulation`; p0 is NAIS's quantile level.
    """
    check_options("nais", opts)
    rho, n, dim = float(opts.level_probability), opts.n("nais"), distribution.getDimension()
    to_x = distribution.getInverseIsoProbabilisticTransformation()
    steered = _Steered(g)

    def g_u(u: np.ndarray) -> np.ndarray:
        return steered(np.array(to_x(u)))

    f, _ = otbridge.vectorized_function(g_u, dim)
    std = ot.Normal(dim)
    event = ot.ThresholdEvent(ot.CompositeRandomVector(f, ot.RandomVector(std)), ot.Less(), 0.0)
    ot.RandomGenerator.SetSeed(int(seed))
    algo = ot.NAIS(event, rho)
    algo.setMaximumOuterSampling(1)
    algo.setBlockSize(n)  # one batch of N worlds per iteration
    _run(algo, steered, opts.max_levels * n, "NAIS")
    r = algo.getResult()
    u = np.array(r.getAuxiliaryInputSample())
    y = np.array(r.getAuxiliaryOutputSample()).ravel()
    w = np.exp(
        np.array(std.computeLogPDF(u)).ravel()
        - np.array(r.getAuxiliaryDistribution().computeLogPDF(u)).ravel()
    )
    est = []
    for hit in (y < 0, (y < 0) & (y > FAILED_MARGIN)):
        v = w * hit
        est.append((float(v.mean()), float(v.std(ddof=1) / np.sqrt(len(v)))))
    (p, se), (ps, se_s) = est
    cov = se / p if p > 0 else math.inf
    levels = int(algo.getStepsNumber())
    msg = (
        f"{levels} iteration(s) of {n} runs, quantile level {rho:g}; {steered.failed} failed "
        "world(s), counted as failures"
    )
    if p == 0.0:
        msg += "; no run reached the event: p = 0 is no estimate"
        if steered.held():
            msg += "; " + steered.held()
    return RareResult(
        "nais", p, _ci(p, se), cov, se, ps, _ci(ps, se_s), steered.runs, steered.failed,
        levels, n, tuple(float(t) for t in algo.getThresholdPerStep()), int(seed), msg,
    )  # fmt: skip


def estimate(
    method: str,
    g: Callable[[np.ndarray], np.ndarray],
    distribution: ot.Distribution,
    opts: RareOptions = RareOptions(),
    *,
    seed: int = 0,
) -> RareResult:
    """`subset_simulation` or `nais` by name: the one entry the command and the tests use."""
    check_options(method, opts)
    return (subset_simulation if method == "subset" else nais)(g, distribution, opts, seed=seed)
