"""Dispersions as one flat vector: laws, index-keyed sampling, FOSM points.

The scenario's `[[dispersions]]` map to a flat parameter vector x (P,) shared
by both methods:

* Monte Carlo draws sample i from a generator keyed by (seed, i) alone, so a
  sample's inputs do not depend on chunking, thread count or machine count;
  correlations act through a Gaussian copula (exactly a multivariate normal for
  normal marginals);
* FOSM evaluates the 2P + 1 central-difference points x0, x0 +- h sigma_i e_i.

`normal_to_physical` (with `uniform_to_physical` and the inverse
`physical_to_normal`) is the one map from independent standard normals to x
that Monte Carlo, the QMC designs (`sepmj.uq.samplers`), FORM, SORM,
importance sampling and Sobol' indices share.

Pure numpy/scipy; no simulation here. The normal law goes through
`scipy.special` (what `scipy.stats.norm` itself calls, the same bits), and
`scipy.stats` is imported only where a truncated law needs it: a Monte Carlo
worker of normal and uniform laws starts without it (over a second less).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import special

from sepmj.core import vpaths
from sepmj.core.schema import Dispersion, Scenario, get_path
from sepmj.core.vschema import VehicleScenario

# FOSM step: +-1 sigma. Central differences are exact for quadratics at any
# step, and a step of one sigma measures the curvature over the bulk of the
# distribution rather than a local derivative, which keeps the ~1e-6 relative
# integration noise of a run out of the second differences (see docs/explanation/uncertainty.md).
FOSM_STEP_SIGMA = 1.0


def norm_ppf(u: np.ndarray) -> np.ndarray:
    """Standard normal quantile, bit for bit `scipy.stats.norm.ppf`."""
    return special.ndtri(u)


def norm_isf(q: np.ndarray) -> np.ndarray:
    """Standard normal upper-tail quantile, bit for bit `scipy.stats.norm.isf`."""
    return -special.ndtri(q)


def norm_cdf(z: np.ndarray) -> np.ndarray:
    """Standard normal CDF, bit for bit `scipy.stats.norm.cdf`."""
    return special.ndtr(z)


def norm_sf(z: np.ndarray) -> np.ndarray:
    """Standard normal survival function, bit for bit `scipy.stats.norm.sf`."""
    return special.ndtr(-np.asarray(z, dtype=float))


def _truncnorm():
    from scipy.stats import truncnorm

    return truncnorm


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
            return self.nominal + self.scale * norm_ppf(u)
        if self.law == "uniform":
            return self.lo + (self.hi - self.lo) * u
        a = (self.lo - self.nominal) / self.scale
        b = (self.hi - self.nominal) / self.scale
        return _truncnorm().ppf(u, a, b, loc=self.nominal, scale=self.scale)

    def isf(self, q: np.ndarray) -> np.ndarray:
        """Upper-tail quantile: the value exceeded with probability q (exact near q = 0)."""
        if self.law == "normal":
            return self.nominal + self.scale * norm_isf(q)
        if self.law == "uniform":
            return self.hi - (self.hi - self.lo) * q
        a, b = self._ab()
        return _truncnorm().isf(q, a, b, loc=self.nominal, scale=self.scale)

    def cdf(self, x: np.ndarray) -> np.ndarray:
        """P(X <= x), the inverse of `ppf`."""
        if self.law == "normal":
            return norm_cdf((x - self.nominal) / self.scale)
        if self.law == "uniform":
            return np.clip((x - self.lo) / (self.hi - self.lo), 0.0, 1.0)
        a, b = self._ab()
        return _truncnorm().cdf(x, a, b, loc=self.nominal, scale=self.scale)

    def sf(self, x: np.ndarray) -> np.ndarray:
        """P(X > x), exact in the upper tail where 1 - cdf would round to 0."""
        if self.law == "normal":
            return norm_sf((x - self.nominal) / self.scale)
        if self.law == "uniform":
            return np.clip((self.hi - x) / (self.hi - self.lo), 0.0, 1.0)
        a, b = self._ab()
        return _truncnorm().sf(x, a, b, loc=self.nominal, scale=self.scale)

    def _ab(self) -> tuple[float, float]:
        return (self.lo - self.nominal) / self.scale, (self.hi - self.nominal) / self.scale


def resolve(sc: Scenario) -> list[Param]:
    """The scenario's dispersions as resolved parameters, in file order."""
    out = []
    for d in sc.dispersions:
        out.append(_resolve_one(sc, d))
    return out


def scenario_value(sc: Scenario | VehicleScenario, path: str):
    """The value at a dotted path of either format: by name (`sepmj.core.vpaths`)
    in a vehicle scenario, as today in the paper format."""
    return vpaths.get_path(sc, path) if isinstance(sc, VehicleScenario) else get_path(sc, path)


def _resolve_one(sc: Scenario, d: Dispersion) -> Param:
    nominal = float(scenario_value(sc, d.path)) if d.nominal is None else float(d.nominal)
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
    sigma = float(_truncnorm().std(-k, k, loc=nominal, scale=scale))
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


# Uniform draws are kept off 0 and 1, where the normal quantile is infinite.
U_FLOOR = np.finfo(float).tiny
U_CEIL = 1 - 1e-16


def _cholesky(corr: np.ndarray) -> np.ndarray:
    p = len(corr)
    return np.linalg.cholesky(corr) if p else np.zeros((0, 0))


def normal_to_physical(params: list[Param], corr: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Independent standard normals z (n, P) to physical inputs x (n, P).

    The one transform of every method: z is correlated by the Cholesky factor
    of `corr` (the Gaussian copula), mapped to uniforms by the normal CDF and
    to each marginal by its quantile function. Where the CDF rounds to 1 (z
    beyond ~8.3) the upper-tail quantile of the survival function is used, so
    a far-tail point stays finite.
    """
    z = np.asarray(z, dtype=float)
    p = len(params)
    if not p:
        return z
    zc = z @ _cholesky(corr).T
    uc = norm_cdf(zc)
    cols = []
    for k in range(p):
        x = params[k].ppf(uc[:, k])
        top = uc[:, k] >= 1.0
        if top.any():
            x = np.where(top, params[k].isf(norm_sf(zc[:, k])), x)
        cols.append(x)
    return np.stack(cols, axis=1)


def uniform_to_physical(params: list[Param], corr: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Independent uniforms u (n, P) in (0, 1) to physical inputs x (n, P)."""
    u = np.asarray(u, dtype=float)
    if not len(params):
        return u
    return normal_to_physical(params, corr, norm_ppf(np.clip(u, U_FLOOR, U_CEIL)))


def physical_to_normal(params: list[Param], corr: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The inverse of `normal_to_physical`: physical x (n, P) to independent normals (n, P).

    Uses the survival function above the median, so upper-tail points keep
    their precision.
    """
    x = np.asarray(x, dtype=float)
    p = len(params)
    if not p:
        return x
    zc = np.empty_like(x)
    for k in range(p):
        c = params[k].cdf(x[:, k])
        zc[:, k] = np.where(c < 0.5, norm_ppf(c), norm_isf(params[k].sf(x[:, k])))
    from scipy.linalg import solve_triangular

    return solve_triangular(_cholesky(corr), zc.T, lower=True).T


def philox_uniforms(seed: int, index: np.ndarray, dim: int) -> np.ndarray:
    """(len(index), dim) uniforms; row r from its own Philox keyed by (seed, index[r])."""
    index = np.asarray(index, dtype=np.int64)
    u = np.empty((len(index), dim))
    for r, i in enumerate(index):
        g = np.random.Generator(np.random.Philox(key=[int(seed), int(i)]))
        u[r] = g.random(dim)
    return u


def sample(params: list[Param], corr: np.ndarray, seed: int, index: np.ndarray) -> np.ndarray:
    """Monte Carlo inputs of the samples `index`, (len(index), P).

    Sample i uses its own generator, Philox keyed by (seed, i): the same
    inputs whatever the batch, chunk or machine it is computed in.
    """
    return uniform_to_physical(params, corr, philox_uniforms(seed, index, len(params)))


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
