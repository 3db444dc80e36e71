"""FORM, SORM and importance sampling on limit states with known probabilities."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, optimize
from scipy import stats as st

from sepmj.uq import uncertainty
from sepmj.uq.reliability import form, importance_sampling, sorm, sorm_probabilities
from sepmj.uq.uncertainty import Param

LINEAR_TOL = 1e-10  # HL-RF lands on a linear surface in one step; central differences are exact
TVEDT_REL_TOL = 0.01  # Tvedt's three-term formula is exact to O(beta^-2) on paraboloids
COVERAGE_MIN = 0.90  # of 100 nominal-95% intervals; P(Binomial(100, .95) < 90) = 0.6%


def linear(beta, a):
    a = np.asarray(a, float) / np.linalg.norm(a)
    return lambda u: beta - u @ a


def paraboloid(beta, kappa):
    """g = beta - u_P + kappa/2 sum_{i<P} u_i^2: every curvature at u* = beta e_P is kappa."""
    return lambda u: beta - u[:, -1] + 0.5 * kappa * np.sum(u[:, :-1] ** 2, axis=1)


def paraboloid_exact(beta, kappa, m):
    """P(g < 0) = E Phi(-(beta + kappa S / 2)), S ~ chi2(m), by adaptive quadrature."""
    f = lambda s: st.norm.cdf(-(beta + 0.5 * kappa * s)) * st.chi2.pdf(s, m)  # noqa: E731
    return integrate.quad(f, 0, np.inf, epsabs=0, epsrel=1e-12)[0]


def breitung_error(beta, kappa, m):
    """Breitung's leading relative error on a paraboloid, m kappa / (2 beta (1 + beta kappa)).

    Breitung uses beta where the tail integral has the Mills ratio
    psi = phi(beta) / Phi(-beta) = beta + 1/beta + O(beta^-3) (Hohenbichler's
    correction); the difference of (1 + beta k)^-m/2 and (1 + psi k)^-m/2 is
    this, to first order in 1/beta.
    """
    return m * abs(kappa) / (2 * beta * (1 + beta * kappa))


# --- FORM ----------------------------------------------------------------------------


@pytest.mark.parametrize("beta", [0.5, 3.3, 6.0])
def test_form_linear_exact(beta):
    a = np.array([0.6, -0.8, 0.2])
    r = form(linear(beta, a), 3)
    assert r.converged, r.message
    assert r.beta == pytest.approx(beta, rel=LINEAR_TOL)
    assert r.p == pytest.approx(st.norm.cdf(-beta), rel=LINEAR_TOL)
    assert r.alpha == pytest.approx(a / np.linalg.norm(a), abs=LINEAR_TOL)
    assert r.importance.sum() == pytest.approx(1.0, abs=1e-12)
    assert r.iterations == 1


def test_form_origin_in_failure_gives_negative_beta():
    r = form(linear(-1.2, [1.0, 1.0]), 2)
    assert r.converged and r.beta == pytest.approx(-1.2, rel=LINEAR_TOL)
    assert r.p == pytest.approx(st.norm.cdf(1.2), rel=LINEAR_TOL)


def test_form_in_physical_units_through_the_transform():
    """R - S with R ~ N(200, 20), S ~ N(150, 15) correlated 0.3: beta has a closed form."""
    ps = [
        Param("r", "R", "normal", 200.0, 20.0, -np.inf, np.inf, 20.0),
        Param("s", "S", "normal", 150.0, 15.0, -np.inf, np.inf, 15.0),
    ]
    corr = np.array([[1.0, 0.3], [0.3, 1.0]])

    def g(u):
        x = uncertainty.normal_to_physical(ps, corr, u)
        return x[:, 0] - x[:, 1]

    exact = 50.0 / np.sqrt(20.0**2 + 15.0**2 - 2 * 0.3 * 20.0 * 15.0)
    r = form(g, 2)
    assert r.converged
    # the normal law round-trips through Phi and Phi^-1: double precision, not exact
    assert r.beta == pytest.approx(exact, rel=1e-8)
    x_star = uncertainty.normal_to_physical(ps, corr, r.u[None, :])[0]
    assert x_star[0] == pytest.approx(x_star[1], abs=1e-3 * 20.0)  # on R = S (tol_g)


def test_form_nonlinear_matches_published_value():
    """A nonlinear limit state converges to the design point of the Lagrange conditions."""
    g = lambda u: 3 - u[:, 0] - 0.3 * u[:, 1] ** 2 + 0.1 * u[:, 0] * u[:, 1]  # noqa: E731
    r = form(g, 2)
    assert r.converged, r.message
    # the design point minimises |u| on g = 0: check against scipy's constrained optimiser
    cons = {"type": "eq", "fun": lambda u: g(u[None, :])[0]}
    ref = optimize.minimize(lambda u: u @ u, r.u + 0.3, constraints=cons, tol=1e-12)
    # FERUM tolerances 1e-3 on |G|/G0 and on alignment bound the beta error at ~1e-3
    assert r.beta == pytest.approx(np.linalg.norm(ref.x), abs=2e-3)


def test_form_flat_limit_state_is_detected():
    r = form(lambda u: np.full(len(u), 2.0), 3)
    assert r.status == "flat" and np.isnan(r.p)
    assert "flat" in r.message
    r = form(lambda u: 1.0 + 1e-3 * u[:, 0], 2)  # g = 0 at beta = 1000
    assert r.status == "flat" and np.isnan(r.beta)


def test_form_non_convergence_is_detected():
    g = lambda u: 3 - u[:, 0] - 0.3 * u[:, 1] ** 2 + 0.1 * u[:, 0] * u[:, 1]  # noqa: E731
    r = form(g, 2, max_iter=1)
    assert r.status == "not_converged" and np.isnan(r.p)
    assert "no convergence in 1 steps" in r.message
    # no failure region at all: G has a positive minimum; the search must not return a beta
    r = form(lambda u: 10 - u[:, 0] + 0.1 * u[:, 0] ** 2, 2)
    assert not r.converged and np.isnan(r.p), r.message


def noisy_paraboloid(beta, kappa, scale, noise):
    """scale * paraboloid(beta, kappa) + a rough deterministic term of amplitude noise * scale.

    The rough term stands for an engine's integration noise: the same u gives the
    same G, but G varies on scales far below the difference step. Near g = 0 it
    stops the merit function's decrease, as the engine did at G = 7.4e-6 (issue 30).
    """
    smooth = paraboloid(beta, kappa)
    rough = lambda u: np.sin(u @ (7919.0 * 11.0 ** np.arange(u.shape[1])))  # noqa: E731
    return lambda u: scale * (smooth(u) + noise * rough(u))


# The rough term moves g = 0 by up to `noise` sigma; with the gradient's error
# (noise / FORM_STEP_U relative, second order in beta) beta is within 3 x noise.
STALL_BETA_TOL_PER_NOISE = 3.0
# IS at the stalled point is unbiased: its estimate lies within 4 standard errors.
IS_SIGMAS = 4.0


@pytest.mark.parametrize(("dim", "noise"), [(3, 1e-3), (6, 3e-4), (6, 1e-3)])
def test_form_stall_on_the_limit_surface_is_convergence(dim, noise):
    """A search stalled on g = 0 by noise gives its design point (issue 30 point 7)."""
    beta = 1.57
    g = noisy_paraboloid(beta, 0.1, 1e-2, noise)  # G in metres: |grad G| = 1 cm per sigma
    r = form(g, dim)
    assert r.converged and r.stalled, r.message
    assert r.message.startswith("converged: stalled on the limit surface"), r.message
    assert "|G|/scale" in r.message
    assert r.beta == pytest.approx(beta, abs=STALL_BETA_TOL_PER_NOISE * noise)
    assert r.p == pytest.approx(st.norm.cdf(-r.beta), rel=1e-12)
    s = importance_sampling(g, r.u, runs=4000, seed=7)
    exact = paraboloid_exact(beta, 0.1, dim - 1)
    assert s.failures > 0 and abs(s.p - exact) <= IS_SIGMAS * s.std_error, (s.p, exact)


def test_study_runs_is_after_a_stall_on_the_surface(monkeypatch):
    """`sepmj reliability --method is`: a stalled FORM hands its point to IS, with a warning."""
    from sepmj.core import scenario
    from sepmj.uq import events
    from sepmj.uq.reliability import study

    beta, noise = 1.57, 1e-3
    g = noisy_paraboloid(beta, 0.1, 1e-2, noise)

    class Analytic(events.EngineLimitState):  # the paper scenario's 6 inputs, no engine
        def __call__(self, u):
            u = np.atleast_2d(u)
            self.runs += len(u)
            return g(u)

    monkeypatch.setattr(study.events, "EngineLimitState", Analytic)
    r = study.run_reliability(scenario.load(None, []), "d_rel@3<safe", method="is",
                              runs=2000, seed=3)  # fmt: skip
    assert r["form"]["message"].startswith("converged: stalled on the limit surface")
    assert any(w.startswith("FORM: converged: stalled") for w in r["warnings"]), r["warnings"]
    assert r["beta"] == pytest.approx(beta, abs=STALL_BETA_TOL_PER_NOISE * noise)
    exact = paraboloid_exact(beta, 0.1, 5)
    assert r["is"]["failures"] > 0
    assert abs(r["p"] - exact) <= IS_SIGMAS * r["cov"] * r["p"], (r["p"], exact)


def test_form_stall_far_from_the_surface_is_not_convergence():
    """A stall where |G| / |grad G| is large is no design point, and says why."""
    # g = 0 lies at beta = 1.57 but the rough term is 5% of sigma: the search stalls off it
    r = form(noisy_paraboloid(1.57, 0.1, 1e-2, 5e-2), 3)
    assert r.status == "not_converged" and np.isnan(r.beta) and not r.stalled
    assert "not on the limit surface" in r.message, r.message


def test_form_failed_evaluations_are_reported():
    r = form(lambda u: np.full(len(u), np.nan), 2)
    assert r.status == "failed_evaluation" and r.failed == r.runs == 5
    assert "NaN" in r.message


def test_form_two_design_points_are_detected():
    r = form(lambda u: np.minimum(3.0 - u[:, 0], 3.2 + u[:, 0]), 2)
    assert r.converged and r.beta == pytest.approx(3.0, rel=LINEAR_TOL)
    assert [d.beta for d in r.design_points] == pytest.approx([3.0, 3.2], rel=1e-8)
    assert r.warnings and "2 design points" in r.warnings[0]


def four_branch(u, k=7.0):
    """The four-branch series system (Waarts 2000; UQLab, OpenTURNS, AK-MCS benchmark)."""
    x1, x2 = u[:, 0], u[:, 1]
    q = 3 + 0.1 * (x1 - x2) ** 2
    s = (x1 + x2) / np.sqrt(2)
    return np.min([q - s, q + s, (x1 - x2) + k / np.sqrt(2), (x2 - x1) + k / np.sqrt(2)], axis=0)


def test_form_four_branch_benchmark():
    """Published P = 2.22e-3 for k = 7 (Echard et al. 2011, 1e6 MC runs); FORM's one point
    gives Phi(-3) = 1.35e-3, so it must warn."""
    r = form(four_branch, 2)
    assert r.status == "flat" and "symmetry" in r.message  # the origin is a saddle of min()
    r = form(four_branch, 2, start=np.array([0.1, 0.2]))
    assert r.converged and r.beta == pytest.approx(3.0, abs=1e-3)
    assert len(r.design_points) >= 2 and r.warnings


# --- SORM ----------------------------------------------------------------------------


@pytest.mark.parametrize(("beta", "kappa", "m"), [(3.0, 0.2, 3), (5.0, 0.12, 3), (3.0, -0.1, 2)])
def test_sorm_paraboloid_within_breitung_error(beta, kappa, m):
    g = paraboloid(beta, kappa)
    fr = form(g, m + 1)
    assert fr.converged
    s = sorm(g, fr)
    assert s.runs == 1 + 2 * (m + 1) ** 2
    assert s.curvatures == pytest.approx(np.full(m, kappa), abs=1e-9)  # exact for quadratics
    exact = paraboloid_exact(beta, kappa, m)
    err_b = abs(s.p_breitung / exact - 1)
    bound = breitung_error(beta, kappa, m)
    hr, tv = s.p_hohenbichler / exact - 1, s.p_tvedt / exact - 1
    print(f"beta={beta} k={kappa}: Breitung {err_b:.3%} (bound {bound:.3%}), "
          f"Hohenbichler {hr:+.3%}, Tvedt {tv:+.3%}")  # fmt: skip
    # 2x the leading term: the next term of the 1/beta expansion is of the same sign and order
    assert err_b <= 2 * bound
    assert s.p_tvedt == pytest.approx(exact, rel=TVEDT_REL_TOL)
    assert abs(s.p_tvedt / exact - 1) < err_b  # Tvedt improves on Breitung


def test_breitung_is_asymptotic():
    """At fixed beta * kappa the Breitung error falls as beta grows (Breitung 1984)."""
    errs = []
    for beta in (2.0, 4.0, 8.0):
        kappa = 0.5 / beta
        pb = sorm_probabilities(beta, np.full(2, kappa))[0]
        errs.append(abs(pb / paraboloid_exact(beta, kappa, 2) - 1))
    assert errs[0] > errs[1] > errs[2]


def test_sorm_refuses_without_a_design_point_and_flags_strong_curvature():
    fr = form(lambda u: np.full(len(u), 2.0), 2)
    with pytest.raises(ValueError, match="converged FORM"):
        sorm(lambda u: np.full(len(u), 2.0), fr)
    # at a true design point 1 + beta k >= 0 (second-order optimality), but a surface that
    # nearly wraps around the origin makes Hohenbichler's and Tvedt's factors undefined
    g = paraboloid(3.0, -0.5)
    s = sorm(g, form(g, 3))
    assert np.isnan(s.p_hohenbichler) and np.isnan(s.p_tvedt)
    assert "undefined" in s.message and "near-singular" in s.message


# --- importance sampling --------------------------------------------------------------


def _beta_for(target, kappa, m):
    return optimize.brentq(lambda b: paraboloid_exact(b, kappa, m) - target, 0.5, 10.0)


@pytest.mark.parametrize("target", [1e-3, 1e-7])
def test_is_interval_coverage(target):
    kappa, m = 0.1, 2
    beta = _beta_for(target, kappa, m)
    g = paraboloid(beta, kappa)
    fr = form(g, m + 1)
    hits, covs, ps = 0, [], []
    for seed in range(100):
        r = importance_sampling(g, fr.u, runs=1000, seed=seed)
        hits += r.ci95[0] <= target <= r.ci95[1]
        covs.append(r.cov)
        ps.append(r.p)
    print(f"IS P={target:g}: 95% CI covered in {hits}/100 seeds, median CoV {np.median(covs):.3f}")
    assert hits >= COVERAGE_MIN * 100
    # unbiased: the mean of 100 independent estimates is within 4 standard errors of P
    assert abs(np.mean(ps) - target) < 4 * np.std(ps, ddof=1) / np.sqrt(len(ps))


def test_is_is_chunk_and_start_independent():
    g = linear(3.0, [1.0, 2.0])
    c = np.array([1.0, 2.0]) / np.sqrt(5) * 3.0
    a = importance_sampling(g, c, runs=300, seed=4)
    b = importance_sampling(g, c, runs=300, seed=4, chunk=37)
    assert (a.p, a.ci95, a.cov) == (b.p, b.ci95, b.cov)
    tail = importance_sampling(g, c, runs=100, seed=4, start=200, chunk=7)
    y = []
    for start in (0, 200):
        r = importance_sampling(g, c, runs=100, seed=4, start=start)
        y.append(r.p)
    assert tail.p == y[1]


def test_is_failed_samples_counted_both_ways():
    beta = 3.0
    c = np.array([beta, 0.0])

    def g(u):
        v = beta - u[:, 0]
        return np.where(u[:, 1] > 1.0, np.nan, v)  # a sixth of the worlds "diverge"

    r = importance_sampling(g, c, runs=2000, seed=1)
    assert 0 < r.failed < r.runs
    assert r.p_failed_as_failure > r.p
    # counted as safe, the NaN band u2 > 1 is removed: P = Phi(-3) Phi(1); as failure, it adds
    # P(u2 > 1) = 0.159 (not rare: IS around u* estimates it poorly, but without bias)
    lo, hi = r.ci95
    assert lo <= st.norm.cdf(-beta) * st.norm.cdf(1.0) <= hi
    assert "failed (NaN)" in r.message


def test_infinite_margins_are_values_not_failures():
    def g(u):
        return np.where(u[:, 1] > 0.5, np.inf, 3.0 - u[:, 0])

    r = importance_sampling(g, np.array([3.0, 0.0]), runs=500, seed=2)
    assert r.failed == 0 and r.p == r.p_failed_as_failure > 0
    fr = form(g, 2)
    assert fr.converged and fr.failed == 0


def test_is_without_failures_says_so():
    r = importance_sampling(linear(3.0, [1.0]), np.array([-5.0]), runs=50, seed=0)
    assert r.p == 0.0 and r.failures == 0 and "no estimate" in r.message
