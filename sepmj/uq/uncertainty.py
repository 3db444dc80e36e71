"""Dispersions as one flat vector: laws, index-keyed sampling, FOSM points.

The scenario's `[[dispersions]]` map to a flat parameter vector x (P,) shared
by both methods:

* Monte Carlo draws sample i from a generator keyed by (seed, i) alone, so a
  sample's inputs do not depend on chunking, thread count or machine count;
  correlations act through a Gaussian copula (exactly a multivariate normal for
  normal marginals);
* FOSM evaluates the 2P + 1 central-difference points x0, x0 +- h sigma_i e_i.

Pure numpy/scipy; no simulation here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as st

from sepmj.core.schema import Dispersion, Scenario, get_path

# FOSM step: +-1 sigma. Central differences are exact for quadratics at any
# step, and a step of one sigma measures the curvature over the bulk of the
# distribution rather than a local derivative, which keeps the ~1e-6 relative
# integration noise of a run out of the second differences (see README).
FOSM_STEP_SIGMA = 1.0


@dataclass(frozen=True)
class Param:
    """One dispersed parameter, resolved.

    Attributes:
        path: dotted scenario path.
        label: display name.
        law: "normal", "truncnormal" or "uniform".
        nominal: mean (normal laws) or centre (uniform), in the path's units.
        sigma: standard deviation, same units.
        lo, hi: support bounds (+-inf for the normal law).
        scale: the normal law's scale before truncation (= sigma for "normal").
    """

    path: str
    label: str
    law: str
    nominal: float
    sigma: float
    lo: float
    hi: float
    scale: float

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Quantile function: uniform(0, 1) draws to parameter values."""
        if self.law == "normal":
            return self.nominal + self.scale * st.norm.ppf(u)
        if self.law == "uniform":
            return self.lo + (self.hi - self.lo) * u
        a = (self.lo - self.nominal) / self.scale
        b = (self.hi - self.nominal) / self.scale
        return st.truncnorm.ppf(u, a, b, loc=self.nominal, scale=self.scale)


def resolve(sc: Scenario) -> list[Param]:
    """The scenario's dispersions as resolved parameters, in file order."""
    out = []
    for d in sc.dispersions:
        out.append(_resolve_one(sc, d))
    return out


def _resolve_one(sc: Scenario, d: Dispersion) -> Param:
    nominal = float(get_path(sc, d.path)) if d.nominal is None else float(d.nominal)
    label = d.label or d.path
    if d.law == "uniform":
        hw = d.half_width if d.half_width is not None else abs(nominal) * d.half_width_pct / 100
        return Param(
            d.path, label, "uniform", nominal, hw / np.sqrt(3.0), nominal - hw, nominal + hw, hw
        )
    three = d.three_sigma if d.three_sigma is not None else abs(nominal) * d.three_sigma_pct / 100
    scale = three / 3.0
    if d.law == "normal":
        return Param(d.path, label, "normal", nominal, scale, -np.inf, np.inf, scale)
    k = d.truncate_sigma
    sigma = float(st.truncnorm.std(-k, k, loc=nominal, scale=scale))
    return Param(
        d.path,
        label,
        "truncnormal",
        nominal,
        sigma,
        nominal - k * scale,
        nominal + k * scale,
        scale,
    )


def correlation_matrix(sc: Scenario) -> np.ndarray:
    """(P, P) correlation of the copula's normal scores; identity if none given."""
    paths = [d.path for d in sc.dispersions]
    r = np.eye(len(paths))
    for c in sc.correlations:
        i, j = paths.index(c.a), paths.index(c.b)
        r[i, j] = r[j, i] = c.rho
    return r


def sample(params: list[Param], corr: np.ndarray, seed: int, index: np.ndarray) -> np.ndarray:
    """Monte Carlo inputs of the samples `index`, (len(index), P).

    Sample i uses its own generator, Philox keyed by (seed, i): the same
    inputs whatever the batch, chunk or machine it is computed in.
    """
    index = np.asarray(index, dtype=np.int64)
    p = len(params)
    chol = np.linalg.cholesky(corr) if p else np.zeros((0, 0))
    u = np.empty((len(index), p))
    for r, i in enumerate(index):
        g = np.random.Generator(np.random.Philox(key=[int(seed), int(i)]))
        u[r] = g.random(p)
    # uniform draws -> normal scores -> correlated scores -> uniform -> marginals
    eps = np.finfo(float).tiny
    z = st.norm.ppf(np.clip(u, eps, 1 - 1e-16)) @ chol.T
    uc = st.norm.cdf(z)
    return np.stack([params[k].ppf(uc[:, k]) for k in range(p)], axis=1) if p else u


def fosm_points(params: list[Param], h: float = FOSM_STEP_SIGMA) -> np.ndarray:
    """The 2P + 1 central-difference points, (2P + 1, P): x0, then +h, -h per parameter."""
    x0 = np.array([q.nominal for q in params])
    pts = [x0]
    for i, q in enumerate(params):
        for sgn in (+1.0, -1.0):
            x = x0.copy()
            x[i] += sgn * h * q.sigma
            pts.append(x)
    return np.stack(pts)


@dataclass(frozen=True)
class FosmMoments:
    """FOSM statistics of outputs of shape S (any), Eq. 7.1.

    Attributes:
        value0: Phi(x0), (S...).
        mean: second-order mean Phi(x0) + 1/2 sum var_i d2Phi/dx_i^2.
        std: first-order standard deviation sqrt(g^T C g).
        grad: (P, S...) dPhi/dx_i. curv: (P, S...) d2Phi/dx_i^2.
        importance: (P, S...) (dPhi/dx_i)^2 sigma_i^2 / sum_j (...), sums to 1.
    """

    value0: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    grad: np.ndarray
    curv: np.ndarray
    importance: np.ndarray


def fosm_moments(
    f: np.ndarray, sigma: np.ndarray, corr: np.ndarray | None = None, h: float = FOSM_STEP_SIGMA
) -> FosmMoments:
    """Eq. 7.1 from the outputs at `fosm_points`.

    Args:
        f: (2P + 1, S...) outputs at the points, in fosm_points order.
        sigma: (P,) standard deviations.
        corr: (P, P) correlation (identity if None); the second-order mean keeps
            only the diagonal terms, as Eq. 7.1 does.
        h: the step, in sigmas.
    """
    f = np.asarray(f, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    p = len(sigma)
    f0, fp, fm = f[0], f[1::2], f[2::2]
    shape = (p,) + (1,) * (f.ndim - 1)
    hs = (h * sigma).reshape(shape)
    grad = (fp - fm) / (2 * hs)
    curv = (fp - 2 * f0 + fm) / hs**2
    s = sigma.reshape(shape)
    gs = grad * s
    if corr is None:
        var = np.sum(gs**2, axis=0)
    else:
        var = np.einsum("i...,ij,j...->...", gs, corr, gs)
    mean = f0 + 0.5 * np.sum(s**2 * curv, axis=0)
    diag = np.sum(gs**2, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        importance = np.where(diag > 0, gs**2 / diag, 0.0)
    return FosmMoments(f0, mean, np.sqrt(np.maximum(var, 0.0)), grad, curv, importance)
