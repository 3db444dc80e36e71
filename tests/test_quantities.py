"""The review quantities (clearance at a time and over a window, relative attitude
and rate, time to reach a distance) against independent readings of a traced run,
and their grammar through every command that takes an event or an output."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.core.errors import SepmjError
from sepmj.sim import engine
from sepmj.uq import quantities

DT = 0.004
SETS = [
    "analysis.clearance_windows_s=[[0.05, 0.6], [0.2, 0.6]]",
    "analysis.reach_distances_m=[10.0, 30.0]",
    "analysis.times_after_release_s=[0.3, 0.6]",
    "analysis.end_after_release_s=0.6",
]
# The engine's interpolation at an analysis time and the test's np.interp of the
# same two step values differ only by round-off.
INTERP_TOL = 1e-9
# omega from central differences of the traced quaternions is O(dt^2): against
# the engine's v(t) it differs by 2.6e-3 deg/s at the 4 ms step in this case, and
# by 4e-5 deg/s at 0.5 ms (the stages' pitch oscillation is resolved by both).
FD_RATE_TOL_DEG_S = 5e-3


@pytest.fixture(scope="module")
def runs():
    sc = scenario.load(None, [*SETS, f"analysis.trace_interval_s={DT}"])
    traced = engine.Engine(sc, 1).run(trace=True)
    plain = engine.Engine(sc, 1).run(trace=False)
    return sc, traced, plain, traced.trace.arrays()


def test_untraced_run_reads_the_same_as_the_traced_one(runs):
    """The forced, exact-cutoff readings equal those of a run that senses everywhere."""
    _sc, traced, plain, _tr = runs
    for f in ("clearance_at_m", "rel_angle_deg", "rel_rate_deg_s", "min_clearance_window_m",
              "min_clearance_window_time_s", "t_reach_s", "d_rel_m", "min_clearance_m",
              "min_clearance_after_stroke_m"):  # fmt: skip
        np.testing.assert_array_equal(getattr(plain, f), getattr(traced, f), err_msg=f)


def test_clearance_at_times_and_window_minima_match_the_trace(runs):
    sc, res, _plain, tr = runs
    t, c = tr["t_s"], tr["clearance"][:, 0]
    assert np.all(np.isfinite(c))
    for j, tj in enumerate(sc.analysis.times_after_release_s):
        assert res.clearance_at_m[0, j] == pytest.approx(np.interp(tj, t, c), abs=INTERP_TOL)
        assert 0 < res.clearance_at_m[0, j] < res.d_rel_m[0, j]
    for j, (a, b) in enumerate(sc.analysis.clearance_windows_s):
        # the readings inside, and the clearance interpolated to the window's ends
        # (the clearance rises through these windows: no interior minimum to refine)
        m = (t >= a - 1e-9) & (t <= b + 1e-9)
        tt = np.r_[a, t[m], b]
        cc = np.r_[np.interp(a, t, c), c[m], np.interp(b, t, c)]
        assert res.min_clearance_window_m[0, j] == pytest.approx(cc.min(), abs=INTERP_TOL)
        assert res.min_clearance_window_time_s[0, j] == pytest.approx(tt[np.argmin(cc)])
    # a window that starts later cannot have a smaller minimum
    assert res.min_clearance_window_m[0, 1] >= res.min_clearance_window_m[0, 0]


def _x_axis(q):
    w, x, y, z = q.T
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=-1)


def _omega_world(q, dt):
    """World angular velocity from central differences, omega = 2 (dq/dt) q*."""
    dq = (q[2:] - q[:-2]) / (2 * dt)
    w0, v0 = q[1:-1, 0], -q[1:-1, 1:]
    dw, dv = dq[:, 0], dq[:, 1:]
    vec = dw[:, None] * v0 + w0[:, None] * dv + np.cross(dv, v0)
    return 2 * vec


def test_relative_angle_and_rate_match_the_traced_attitudes(runs):
    sc, res, _plain, tr = runs
    t = tr["t_s"]
    qb, qp = tr["booster_quat"][:, 0], tr["payload_quat"][:, 0]
    ang = np.degrees(np.arccos(np.clip(np.sum(_x_axis(qb) * _x_axis(qp), axis=1), -1, 1)))
    rate = np.degrees(np.linalg.norm(_omega_world(qp, DT) - _omega_world(qb, DT), axis=1))
    for j, tj in enumerate(sc.analysis.times_after_release_s):
        assert res.rel_angle_deg[0, j] == pytest.approx(np.interp(tj, t, ang), abs=1e-6)
        assert res.rel_rate_deg_s[0, j] == pytest.approx(
            np.interp(tj, t[1:-1], rate), abs=FD_RATE_TOL_DEG_S
        )
    assert np.all(res.rel_angle_deg > 0) and np.all(res.rel_rate_deg_s > 0)


def test_time_to_reach_matches_the_trace(runs):
    sc, res, _plain, tr = runs
    t, d = tr["t_s"], tr["d_rel"][:, 0]
    dists = [sc.analysis.safe_distance_m, *sc.analysis.reach_distances_m]
    for j, dist in enumerate(dists):
        k = int(np.argmax(d >= dist))
        want = t[k - 1] + (dist - d[k - 1]) / (d[k] - d[k - 1]) * DT
        assert res.t_reach_s[0, j] == pytest.approx(want, abs=1e-12)
    # a distance never reached within the run is +inf
    sc2 = scenario.load(None, [*SETS[:2], "analysis.reach_distances_m=[1000.0]",
                               "analysis.end_after_release_s=0.6",
                               "analysis.times_after_release_s=[0.6]"])  # fmt: skip
    assert engine.Engine(sc2, 1).run().t_reach_s[0, 1] == np.inf


def test_batch_equals_the_one_world_loop():
    sc = scenario.load(None, SETS)
    from sepmj.uq import uncertainty

    params = uncertainty.resolve(sc)
    x = uncertainty.sample(params, uncertainty.correlation_matrix(sc), 3, np.arange(3))
    ov = {q.path: x[:, k] for k, q in enumerate(params)}
    a = engine.Engine(sc, 3, ov).run()
    b = engine.Engine(sc, 3, ov).run(reference=True)
    for f in ("clearance_at_m", "rel_angle_deg", "rel_rate_deg_s", "min_clearance_window_m",
              "t_reach_s"):  # fmt: skip
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


@pytest.mark.parametrize(
    ("text", "msg"),
    [
        ("clearance@0.5", "not an analysis time"),
        ("min_clearance@0.1..0.6", "not a declared window"),
        ("t_reach@20", "not a declared reach distance"),
        ("rel_angel@0.6", "did you mean rel_angle"),
        ("t_reach", "needs @D"),
    ],
)
def test_bad_quantities_name_the_reason(text, msg):
    sc = scenario.load(None, SETS)
    with pytest.raises(SepmjError, match=msg):
        quantities.parse_quantity(text, sc)


def test_bad_window_and_reach_keys_are_bad_input(tmp_path, capsys):
    for bad, key in (
        ("analysis.clearance_windows_s=[[0.5, 0.2]]", "analysis.clearance_windows_s"),
        ("analysis.clearance_windows_s=[[0.1, 9.0]]", "analysis.clearance_windows_s"),
        ("analysis.reach_distances_m=[-1.0]", "analysis.reach_distances_m"),
    ):
        rc = main(["simulate", "--out", str(tmp_path / "o"), "--quiet", "--set", bad])
        assert rc == 2 and key in capsys.readouterr().err
        assert not (tmp_path / "o").exists()


# ---- the grammar through the commands (short paper case: +0.3 and +0.6 s) ----
CLI_SETS = [a for s in SETS for a in ("--set", s)]


@pytest.mark.slow
def test_every_command_takes_the_new_quantities(tmp_path, capsys):
    # simulate: summary.json carries them
    assert main(["simulate", "--out", str(tmp_path / "s"), "--quiet", *CLI_SETS]) == 0
    s = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert s["analysis_times"][1]["clearance_m"] > 0 and s["t_reach"]["safe"]["t_s"] > 0
    assert [w["t0_s"] for w in s["clearance_windows"]] == [0.05, 0.2]

    # reliability: FORM on a clearance event and on a time-to-reach event
    for ev in ("clearance@0.6<20", "t_reach@safe>0.4"):
        out = tmp_path / f"r{ev[:3]}"
        rc = main(["reliability", *CLI_SETS, "--event", ev, "--method", "form",
                   "--out", str(out), "--quiet"])  # fmt: skip
        assert rc == 0, capsys.readouterr().err
        r = json.loads((out / "reliability.json").read_text())
        assert r["event"] == ev and np.isfinite(r["beta"])

    # mc: the tables, and --until on a quantity and on an event
    out = tmp_path / "mc"
    rc = main(["mc", *CLI_SETS, "--runs", "64", "--until", "mean:clearance@0.6=50%",
               "--until", "p:t_reach@safe>0.35=90%", "--min-runs", "16", "--threads", "1",
               "--out", str(out), "--quiet"])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    st = json.loads((out / "stats.json").read_text())
    for key in ("clearance@0.6", "rel_angle@0.3", "rel_rate@0.6", "min_clearance@0.05..0.6",
                "t_reach@safe", "t_reach@30"):  # fmt: skip
        q = st["quantities"][key]
        never = q["never"]["count"] if key.startswith("t_reach") else 0
        assert q["n"] + never == st["runs"] - st["failed"], key
    assert {e["target"] for e in st["stopping"]["targets"]} == {
        "mean:clearance@0.6=50%", "p:t_reach@safe>0.35=90%"}  # fmt: skip
    assert "clearance@0.6" in (out / "samples.csv").read_text().splitlines()[0]

    # fosm: the same quantities, by FOSM
    assert main(["fosm", *CLI_SETS, "--out", str(tmp_path / "f"), "--quiet"]) == 0
    fst = json.loads((tmp_path / "f" / "stats.json").read_text())
    assert fst["quantities"]["clearance@0.6"]["std"] > 0

    # sensitivity on chosen outputs
    out = tmp_path / "sens"
    rc = main(["sensitivity", *CLI_SETS, "--runs", "64", "--output", "rel_angle@0.6",
               "--output", "t_reach@safe", "--out", str(out), "--quiet"])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    sens = json.loads((out / "sensitivity.json").read_text())
    assert list(sens["outputs"]) == ["rel_angle@0.6", "t_reach@safe"]

    # sweeps report P(EVENT) by either method
    for method, extra in (("fosm", []), ("mc", ["--runs", "32"])):
        out = tmp_path / f"sw-{method}"
        rc = main(["sweep", *CLI_SETS, "--grid", "spring.stiffness_n_m=15000,30000",
                   "--method", method, *extra, "--event", "t_reach@safe>0.36",
                   "--out", str(out), "--quiet"])  # fmt: skip
        assert rc == 0, capsys.readouterr().err
        pts = json.loads((out / "sweep.json").read_text())["points"]
        p = [r["p_events"]["t_reach@safe>0.36"]["p"] for r in pts]
        # the stiffer spring separates faster: fewer late arrivals
        assert p[0] > p[1], (method, p)

    # bad events and outputs are bad input, and write nothing
    for argv in (
        ["reliability", *CLI_SETS, "--event", "clearance@0.5<1"],
        ["mc", *CLI_SETS, "--runs", "8", "--until", "mean:rel_angel@0.6=1%"],
        ["sensitivity", *CLI_SETS, "--runs", "64", "--output", "t_reach@20"],
        ["sweep", *CLI_SETS, "--grid", "spring.stiffness_n_m=15000", "--event", "x@1<2"],
    ):
        out = tmp_path / "bad"
        assert main([*argv, "--out", str(out), "--quiet"]) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("sepmj: error:") and "Traceback" not in err
        assert not out.exists(), argv
