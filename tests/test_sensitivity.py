"""Sobol' indices against closed forms: Ishigami, and a linear model against FOSM."""

from __future__ import annotations

import numpy as np
import pytest

from sepmj.uq import sensitivity, uncertainty
from sepmj.uq.uncertainty import Param

# Ishigami (a = 7, b = 0.1) on U(-pi, pi)^3: closed-form indices (Ishigami & Homma 1990;
# the UQLab and OpenTURNS benchmark values)
ISHIGAMI_S1 = np.array([0.3139, 0.4424, 0.0])
ISHIGAMI_ST = np.array([0.5576, 0.4424, 0.2437])
# Saltelli-2010 estimators of a linear model at n = 4096: errors ~1e-3, bootstrap
# half-widths ~1e-2; 0.01 fails a wrong definition of importance (e.g. unsquared)
LINEAR_ABS_TOL = 0.01


def ishigami(x):
    return np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])


def uniform_pi(name):
    return Param(name, name, "uniform", 0.0, np.pi / np.sqrt(3), -np.pi, np.pi, np.pi)


def test_ishigami_indices_inside_their_intervals():
    ps = [uniform_pi(f"x{i}") for i in range(3)]
    r = sensitivity.sobol_physical(ishigami, ps, np.eye(3), n=2**12, seed=1)
    assert r.runs == 2**12 * 5 and r.failed == 0
    for est, ci, exact in (
        (r.first_order, r.first_order_ci95, ISHIGAMI_S1),
        (r.total_order, r.total_order_ci95, ISHIGAMI_ST),
    ):
        print("estimate", est[:, 0], "ci", ci[..., 0])
        assert np.all(ci[0, :, 0] <= exact) and np.all(exact <= ci[1, :, 0])
        assert np.all(ci[0] <= est) and np.all(est <= ci[1])


def test_linear_model_first_order_equals_fosm_importance():
    ps = [
        Param("a", "a", "normal", 2.0, 0.3, -np.inf, np.inf, 0.3),
        Param("b", "b", "normal", -1.0, 0.5, -np.inf, np.inf, 0.5),
        Param("c", "c", "normal", 10.0, 2.0, -np.inf, np.inf, 2.0),
    ]
    w = np.array([4.0, -2.0, 0.25])

    def f(x):
        return 3.0 + x @ w

    sig = np.array([q.sigma for q in ps])
    imp = uncertainty.fosm_moments(f(uncertainty.fosm_points(ps)), sig).importance
    r = sensitivity.sobol_physical(f, ps, np.eye(3), n=2**12, seed=3)
    print("Sobol S1", r.first_order[:, 0], "ST", r.total_order[:, 0], "FOSM", imp)
    assert r.first_order[:, 0] == pytest.approx(imp, abs=LINEAR_ABS_TOL)
    assert r.total_order[:, 0] == pytest.approx(imp, abs=LINEAR_ABS_TOL)  # no interactions
    assert np.all(r.first_order_ci95[0, :, 0] <= imp) and np.all(imp <= r.first_order_ci95[1, :, 0])


def test_vector_outputs_and_determinism():
    def f(u):
        return np.stack([u[:, 0] + 0.1 * u[:, 1], u[:, 1] ** 2], axis=1)

    a = sensitivity.sobol_normal(f, 2, n=256, seed=5, n_resamples=99)
    b = sensitivity.sobol_normal(f, 2, n=256, seed=5, n_resamples=99)
    assert a.first_order.shape == (2, 2) and a.first_order_ci95.shape == (2, 2, 2)
    assert np.array_equal(a.first_order_ci95, b.first_order_ci95)
    assert a.first_order[0, 0] > 0.9 and a.total_order[0, 1] < 0.05  # u2^2 ignores u1


def test_failed_runs_and_bad_sizes_are_refused():
    def f(u):
        return np.where(u[:, 0] > 2.0, np.nan, u[:, 0])

    r = sensitivity.sobol_normal(f, 2, n=256, seed=0)
    assert r.failed > 0 and np.all(np.isnan(r.first_order)) and "failed" in r.message
    with pytest.raises(ValueError, match="power of 2"):
        sensitivity.sobol_points(2, n=100, seed=0)


def test_sensitivity_command_writes_json_and_figure(tmp_path):
    import json

    from sepmj.cli.main import main

    out = tmp_path / "sens"
    short = ["--set", "analysis.times_after_release_s=[0.6]"]
    short += ["--set", "analysis.end_after_release_s=0.6"]
    assert main(["sensitivity", "--runs", "64", *short, "--out", str(out), "--quiet"]) == 0
    r = json.loads((out / "sensitivity.json").read_text())
    assert (out / "sobol.png").stat().st_size > 0
    assert r["n_base"] == 8 and r["runs"] == 8 * (len(r["parameters"]) + 2)
    o = r["outputs"]["d_rel_m@0.6"]
    assert set(o["first_order"]) == set(r["parameters"]) == set(o["fosm_importance"])
    assert r["outputs"]["min_clearance_after_stroke_m"]["fosm_importance"] is None
