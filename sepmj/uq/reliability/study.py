"""A reliability study of a scenario's event on the batch engine: reliability.json content.

FORM finds the design point (one batch of 2P + 1 worlds per iteration), SORM
adds one Hessian batch of 1 + 2P^2 worlds there, importance sampling runs
`runs` worlds shifted to it. Subset simulation and NAIS need no design point:
they run through the OpenTURNS bridge (`sepmj.uq.reliability.rare`), level by
level. Every world the study ran is counted in `runs`; failed worlds are
counted both ways by IS, subset and NAIS, and reported by all.
"""

from __future__ import annotations

import time

import numpy as np
from scipy import stats as st

from sepmj.core.errors import SepmjError
from sepmj.core.scenario import Scenario
from sepmj.uq import events, uncertainty
from sepmj.uq.reliability import rare
from sepmj.uq.reliability.form import form
from sepmj.uq.reliability.importance import importance_sampling
from sepmj.uq.reliability.sorm import sorm

METHODS = ("form", "sorm", "is", *rare.METHODS)


def _by_path(params, v) -> dict:
    return {q.path: float(x) for q, x in zip(params, v, strict=True)}


def _f(x) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None


def run_reliability(
    sc: Scenario,
    event: str,
    *,
    method: str,
    runs: int,
    seed: int,
    nthread: int = 0,
    rare_options: rare.RareOptions | None = None,
    client=None,
) -> dict:
    """FORM, SORM, FORM + importance sampling, subset simulation or NAIS of P(event);
    the reliability.json content.

    Args:
        sc: the scenario; its [[dispersions]] are the random inputs.
        event: EVENT string (`sepmj.uq.events`).
        method: "form", "sorm", "is", "subset" or "nais".
        runs: importance-sampling worlds (method "is"; ignored otherwise).
        seed: importance-sampling seed (sample i: Philox(key=(seed, i))); the
            OpenTURNS seed of subset and NAIS.
        nthread: batch threads (0: all CPUs).
        rare_options: level probability and runs per level of subset and NAIS.
        client: a `distributed.Client` for subset and NAIS batches (None: in process).

    Raises:
        SepmjError: bad event, method or options, no dispersions, or FORM found no
            design point.
    """
    if method not in METHODS:
        raise SepmjError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    params = uncertainty.resolve(sc)
    if not params:
        raise SepmjError("the scenario has no [[dispersions]]: nothing is random")
    if method in rare.METHODS:
        opts = rare_options or rare.RareOptions()
        rare.check_options(method, opts)
        events.parse_event(event, sc, params)
        return _run_rare(sc, event, method, opts, seed, nthread, client)
    if method == "is" and runs < 2:
        raise SepmjError(f"--runs must be at least 2 for importance sampling, got {runs}")
    ev = events.parse_event(event, sc, params)
    g = events.EngineLimitState(ev, sc, params, nthread=nthread)
    t0 = time.perf_counter()
    fr = form(g, len(params))
    if not fr.converged:
        raise SepmjError(f"FORM found no design point for {event!r}: {fr.message}")
    stages = {"form": fr.runs}
    out = {
        "event": ev.text,
        "method": method,
        "scenario": sc.name,
        "p": fr.p,
        "ci95": None,
        "cov": None,
        "beta": fr.beta,
        "design_point": _by_path(params, g.to_physical(fr.u)),
        "design_point_u": _by_path(params, fr.u),
        "alpha": _by_path(params, fr.alpha),
        "importance": _by_path(params, fr.importance),
        "form": {
            "p": fr.p,
            "beta": fr.beta,
            "iterations": fr.iterations,
            "message": fr.message,
            "design_points_beta": [d.beta for d in fr.design_points],
        },
        "warnings": list(fr.warnings),
    }
    if fr.stalled:
        out["warnings"].append(f"FORM: {fr.message}")
    if method == "sorm":
        s = sorm(g, fr)
        stages["sorm"] = s.runs
        out["p"] = _f(s.p_breitung)
        out["sorm"] = {
            "p_breitung": _f(s.p_breitung),
            "p_hohenbichler": _f(s.p_hohenbichler),
            "p_tvedt": _f(s.p_tvedt),
            "beta_breitung": _f(s.beta_breitung),
            "curvatures": [float(k) for k in s.curvatures],
            "message": s.message,
        }
        if s.message != "curvature corrections computed":
            out["warnings"].append(f"SORM: {s.message}")
    if method == "is":
        r = importance_sampling(g, fr.u, runs=runs, seed=seed)
        stages["is"] = r.runs
        out["p"] = r.p
        out["ci95"] = [r.ci95[0], r.ci95[1]]
        out["cov"] = _f(r.cov)
        out["seed"] = int(seed)
        out["is"] = {
            "runs": r.runs,
            "failures": r.failures,
            "failed": r.failed,
            "message": r.message,
            "failed_counted_as_failure": {
                "p": r.p_failed_as_failure,
                "ci95": [r.ci95_failed_as_failure[0], r.ci95_failed_as_failure[1]],
                "cov": _f(r.cov_failed_as_failure),
            },
        }
        if r.failures == 0:
            out["warnings"].append(f"IS: {r.message}")
    out["runs"] = int(g.runs)
    out["runs_by_stage"] = stages
    out["failed"] = int(g.failed)
    out["wall_s"] = round(time.perf_counter() - t0, 3)
    out["parameters"] = [q.path for q in params]
    return out


def _run_rare(sc, event, method, opts, seed, nthread, client) -> dict:
    """Subset simulation or NAIS through the OpenTURNS bridge."""
    from sepmj.uq import otbridge

    model = otbridge.EngineModel(sc, event, client=client, nthread=nthread)
    t0 = time.perf_counter()
    r = rare.estimate(method, model, otbridge.joint_distribution(sc), opts, seed=seed)
    beta = float(-st.norm.ppf(r.p)) if 0.0 < r.p < 1.0 else None
    detail = {
        "levels": r.levels,
        "runs_per_level": r.runs_per_level,
        "level_probability": float(opts.level_probability),
        "thresholds": list(r.thresholds),
        "failed_counted_as": "failure",
        "failed_counted_as_safe": {
            "p": _f(r.p_failed_as_safe),
            "ci95": [_f(r.ci95_failed_as_safe[0]), _f(r.ci95_failed_as_safe[1])],
        },
        "message": r.message,
        "engine": "openturns " + ot_version(),
    }
    if method == "subset":
        detail["conditional_p"] = list(r.conditional_p)
        detail["gamma"] = list(r.gamma)
        detail["cov_correlated_levels"] = _f(r.cov_correlated_levels)
        detail["proposal_range"] = float(opts.proposal_range)
    out = {
        "event": model.event.text,
        "method": method,
        "scenario": sc.name,
        "p": r.p,
        "ci95": [r.ci95[0], r.ci95[1]],
        "cov": _f(r.cov),
        "beta": beta,
        "beta_is_generalized": True,
        "design_point": None,
        "seed": int(seed),
        method: detail,
        "warnings": [f"{method}: {r.message}"] if r.p == 0.0 else [],
        "runs": int(model.runs),
        "runs_by_stage": {method: int(model.runs)},
        "failed": int(model.failed),
        "wall_s": round(time.perf_counter() - t0, 3),
        "parameters": [q.path for q in model.params],
    }
    return out


def ot_version() -> str:
    import openturns as ot

    return ot.__version__
