"""FORM: the design point by the improved HL-RF search, in standard normal space.

The limit state is a vectorized g(U (n, P)) -> (n,) in independent standard
normal space, g < 0 is failure, NaN a failed (diverged) evaluation. Each
iteration is one batch of 2P + 1 worlds: the point and its central-difference
stencil give G and its gradient together. The step is the HL-RF direction with
a merit-function line search (Zhang & Der Kiureghian 1995, as in FERUM): a
rejected step is halved and re-evaluated, a batch again.

Convergence, as FERUM: |G(u)| / |G(u0)| <= tol_g and |u - (alpha.u) alpha| <=
tol_u, alpha = -grad G / |grad G| (u parallel to the gradient). Then
beta = alpha.u (negative when the start point fails) and P = Phi(-beta).

A search that stalls (the line search finds no decrease, or the steps run out)
is judged on the scale of G in u: if the linearised distance to g = 0,
|G| / |grad G|, is under `SURFACE_U` and u is within `STALL_OFF_LINE_U` of the
gradient's line, u is on the limit surface at the design point to within the
limit state's own noise (an engine's integration noise stops the merit
function's decrease there). That counts as convergence, and the message says
so ("converged: stalled on the limit surface, ..."). A stall farther from the
surface is a non-convergence.

What FORM cannot answer is said, never returned as a number: a search that does
not converge, a flat limit state (zero gradient, or a linearised distance to
g = 0 beyond `BETA_MAX`), failed evaluations; and after convergence, probes on
the sphere of radius beta + `PROBE_MARGIN_U` look for another failure region,
whose design point is searched for and reported.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import stats as st

LimitState = Callable[[np.ndarray], np.ndarray]

# Central-difference step in standard normal units: truncation error O(h^2 g''')
# stays small for limit states smooth over a tenth of a sigma, and the engine's
# ~1e-6 relative integration noise divided by h stays far below the gradient.
FORM_STEP_U = 0.1
# FERUM's defaults (e1, e2): relative limit-state value and distance of u from
# the gradient's line at convergence.
TOL_G = 1e-3
TOL_U = 1e-3
MAX_ITER = 50
# A stalled search is on the limit surface when its linearised distance to g = 0,
# |G| / |grad G|, is under a thousandth of a sigma (beta's error from it is that),
# and at the design point when u lies within 0.05 sigma of the gradient's line:
# on a surface of curvature kappa that moves beta by about kappa 0.05^2 / 2, 1e-3
# for kappa up to 1.
SURFACE_U = 1e-3
STALL_OFF_LINE_U = 0.05
# Line search: halve at most this often (a step of 2^-10 means no progress),
# Armijo's sufficient-decrease fraction of the merit function's slope.
MAX_HALVINGS = 10
ARMIJO = 1e-4
# FERUM's penalty of the merit 0.5|u|^2 + c|G|: c = 2 |u| / |grad G| + 10 keeps
# the HL-RF direction a descent direction (c > |u| / |grad G| is required).
MERIT_C_FACTOR = 2.0
MERIT_C_OFFSET = 10.0
# Beyond beta = 38, Phi(-beta) < 1e-300 is no longer a double: a limit state whose
# linearised distance to g = 0 exceeds it is flat for every purpose.
BETA_MAX = 38.0
# Another failure region farther than beta + 1 adds less than Phi(-beta-1)/Phi(-beta)
# (under 3% for beta >= 3) to P: probes on that sphere look for nearer ones.
PROBE_MARGIN_U = 1.0
# Two design points are one when their directions agree to this cosine
# (8 degrees); a probe that close to a known design point is not searched from.
SAME_POINT_COS = 0.99
SAME_REGION_COS = 0.9


@dataclass(frozen=True)
class DesignPoint:
    """A converged design point.

    Attributes:
        beta: alpha . u*, the signed distance to the origin (standard normal units).
        u: (P,) the design point in standard normal space.
        alpha: (P,) -grad G / |grad G| at u*; importance factors are alpha**2.
    """

    beta: float
    u: np.ndarray
    alpha: np.ndarray


@dataclass(frozen=True)
class FormResult:
    """FORM's answer, or why there is none.

    Attributes:
        status: "converged", "not_converged", "flat" or "failed_evaluation".
        message: one sentence on the outcome (the reason when not converged).
        beta: reliability index; NaN unless converged.
        p: Phi(-beta); NaN unless converged.
        u: (P,) design point (the last iterate when not converged).
        alpha: (P,) unit vector -grad G / |grad G| at u.
        importance: (P,) alpha**2, sums to 1.
        g_value: G(u). grad: (P,) grad G(u).
        iterations: accepted HL-RF steps of the search that gave u.
        runs: limit-state evaluations (worlds), every search and probe included.
        failed: evaluations that returned NaN (an infinite margin is a value, not a failure).
        design_points: every distinct converged design point, nearest first.
        warnings: what the probability does not account for (several design points).
        stalled: converged by a stall on the limit surface (see the module), not by
            the tolerances tol_g and tol_u; the message gives the figures.
    """

    status: str
    message: str
    beta: float
    p: float
    u: np.ndarray
    alpha: np.ndarray
    importance: np.ndarray
    g_value: float
    grad: np.ndarray
    iterations: int
    runs: int
    failed: int
    design_points: tuple[DesignPoint, ...]
    warnings: tuple[str, ...]
    stalled: bool = False

    @property
    def converged(self) -> bool:
        return self.status == "converged"


def stencil(u: np.ndarray, h: float) -> np.ndarray:
    """(2P + 1, P): u, then u + h e_i, u - h e_i for each i (the FOSM order)."""
    p = len(u)
    pts = np.repeat(u[None, :], 2 * p + 1, axis=0)
    for i in range(p):
        pts[1 + 2 * i, i] += h
        pts[2 + 2 * i, i] -= h
    return pts


class _Counter:
    """Calls g on a batch, checks its shape and counts worlds and failures."""

    def __init__(self, g: LimitState) -> None:
        self.g, self.runs, self.failed = g, 0, 0

    def __call__(self, pts: np.ndarray) -> np.ndarray:
        v = np.asarray(self.g(pts), dtype=float)
        if v.shape != (len(pts),):
            raise ValueError(f"the limit state returned shape {v.shape} for {len(pts)} points")
        self.runs += len(pts)
        self.failed += int(np.count_nonzero(np.isnan(v)))
        return v

    def value_grad(self, u: np.ndarray, h: float) -> tuple[float, np.ndarray]:
        v = self(stencil(u, h))
        with np.errstate(invalid="ignore"):  # inf - inf: no gradient, rejected by the caller
            return float(v[0]), (v[1::2] - v[2::2]) / (2 * h)


@dataclass(frozen=True)
class _Search:
    status: str
    message: str
    u: np.ndarray
    g_value: float
    grad: np.ndarray
    iterations: int
    stalled: bool = False


def _flat(G: float, grad: np.ndarray) -> bool:
    gn = float(np.linalg.norm(grad))
    return gn == 0.0 or abs(G) > BETA_MAX * gn


def _search(
    ev: _Counter, u0: np.ndarray, h: float, tol_g: float, tol_u: float, max_iter: int
) -> _Search:
    u = np.array(u0, dtype=float)
    G, grad = ev.value_grad(u, h)
    if not (np.isfinite(G) and np.all(np.isfinite(grad))):
        return _Search(
            "failed_evaluation",
            f"the limit state failed (NaN) at or beside the start point u = {_fmt(u)}",
            u, G, grad, 0,
        )  # fmt: skip
    g0 = abs(G) if G != 0 else float(np.linalg.norm(grad)) or 1.0
    for k in range(max_iter + 1):
        gn = float(np.linalg.norm(grad))
        if _flat(G, grad):
            return _Search(
                "flat",
                f"the limit state is flat at u = {_fmt(u)} (G = {G:.3g}, |grad G| = {gn:.3g}): "
                "it does not depend on the inputs there, u is a point of symmetry "
                f"(try another start), or failure lies beyond beta = {BETA_MAX:g}",
                u, G, grad, k,
            )  # fmt: skip
        if abs(G) / g0 <= tol_g and _off_line(u, grad) <= tol_u:
            return _Search("converged", f"converged in {k} steps", u, G, grad, k)
        if k == max_iter:
            break
        d = ((grad @ u - G) / gn**2) * grad - u
        c = MERIT_C_FACTOR * float(np.linalg.norm(u)) / gn + MERIT_C_OFFSET
        m0 = 0.5 * u @ u + c * abs(G)
        slope = u @ d - c * abs(G)  # directional derivative of the merit along d (< 0)
        lam = 1.0
        for _ in range(MAX_HALVINGS + 1):
            un = u + lam * d
            Gn, gradn = ev.value_grad(un, h)
            ok = np.isfinite(Gn) and np.all(np.isfinite(gradn))
            if ok and 0.5 * un @ un + c * abs(Gn) <= m0 + ARMIJO * lam * slope:
                break
            lam *= 0.5
        else:
            return _stalled(
                f"the line search found no decrease from u = {_fmt(u)} after "
                f"{MAX_HALVINGS} halvings (G = {G:.3g}): the limit state is noisy, "
                "discontinuous or fails (NaN) near there",
                u, G, grad, g0, k,
            )  # fmt: skip
        u, G, grad = un, Gn, gradn
    return _stalled(
        f"no convergence in {max_iter} steps: |G|/|G0| = {abs(G) / g0:.3g} (tolerance "
        f"{tol_g:g}), distance of u from the gradient's line {_off_line(u, grad):.3g} "
        f"(tolerance {tol_u:g}) at u = {_fmt(u)}; the failure region may be absent or "
        "the limit state too nonlinear",
        u, G, grad, g0, max_iter,
    )  # fmt: skip


def _stalled(why: str, u: np.ndarray, G: float, grad: np.ndarray, g0: float, k: int) -> _Search:
    """A search that can go no further: converged if u is on the surface (see the module)."""
    dist_u = abs(G) / float(np.linalg.norm(grad))
    off = _off_line(u, grad)
    if dist_u <= SURFACE_U and off <= STALL_OFF_LINE_U:
        return _Search(
            "converged",
            f"converged: stalled on the limit surface after {k} steps, |G|/scale = "
            f"{dist_u:.3g} (scale |grad G| x 1 sigma = {np.linalg.norm(grad):.3g}; "
            f"tolerance {SURFACE_U:g}), |G|/|G0| = {abs(G) / g0:.3g}, distance of u "
            f"from the gradient's line {off:.3g} (tolerance {STALL_OFF_LINE_U:g})",
            u, G, grad, k, stalled=True,
        )  # fmt: skip
    return _Search(
        "not_converged",
        f"{why}; u is not on the limit surface: |G|/|grad G| = {dist_u:.3g} sigma "
        f"(tolerance {SURFACE_U:g}), distance of u from the gradient's line {off:.3g} "
        f"(tolerance {STALL_OFF_LINE_U:g})",
        u, G, grad, k,
    )  # fmt: skip


def _off_line(u: np.ndarray, grad: np.ndarray) -> float:
    a = grad / np.linalg.norm(grad)
    return float(np.linalg.norm(u - (a @ u) * a))


def _fmt(u: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.3g}" for v in u) + "]"


def _design_point(s: _Search) -> DesignPoint:
    alpha = -s.grad / np.linalg.norm(s.grad)
    return DesignPoint(float(alpha @ s.u), s.u, alpha)


def form(
    g: LimitState,
    dim: int,
    *,
    start: np.ndarray | None = None,
    step_u: float = FORM_STEP_U,
    tol_g: float = TOL_G,
    tol_u: float = TOL_U,
    max_iter: int = MAX_ITER,
    probe: bool = True,
) -> FormResult:
    """First-order reliability: P(g(U) < 0) ~ Phi(-beta), U ~ N(0, I_P).

    Args:
        g: vectorized limit state, (n, P) -> (n,); NaN marks a failed evaluation.
        dim: P.
        start: (P,) first point of the search (default the origin).
        step_u: central-difference step, standard normal units.
        tol_g, tol_u: convergence tolerances (see the module docstring).
        max_iter: most HL-RF steps per search.
        probe: after convergence, probe the sphere of radius beta + PROBE_MARGIN_U
            (one batch of 2P + 1 points: +-r e_i and -r alpha) and search again
            from every failing probe not in the known region.
    """
    ev = _Counter(g)
    u0 = np.zeros(dim) if start is None else np.asarray(start, dtype=float)
    if u0.shape != (dim,):
        raise ValueError(f"start must have shape ({dim},), got {u0.shape}")
    s = _search(ev, u0, step_u, tol_g, tol_u, max_iter)
    if s.status != "converged":
        return _result(s, ev, (), ())
    found = [_design_point(s)]
    best = s
    if probe:
        r = abs(found[0].beta) + PROBE_MARGIN_U
        dirs = np.concatenate([np.eye(dim), -np.eye(dim), -found[0].alpha[None, :]])
        gp = ev(r * dirs)
        for k in np.nonzero(gp < 0)[0]:
            if any(dirs[k] @ _unit(d.u) > SAME_REGION_COS for d in found):
                continue
            sk = _search(ev, r * dirs[k], step_u, tol_g, tol_u, max_iter)
            if sk.status != "converged":
                continue
            dk = _design_point(sk)
            if all(_unit(dk.u) @ _unit(d.u) < SAME_POINT_COS for d in found):
                found.append(dk)
                if dk.beta < _design_point(best).beta:
                    best = sk
    found.sort(key=lambda d: d.beta)
    warnings = ()
    if len(found) > 1:
        betas = ", ".join(f"{d.beta:.3f} at u = {_fmt(d.u)}" for d in found)
        warnings = (
            f"{len(found)} design points (beta = {betas}): Phi(-beta) counts only the nearest "
            "failure region and underestimates P; use importance sampling",
        )
    return _result(best, ev, tuple(found), warnings)


def _unit(u: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(u))
    return u / n if n > 0 else u


def _result(s: _Search, ev: _Counter, found: tuple, warnings: tuple) -> FormResult:
    gn = float(np.linalg.norm(s.grad)) if np.all(np.isfinite(s.grad)) else 0.0
    alpha = -s.grad / gn if gn > 0 else np.full(len(s.u), np.nan)
    if s.status == "converged":
        beta = float(alpha @ s.u)
        p = float(st.norm.cdf(-beta))
    else:
        beta = p = float("nan")
    return FormResult(
        status=s.status,
        message=s.message,
        beta=beta,
        p=p,
        u=s.u,
        alpha=alpha,
        importance=alpha**2,
        g_value=s.g_value,
        grad=s.grad,
        iterations=s.iterations,
        runs=ev.runs,
        failed=ev.failed,
        design_points=found,
        warnings=warnings,
        stalled=s.stalled,
    )
