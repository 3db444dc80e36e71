"""SORM: curvature corrections of FORM from a batched Hessian at the design point.

One batch of 1 + 2P^2 worlds around u* gives the gradient and the full Hessian
H by central differences. In the frame rotated so that its last axis is
alpha, the principal curvatures of g = 0 are the eigenvalues of
T^T H T / |grad G| (T: (P, P - 1) orthonormal basis of the tangent plane).
A curvature is positive when the surface bends away from the origin (the
failure domain is smaller than FORM's half space).

Three formulas, as in OpenTURNS (`SORMResult`):

* Breitung (1984): Phi(-beta) prod (1 + beta k_i)^-1/2, asymptotically exact
  as beta -> infinity at fixed beta k_i;
* Hohenbichler & Rackwitz (1988): beta replaced by psi = phi(beta)/Phi(-beta);
* Tvedt (1990): the three-term formula, exact to higher order for paraboloids.

Each needs 1 + beta k_i > 0 (Tvedt: also at beta + 1); where that fails the
value is NaN and the message says why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as st
from scipy.linalg import null_space

from sepmj.uq.reliability.form import FORM_STEP_U, FormResult, LimitState, _Counter

# Below this, a factor 1 + beta k_i makes Breitung's (1 + beta k_i)^-1/2 blow up: the
# surface nearly wraps around the origin and the asymptotic formula is not to be trusted.
NEAR_SINGULAR_FACTOR = 0.1


@dataclass(frozen=True)
class SormResult:
    """Second-order corrections at a FORM design point.

    Attributes:
        beta: FORM's beta at u*.
        p_form: Phi(-beta).
        p_breitung, p_hohenbichler, p_tvedt: the three SORM probabilities (NaN
            where the formula does not apply).
        beta_breitung: generalized index -Phi^-1(p_breitung).
        curvatures: (P - 1,) principal curvatures at u*, ascending.
        hessian: (P, P) Hessian of G at u*. grad: (P,) its gradient.
        runs: worlds of the Hessian batch. failed: of which NaN.
        message: one sentence on the outcome.
    """

    beta: float
    p_form: float
    p_breitung: float
    p_hohenbichler: float
    p_tvedt: float
    beta_breitung: float
    curvatures: np.ndarray
    hessian: np.ndarray
    grad: np.ndarray
    runs: int
    failed: int
    message: str

    @property
    def p(self) -> float:
        """Breitung's probability, the reference value."""
        return self.p_breitung


def hessian_points(u: np.ndarray, h: float) -> np.ndarray:
    """(1 + 2P^2, P): u; u +- h e_i; then u + (+-h e_i) + (+-h e_j) for i < j."""
    p = len(u)
    e = np.eye(p) * h
    pts = [u]
    for i in range(p):
        pts += [u + e[i], u - e[i]]
    for i in range(p):
        for j in range(i + 1, p):
            pts += [u + e[i] + e[j], u + e[i] - e[j], u - e[i] + e[j], u - e[i] - e[j]]
    return np.array(pts)


def hessian_from_values(v: np.ndarray, p: int, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Gradient (P,) and Hessian (P, P) from g at `hessian_points` (exact for quadratics)."""
    g0, gp, gm = v[0], v[1 : 2 * p + 1 : 2], v[2 : 2 * p + 1 : 2]
    grad = (gp - gm) / (2 * h)
    hess = np.diag((gp - 2 * g0 + gm) / h**2)
    k = 2 * p + 1
    for i in range(p):
        for j in range(i + 1, p):
            a, b, c, d = v[k : k + 4]
            hess[i, j] = hess[j, i] = (a - b - c + d) / (4 * h**2)
            k += 4
    return grad, hess


def curvatures(grad: np.ndarray, hess: np.ndarray) -> np.ndarray:
    """(P - 1,) principal curvatures of G = 0 at a point with this gradient and Hessian."""
    gn = float(np.linalg.norm(grad))
    t = null_space(grad[None, :])  # (P, P - 1) tangent plane, orthonormal
    return np.linalg.eigvalsh(t.T @ hess @ t / gn)


def sorm_probabilities(beta: float, kappa: np.ndarray) -> tuple[float, float, float]:
    """(Breitung, Hohenbichler, Tvedt) from beta > 0 and the curvatures (P - 1,)."""
    kappa = np.asarray(kappa, dtype=float)
    pf = float(st.norm.cdf(-beta))
    nan = float("nan")
    with np.errstate(invalid="ignore", divide="ignore"):
        b = 1 + beta * kappa
        breitung = pf * float(np.prod(b**-0.5)) if np.all(b > 0) else nan
        psi = float(np.exp(st.norm.logpdf(beta) - st.norm.logcdf(-beta)))
        hr = 1 + psi * kappa
        hohen = pf * float(np.prod(hr**-0.5)) if np.all(hr > 0) else nan
        b1 = 1 + (beta + 1) * kappa
        if np.all(b > 0) and np.all(b1 > 0):
            q = beta * pf - float(st.norm.pdf(beta))
            a1 = breitung
            a2 = q * (np.prod(b**-0.5) - np.prod(b1**-0.5))
            bi = (1 + (beta + 1j) * kappa).astype(complex)
            a3 = (beta + 1) * q * (np.prod(b**-0.5) - np.real(np.prod(bi**-0.5)))
            tvedt = float(a1 + a2 + a3)
        else:
            tvedt = nan
    return breitung, hohen, tvedt


def sorm(g: LimitState, fr: FormResult, *, step_u: float = FORM_STEP_U) -> SormResult:
    """SORM at FORM's design point: one batch of 1 + 2P^2 evaluations of g.

    Args:
        g: the limit state FORM used, (n, P) -> (n,).
        fr: a converged FormResult (anything else raises ValueError).
        step_u: finite-difference step, standard normal units.
    """
    if not fr.converged:
        raise ValueError(f"SORM needs a converged FORM design point: {fr.message}")
    ev = _Counter(g)
    p = len(fr.u)
    v = ev(hessian_points(fr.u, step_u))
    nan = float("nan")
    if not np.all(np.isfinite(v)):
        msg = f"{ev.failed} of the {ev.runs} Hessian points failed (NaN): no curvatures"
        return SormResult(
            fr.beta, fr.p, nan, nan, nan, nan, np.full(p - 1, nan), np.full((p, p), nan),
            np.full(p, nan), ev.runs, ev.failed, msg,
        )  # fmt: skip
    grad, hess = hessian_from_values(v, p, step_u)
    kappa = curvatures(grad, hess)
    if fr.beta <= 0:
        pb = ph = pt = nan
        msg = f"beta = {fr.beta:.3g} <= 0: the asymptotic SORM formulas do not apply"
    else:
        pb, ph, pt = sorm_probabilities(fr.beta, kappa)
        bad = [n for n, x in (("Breitung", pb), ("Hohenbichler", ph), ("Tvedt", pt)) if x != x]
        msg = "curvature corrections computed"
        if bad:
            msg = (
                f"{', '.join(bad)} undefined: a curvature {kappa.min():.3g} is too negative "
                "(the surface bends around the origin); use importance sampling"
            )
        if len(kappa) and 1 + fr.beta * kappa.min() < NEAR_SINGULAR_FACTOR:
            msg += (
                f"; near-singular: 1 + beta k = {1 + fr.beta * kappa.min():.3g}, "
                "Breitung's value is not to be trusted"
            )
    bb = float(-st.norm.ppf(pb)) if pb == pb else nan
    return SormResult(fr.beta, fr.p, pb, ph, pt, bb, kappa, hess, grad, ev.runs, ev.failed, msg)
