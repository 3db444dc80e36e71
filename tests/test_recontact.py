"""Recontact, one definition: the clearance falls to the threshold after it has first
opened beyond it. The engine's flag, stats.json's P(recontact), `mc --until
p_recontact` and the `recontact` event's limit state (what reliability methods
evaluate) count the same samples; and the minima that feed the verdict do not
move with the step (paper case)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.sim import engine
from sepmj.uq import events, stopping, store, uncertainty

# 1 mm and 1 ms: the bound between the default step and one 8 times smaller.
MIN_TOL_M = 1e-3
MIN_TOL_S = 1e-3
# The acceptance run takes 2,000 samples per scenario (SEPMJ_RECONTACT_SAMPLES=2000);
# the suite a reduced campaign with the same checks.
SAMPLES = int(os.environ.get("SEPMJ_RECONTACT_SAMPLES", "160"))
WINDOWS = "analysis.clearance_windows_s=[[0.05, 3.0], [0.02, 0.5]]"


def _minima(res):
    return {
        "min_clearance_m": (res.min_clearance_m[0], res.min_clearance_time_s[0]),
        "min_clearance_after_stroke_m": (
            res.min_clearance_after_stroke_m[0], res.min_clearance_after_stroke_time_s[0]),
        **{f"window {j}": (res.min_clearance_window_m[0, j],
                           res.min_clearance_window_time_s[0, j]) for j in range(2)},
    }  # fmt: skip


def _same(a, b, tol):
    """Within tol, or both the same infinity (a minimum never taken) or NaN (no time)."""
    return a == b or (a != a and b != b) or abs(a - b) < tol


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper", "wake"])
def test_minima_do_not_move_with_the_step(name):
    got, d_rel = {}, {}
    for dt in (0.004, 0.0005):
        sc = scenario.load(name, [f"integration.timestep_s={dt}", WINDOWS])
        res = engine.Engine(sc, 1).run()
        got[dt], d_rel[dt] = _minima(res), res.d_rel_m[0]
    for key, (m, t) in got[0.004].items():
        m8, t8 = got[0.0005][key]
        assert _same(m, m8, MIN_TOL_M) and _same(t, t8, MIN_TOL_S), (key, m, m8, t, t8)
    if name == "paper":
        # the minimum after the stroke is at the stroke's end, where the spring lets
        # go (it was read at the first step after it: 0.119 m at 4 ms, 0.102 at 0.5 ms)
        assert got[0.004]["min_clearance_after_stroke_m"][0] == pytest.approx(0.10197, abs=1e-4)
    else:
        # the wake presses the stack shut: contact 16 ms after release, clearance 0
        # (the overlap is the contact's compliance, not a clearance), and the stack
        # stays shut. With the ratio's old step to 1 at the base plane the booster
        # bounced off each millimetre of overlap, and d_rel(+3 s) was 1.9 m at 4 ms,
        # 6.3 m at 1 ms and 29 m at 0.25 ms.
        m, t = got[0.004]["min_clearance_m"]
        assert m == 0.0 and t == pytest.approx(0.0161, abs=MIN_TOL_S)
        np.testing.assert_allclose(d_rel[0.004], d_rel[0.0005], rtol=0, atol=MIN_TOL_M)


def test_recontact_needs_the_clearance_to_open_first():
    """A threshold above the clamped gap: the stack touches 'by definition' at release;
    only a return to it after opening counts."""
    sc = scenario.load("paper", ["analysis.recontact_threshold_m=0.01",
                                 "analysis.times_after_release_s=[0.3]",
                                 "analysis.end_after_release_s=0.3"])  # fmt: skip
    res = engine.Engine(sc, 1).run()
    assert not res.recontact[0]
    assert res.min_clearance_m[0] > 0.01 and res.min_clearance_time_s[0] > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper", "wake"])
def test_every_command_counts_the_same_recontacts(name, tmp_path, capsys):
    out = tmp_path / "mc"
    assert main(["mc", name, "--runs", str(SAMPLES), "--out", str(out), "--quiet"]) == 0
    table = store.load_samples(out)
    flag = table["recontact"].astype(bool)
    ok = ~table["failed"].astype(bool)
    st = json.loads((out / "stats.json").read_text())
    assert st["p_recontact"]["count"] == int((flag & ok).sum())

    sc = store.campaign_scenario(out, store.CampaignConfig.load(out))
    params = uncertainty.resolve(sc)
    ev = events.parse_event("recontact", sc, params)
    with np.errstate(invalid="ignore"):
        assert np.array_equal(ev.margin(table) < 0, flag & ok)

    # `mc --until p_recontact` evaluates the same table
    target = stopping.parse_target("p_recontact=50%", tuple(sc.analysis.times_after_release_s), sc)
    safe = np.full(len(table["index"]), sc.analysis.safe_distance_m)
    e = stopping.evaluate(target, table, safe, tuple(sc.analysis.times_after_release_s))
    assert e.estimate == pytest.approx((flag & ok).sum() / ok.sum()) or e.estimate is None

    # the reliability methods' limit state, rerun on the same inputs, fails exactly there
    k = np.arange(min(len(flag), 48))
    u = uncertainty.physical_to_normal(params, uncertainty.correlation_matrix(sc),
                                       table["inputs"][k])  # fmt: skip
    g = events.EngineLimitState(ev, sc, params, nthread=1)(u)
    assert np.array_equal(g < 0, flag[k] & ok[k])
    if name == "wake":  # the wake scenario recontacts often: the test sees both outcomes
        assert 0 < flag.sum() < len(flag)


def test_minima_refine_between_steps():
    """A running minimum of readings of a smooth series is refined by the parabola
    through the three readings around it: exact for a parabola, O(dt^3) otherwise."""
    from sepmj.sim import minima

    def run(f, dt):
        m, mt, ap = np.inf, np.nan, False
        c1 = c2 = np.inf
        for k in range(int(round(1.0 / dt)) + 1):
            c = f(k * dt)
            m, mt, ap = minima.update(m, mt, ap, c, c1, c2, k * dt, dt, False)
            c1, c2 = c, c1
        return m, mt

    m, t = run(lambda t: (t - 0.4123) ** 2 + 0.5, 0.004)
    assert m == pytest.approx(0.5, abs=1e-15) and t == pytest.approx(0.4123, abs=1e-12)
    errs = [abs(run(lambda t: 1.0 - np.cos(7.0 * (t - 0.4123)), dt)[0]) for dt in (0.02, 0.01)]
    assert errs[1] < errs[0] / 6  # third order: 8x per halving, within round-off
