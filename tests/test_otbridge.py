"""The OpenTURNS bridge: the same laws and transform as ours, the same model, and
OpenTURNS' FORM and Sobol' estimators agreeing with ours on the paper case."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import openturns as ot
import pytest

from sepmj.core import scenario
from sepmj.core.schema import Correlation, Dispersion
from sepmj.uq import events, otbridge, quantities, sensitivity, uncertainty
from sepmj.uq.reliability.form import form

SHORT = ["analysis.times_after_release_s=[0.6]", "analysis.end_after_release_s=0.6"]
# The example lives in the documentation page the README's statistics section moved to.
DOC_PAGE = Path(__file__).resolve().parents[1] / "docs" / "explanation" / "statistics.md"


@pytest.fixture(scope="module")
def mixed():
    """The paper case with a truncated normal, a uniform and correlated normal scores."""
    sc = scenario.load(None, SHORT)
    disp = (
        Dispersion(path="thrust.level_n", law="truncnormal", three_sigma_pct=3.0,
                   truncate_sigma=2.0),
        Dispersion(path="spring.stiffness_n_m", law="uniform", half_width_pct=10.0),
        Dispersion(path="aero.payload.ca_scale", law="normal", three_sigma_pct=30.0),
        Dispersion(path="parachute.cd_s_scale", law="truncnormal", three_sigma_pct=30.0),
    )  # fmt: skip
    cor = (
        Correlation(a="thrust.level_n", b="spring.stiffness_n_m", rho=0.6),
        Correlation(a="aero.payload.ca_scale", b="parachute.cd_s_scale", rho=-0.4),
        Correlation(a="thrust.level_n", b="parachute.cd_s_scale", rho=0.3),
    )
    return dataclasses.replace(sc, dispersions=disp, correlations=cor)


def test_marginals_equal_ours(mixed):
    params = uncertainty.resolve(mixed)
    d = otbridge.joint_distribution(mixed)
    u = np.r_[np.linspace(1e-6, 1 - 1e-6, 401), np.random.default_rng(1).random(200)]
    for k, q in enumerate(params):
        m = d.getMarginal(k)
        x = q.ppf(u)
        assert np.array(m.computeQuantile(u)).ravel() == pytest.approx(x, rel=1e-12)
        assert np.array(m.computeCDF(x[:, None])).ravel() == pytest.approx(u, abs=1e-12)
        assert m.getDescription()[0] == q.path
        assert m.getStandardDeviation()[0] == pytest.approx(q.sigma, rel=1e-12)
    r = np.array(d.getCopula().getShapeMatrix())
    assert r == pytest.approx(uncertainty.correlation_matrix(mixed), abs=0)


def test_iso_probabilistic_transform_is_ours(mixed):
    params, corr = uncertainty.resolve(mixed), uncertainty.correlation_matrix(mixed)
    d = otbridge.joint_distribution(mixed)
    z = 1.5 * np.random.default_rng(2).standard_normal((500, len(params)))
    sig = np.array([q.sigma for q in params])
    x = uncertainty.normal_to_physical(params, corr, z)
    x_ot = np.array(d.getInverseIsoProbabilisticTransformation()(z))
    assert np.max(np.abs(x_ot - x) / sig) < 1e-10
    assert np.array(d.getIsoProbabilisticTransformation()(x)) == pytest.approx(z, abs=1e-8)


def test_independent_scenario_gets_the_independent_copula(paper):
    d = otbridge.joint_distribution(paper)
    assert d.getCopula().getName() != "NormalCopula" and d.hasIndependentCopula()
    assert d.getDimension() == len(paper.dispersions)


def test_model_function_is_the_engine(tmp_path):
    """Margins equal the limit state FORM uses, worlds for worlds, whatever the chunking;
    a quantity reads the same run."""
    sc = scenario.load(None, SHORT)
    params = uncertainty.resolve(sc)
    x = np.array(otbridge.joint_distribution(sc).getSample(7))
    m = otbridge.EngineModel(sc, "d_rel@0.6<safe", chunk=3)
    y = np.array(m.function()(x)).ravel()
    assert (m.runs, m.failed) == (7, 0)
    g = events.EngineLimitState(events.parse_event("d_rel@0.6<safe", sc, params), sc, params)
    u = uncertainty.physical_to_normal(params, uncertainty.correlation_matrix(sc), x)
    assert y == pytest.approx(g(u), rel=1e-12)
    d = np.array(otbridge.model_function(sc, "d_rel@0.6")(x)).ravel()
    k = [q.path for q in params].index(quantities.SAFE_PATH)
    assert d - x[:, k] == pytest.approx(y, rel=1e-12)


def test_model_function_runs_on_dask():
    distributed = pytest.importorskip("distributed")
    sc = scenario.load(None, SHORT)
    x = np.array(otbridge.joint_distribution(sc).getSample(4))
    local = otbridge.EngineModel(sc, "d_rel@0.6", chunk=2)(x)
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=1) as client:
        m = otbridge.EngineModel(sc, "d_rel@0.6", client=client, chunk=2)
        assert np.array_equal(m(x), local) and m.runs == 4


def test_openturns_form_gives_our_beta():
    """ot.FORM (AbdoRackwitz) on the bridge's event: our FORM's beta within 0.01
    (d_rel@0.6<safe, beta ~ 6.9, on the paper case cut to +0.6 s)."""
    sc = scenario.load(None, SHORT)
    params = uncertainty.resolve(sc)
    g = events.EngineLimitState(events.parse_event("d_rel@0.6<safe", sc, params), sc, params)
    ours = form(g, len(params))
    ev, model = otbridge.threshold_event(sc, "d_rel@0.6<safe")
    algo = otbridge.form_algorithm(ev)
    algo.run()
    beta = algo.getResult().getHasoferReliabilityIndex()
    assert ours.converged and abs(beta - ours.beta) < 0.01
    u = np.array(algo.getResult().getStandardSpaceDesignPoint())
    assert np.linalg.norm(u - ours.u) < 0.01
    assert model.runs < 2 * ours.runs


@pytest.mark.slow
def test_openturns_multistart_form_gives_our_beta_at_3s():
    """The full case, d_rel@3<safe: two points of g = 0 pass the optimality test
    (beta 2.05 and 3.27), and AbdoRackwitz from the origin lands on the farther.
    Started also along the descent direction of the two inputs with the largest
    |dg/du| (OpenTURNS' own gradient), the smallest beta is ours within 0.01. The
    step is 8 ms for both, to halve the cost: the check is OpenTURNS against ours
    on the same model."""
    sc = scenario.load(None, ["integration.timestep_s=0.008"])
    params = uncertainty.resolve(sc)
    g = events.EngineLimitState(events.parse_event("d_rel@3<safe", sc, params), sc, params)
    ours = form(g, len(params))
    ev, model = otbridge.threshold_event(sc, "d_rel@3<safe")
    starts = otbridge.descent_starts(ev, n_axes=2)
    res, _ = otbridge.form_multistart(ev, starts)
    assert ours.converged and res is not None
    assert abs(res.getHasoferReliabilityIndex() - ours.beta) < 0.01, (
        res.getHasoferReliabilityIndex(),
        ours.beta,
    )


NEGLIGIBLE = 0.01


def _inside(v, ci):
    return ci[0] <= v <= ci[1]


@pytest.mark.slow
def test_openturns_sobol_inside_our_bootstrap_intervals():
    """Martinez indices (ot.MartinezSensitivityAlgorithm, 512 base points) of d_rel@0.6
    inside our bootstrap 95% intervals (256 base points), for every parameter that acts.
    Where ours shows a parameter negligible (its total index below 0.01 with 95%
    confidence), Martinez' first-order index is the correlation of two nearly
    independent samples, whose noise is 1 / sqrt(N) whatever the effect (ours, a mean
    of paired differences, vanishes with it): within 3 / sqrt(N) of 0, and its total
    index below 0.01 too."""
    sc = scenario.load(None, SHORT)
    ours = sensitivity.run_sensitivity(sc, runs=256 * 8, seed=1, outputs=("d_rel@0.6",))
    o = ours["outputs"]["d_rel_m@0.6"]
    n = 512
    ot.RandomGenerator.SetSeed(2)
    x = ot.SobolIndicesExperiment(otbridge.joint_distribution(sc), n).generate()
    y = otbridge.model_function(sc, "d_rel@0.6")(x)
    a = ot.MartinezSensitivityAlgorithm(x, y, n)
    s1, stot = np.array(a.getFirstOrderIndices()), np.array(a.getTotalOrderIndices())
    acting = 0
    for i, path in enumerate(ours["parameters"]):
        if o["total_order_ci95"][path][1] < NEGLIGIBLE:
            assert abs(s1[i]) < 3 / np.sqrt(n) and abs(stot[i]) < NEGLIGIBLE, (path, s1[i])
            continue
        acting += 1
        assert _inside(s1[i], o["first_order_ci95"][path]), (path, s1[i])
        assert _inside(stot[i], o["total_order_ci95"][path]), (path, stot[i])
    assert acting >= 2  # (C_A)1 and (C_A)2 drive d_rel at +0.6 s


def doc_example() -> str:
    text = DOC_PAGE.read_text()
    m = re.search(r"<!-- otbridge-example -->\s*```python\n(.*?)```", text, re.S)
    assert m, f"{DOC_PAGE} has no <!-- otbridge-example --> python block"
    return m.group(1)


@pytest.mark.slow
def test_doc_example_runs(capsys):
    """The documentation's example (docs/explanation/statistics.md), verbatim but for
    the scenario cut to +0.6 s and an event there with P ~ 0.1 (one level)."""
    code = doc_example()
    short = code.replace('scenario.load("paper")', f'scenario.load("paper", {SHORT!r})')
    short = short.replace('"d_rel@3<safe"', '"d_rel@0.6<30"')
    assert short.count("d_rel@0.6<30") == 1 and short.count("SHORT") == 0
    assert short != code and "0.6" in short
    ns: dict = {}
    exec(compile(short, "docs example", "exec"), ns)
    p, cov = (float(v) for v in capsys.readouterr().out.split()[-2:])
    assert 0.05 < p < 0.25 and 0 < cov < 0.2
