"""Sequential stopping: run until every target's 95% interval is narrow enough.

A target is the relative half-width of a 95% confidence interval:

    mean:QUANTITY=REL    E[QUANTITY], e.g. mean:d_rel@3=1% or mean:clearance@0.6=2%
    std:QUANTITY=REL     the standard deviation of QUANTITY
    p:EVENT=REL          P(EVENT), e.g. p:t_reach@safe>0.5=10%
    p_unsafe@T=REL       P(d_rel < safe distance) at T
    p_recontact=REL      P(recontact)

QUANTITY and EVENT are those of `sepmj.uq.quantities` (the names of
stats.json, d_rel_m@T and the like, are accepted too); REL a fraction (0.005)
or a percentage (0.5%).

The rule, and why it does not bias the estimates:

* the stop is looked at only at fixed check points, the minimum run count
  times 1, 2, 4, 8, ... (for Sobol' RQMC, the replicates times a power of two
  per replicate), and at the cap (`--runs`); the statistics at a check point
  use exactly its first n samples. Sample i is a function of (seed, i) alone,
  so the same seed stops at the same n whatever the chunking, the workers,
  the cluster or a resume;
* a minimum run count (1,000 by default) and doubling check points keep the
  number of looks to a few: the bias a data-dependent stop can give is at
  most of the order of the interval's width divided by the number of samples
  at the first look, and `tests/test_stopping.py` measures it on streams with
  known answers (bias below a tenth of the half-width, coverage at 95%).
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass

import numpy as np
from scipy import stats as st

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario
from sepmj.core.vschema import VehicleScenario
from sepmj.uq import quantities, stats
from sepmj.uq.quantities import Event, Quantity

OUTPUTS = ("d_rel_m", "rel_x_m", "rel_y_m", "rel_z_m")
KINDS = ("mean", "std", "p", "p_unsafe", "p_recontact")
DEFAULT_MIN_RUNS = 1000
LEVEL = 0.95
RULE = (
    "stop at the first check point (min_runs x 1, 2, 4, ..., and the cap) where every "
    "target's relative 95% half-width, computed on exactly the first n samples, is met; "
    "few, fixed looks and a minimum run count keep the stop from biasing the estimates"
)

_SYNTAX = (
    "mean:QUANTITY=REL, std:QUANTITY=REL, p:EVENT=REL, p_unsafe@T=REL or p_recontact=REL "
    "(QUANTITY e.g. d_rel@3 or clearance@0.6, EVENT e.g. t_reach@safe>0.5: "
    "docs/explanation/statistics.md, 'Quantities and events'; REL e.g. 0.01 or 1%)"
)


@dataclass(frozen=True)
class Target:
    """One stopping target.

    Attributes:
        text: as given.
        kind: "mean", "std", "p_unsafe" or "p_recontact".
        output: an OUTPUTS name (mean, std), else None.
        time_s: the analysis time after release, s (None for p_recontact).
        rel_halfwidth: the required relative half-width of the 95% interval.
        quantity: the parsed QUANTITY of a mean or std target given a scenario.
        event: the parsed EVENT of a p target.
    """

    text: str
    kind: str
    output: str | None
    time_s: float | None
    rel_halfwidth: float
    quantity: Quantity | None = None
    event: Event | None = None


def parse_target(text: str, times_s: tuple[float, ...], sc: Scenario | None = None) -> Target:
    """Parse one --until TARGET against the scenario's analysis times.

    Given the scenario, a mean or std target takes any QUANTITY and a p target
    any EVENT (`sepmj.uq.quantities`); without it, the outputs at analysis times.

    Raises:
        SepmjError: bad syntax, an unknown kind or output, a time that is not an
            analysis time, or a width that is not a positive number.
    """
    where = f"--until {text}"
    lhs, eq, rhs = text.partition("=")
    if not eq:
        raise SepmjError(f"{where}: expected {_SYNTAX}")
    rel = _fraction(rhs.strip(), where)
    lhs = lhs.strip()
    if lhs == "p_recontact":
        return Target(text, "p_recontact", None, None, rel)
    if sc is not None:
        general = _parse_general(text, lhs, rel, sc)
        if general is not None:
            return general
        if isinstance(sc, VehicleScenario):
            raise SepmjError(
                f"{where}: a vehicle's targets are mean:PAIR:QUANTITY=REL, std:PAIR:QUANTITY=REL, "
                "p:PAIR:EVENT=REL or p_recontact=REL (any pair), e.g. "
                "mean:payload-fairing_left:min_clearance=2% "
                "(docs/explanation/statistics.md, 'Quantities and events')"
            )
    m = re.fullmatch(r"(mean|std)\s*:\s*(\w+)\s*@\s*(\S+)|(p_unsafe)\s*@\s*(\S+)", lhs)
    if m is None:
        kind = re.split(r"[:@]", lhs)[0]
        near = difflib.get_close_matches(kind, KINDS, n=1)
        hint = f" (did you mean {near[0]}?)" if near and near[0] != kind else ""
        raise SepmjError(f"{where}: '{lhs}' is not a target{hint}; expected {_SYNTAX}")
    kind = m.group(1) or m.group(4)
    output = m.group(2)
    t_text = m.group(3) or m.group(5)
    if output is not None and output not in OUTPUTS:
        near = difflib.get_close_matches(output, OUTPUTS, n=1)
        hint = f" (did you mean {near[0]}?)" if near else ""
        raise SepmjError(
            f"{where}: '{output}' is not an output{hint}; outputs: {', '.join(OUTPUTS)}"
        )
    try:
        t = float(t_text.removesuffix("s"))
    except ValueError:
        raise SepmjError(f"{where}: the time '{t_text}' is not a number") from None
    match = [x for x in times_s if abs(x - t) < 1e-9]
    if not match:
        have = ", ".join(f"{x:g}" for x in times_s)
        raise SepmjError(f"{where}: {t:g} s is not an analysis time (the scenario's: {have} s)")
    return Target(text, kind, output, float(match[0]), rel)


def _parse_general(text: str, lhs: str, rel: float, sc: Scenario) -> Target | None:
    """A mean/std target on any QUANTITY, or a p:EVENT target; None for the others."""
    kind, colon, rest = (x.strip() for x in lhs.partition(":"))
    if not colon or kind not in ("mean", "std", "p"):
        return None
    try:
        if kind == "p":
            safe_path = quantities.SAFE_PATH
            paths = [d.path for d in sc.dispersions]
            ev = quantities.parse_event(rest, sc, [safe_path] if safe_path in paths else [])
            return Target(text, "p", None, None, rel, event=ev)
        q = quantities.parse_quantity(rest, sc)
    except SepmjError as e:
        raise SepmjError(f"--until {text}: {e}") from None
    return Target(text, kind, q.stats_name, q.time_s, rel, quantity=q)


def _fraction(text: str, where: str) -> float:
    pct = text.endswith("%")
    try:
        v = float(text.removesuffix("%"))
    except ValueError:
        raise SepmjError(f"{where}: the width '{text}' is not a number") from None
    v = v / 100 if pct else v
    if not (math.isfinite(v) and v > 0):
        raise SepmjError(f"{where}: the relative half-width must be a positive number")
    return v


def check_points(min_runs: int, cap: int, block: int = 1) -> list[int]:
    """The run counts where the stop is looked at: min_runs rounded up to a
    multiple of block, doubled until the cap, and the cap itself. (K,) sorted."""
    n0 = max(block, -(-min_runs // block) * block)
    pts = []
    n = n0
    while n < cap:
        pts.append(n)
        n *= 2
    pts.append(cap)
    return pts


def _t(n: int) -> float:
    return float(st.t.ppf(0.5 + LEVEL / 2, max(n - 1, 1)))


def _iid(kind: str, x: np.ndarray) -> tuple[float, float]:
    """(estimate, half-width) of the mean or std of finite x, i.i.d. samples."""
    x = x[np.isfinite(x)]
    n = len(x)
    if n < 3:
        return float("nan"), float("inf")
    s = float(np.std(x, ddof=1))
    if kind == "mean":
        return float(np.mean(x)), _t(n) * s / math.sqrt(n)
    # std: the delta method on the sample variance, free of a normality assumption
    m4 = float(np.mean((x - x.mean()) ** 4))
    var_s2 = max(m4 - (n - 3) / (n - 1) * s**4, 0.0) / n
    z = float(st.norm.ppf(0.5 + LEVEL / 2))
    return s, z * math.sqrt(var_s2) / (2 * s) if s > 0 else float("inf")


def replicate_mean_ci(values: np.ndarray) -> tuple[float, float]:
    """(mean, Student-t 95% half-width) over R independent replicate estimates (R,);
    (nan, inf) with fewer than 2 finite ones."""
    v = values[np.isfinite(values)]
    r = len(v)
    if r < 2:
        return float("nan"), float("inf")
    return float(v.mean()), _t(r) * float(v.std(ddof=1)) / math.sqrt(r)


def _per_replicate(kind: str, x: np.ndarray, rep: np.ndarray, nrep: int) -> np.ndarray:
    out = np.full(nrep, np.nan)
    for r in range(nrep):
        xr = x[(rep == r) & np.isfinite(x)]
        if len(xr) > 1:
            out[r] = xr.mean() if kind in ("mean", "p") else xr.std(ddof=1)
    return out


@dataclass(frozen=True)
class Evaluation:
    """A target at a check point: the estimate, its 95% interval and the verdict."""

    target: str
    runs: int
    estimate: float | None
    ci95: tuple[float, float] | None
    rel_halfwidth: float | None
    met: bool


def evaluate(
    target: Target,
    table: dict,
    safe_m: np.ndarray,
    times_s: tuple[float, ...],
    replicates: int | None = None,
) -> Evaluation:
    """The target's relative 95% half-width on a samples table (its first n rows).

    Args:
        table: samples columns, (n, ...) each (`mc.sample_columns` plus "index").
        safe_m: (n,) the safe distance of each sample, m.
        times_s: the analysis times, s.
        replicates: R for randomized QMC (sample i belongs to replicate i % R):
            intervals from the R replicate estimates; None for i.i.d. samples.

    Failed samples are excluded from means and standard deviations; for
    probabilities the interval is the hull of the one among good samples and
    the one counting every failed sample as an event.
    """
    n = len(table["index"])
    failed = table["failed"].astype(bool)
    ok = ~failed
    if target.kind == "p_recontact":
        event = table["recontact"].astype(bool)
    elif target.kind == "p":
        ev = target.event
        g = ev.margin(table, safe_m if ev.threshold_param is not None else None)
        with np.errstate(invalid="ignore"):
            event = g < 0
    elif target.quantity is not None:
        x = np.where(ok, target.quantity.values(table), np.nan)
        return _moment_verdict(target, table, x, n, replicates)
    elif target.kind == "p_unsafe":
        j = times_s.index(target.time_s)
        event = table["d_rel_m"][:, j] < safe_m
    else:
        j = times_s.index(target.time_s)
        k = OUTPUTS.index(target.output)
        x = table["d_rel_m"][:, j] if k == 0 else table["rel_pos_m"][:, j, k - 1]
        x = np.where(ok, x, np.nan)
        return _moment_verdict(target, table, x, n, replicates)
    if replicates:
        rep = np.asarray(table["index"]) % replicates
        good = np.where(ok, event.astype(float), np.nan)
        worst = np.where(ok, event.astype(float), 1.0)
        est, h = replicate_mean_ci(_per_replicate("p", good, rep, replicates))
        est_w, h_w = replicate_mean_ci(_per_replicate("p", worst, rep, replicates))
        return _verdict(target, n, est, max(est - h, 0.0), min(max(est + h, est_w + h_w), 1.0))
    p = stats.probability(event, ok, LEVEL)
    lo = p["ci95"][0]
    hi = max(p["ci95"][1], p["failed_counted_as_event"]["ci95"][1])
    return _verdict(target, n, p["p"], lo, hi)


def _moment_verdict(target: Target, table: dict, x: np.ndarray, n: int, replicates) -> Evaluation:
    """A mean or std target on the values x (n,), NaN where a sample failed."""
    if replicates:
        rep = np.asarray(table["index"]) % replicates
        est, h = replicate_mean_ci(_per_replicate(target.kind, x, rep, replicates))
    else:
        est, h = _iid(target.kind, x)
    return _verdict(target, n, est, est - h, est + h)


def _verdict(target: Target, n: int, est, lo: float, hi: float) -> Evaluation:
    if est is None or not math.isfinite(est) or est == 0 or not math.isfinite(hi - lo):
        return Evaluation(target.text, n, est if est is None else float(est), None, None, False)
    rel = (hi - lo) / 2 / abs(est)
    return Evaluation(target.text, n, float(est), (float(lo), float(hi)), float(rel),
                      bool(rel <= target.rel_halfwidth))  # fmt: skip


def decide(evaluations: list[Evaluation]) -> bool:
    """Whether every target is met."""
    return all(e.met for e in evaluations)
