"""Sequential stopping (`sepmj mc --until`): where it stops, that it stops the
same way whatever runs it, that what it reports met is met, and that the rule
does not bias the estimates."""

from __future__ import annotations

import json
import signal
import subprocess
import time

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.uq import mcstats, runner, stopping, store, uncertainty
from tests.conftest import variant
from tests.test_campaign import SHORT, _mc_cmd, assert_tables_identical

TIMES = (0.3, 0.6)
# d_rel(+0.6 s) has sigma/mean ~ 0.07: a 1.4% half-width needs ~100 samples, so
# with looks at 32, 64, 128, 256 the stop lands inside the cap.
UNTIL = ("mean:d_rel_m@0.6=1.4%", "std:d_rel_m@0.6=30%")
CAP, MIN_RUNS, SEED = 256, 32, 21


def _run(tmp_path, name, chunk, threads=1, client=None, until=UNTIL):
    out = tmp_path / name
    store.prepare(out, None, list(SHORT), "mc", CAP, SEED, chunk, until=until, min_runs=MIN_RUNS)
    assert runner.run_mc(out, threads=threads, progress=False, client=client)
    return out


def _table(out):
    with np.load(out / store.SAMPLES_NPZ) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = _run(tmp_path_factory.mktemp("stop"), "ref", chunk=8)
    return out, json.loads((out / store.STOP).read_text()), _table(out)


def test_parse_targets():
    t = stopping.parse_target("mean:d_rel_m@0.6=1.5%", TIMES)
    assert (t.kind, t.output, t.time_s, t.rel_halfwidth) == ("mean", "d_rel_m", 0.6, 0.015)
    t = stopping.parse_target("p_unsafe@3s=0.1", (0.6, 3.0))
    assert (t.kind, t.time_s, t.rel_halfwidth) == ("p_unsafe", 3.0, 0.1)
    assert stopping.parse_target("p_recontact=20%", TIMES).kind == "p_recontact"
    assert stopping.check_points(1000, 20000) == [1000, 2000, 4000, 8000, 16000, 20000]
    assert stopping.check_points(1000, 20000, block=48) == [1008, 2016, 4032, 8064, 16128, 20000]


def test_stops_inside_the_cap_and_every_target_reported_met_is_met(reference):
    out, stop, table = reference
    n = stop["runs_used"]
    assert n in stopping.check_points(MIN_RUNS, CAP) and MIN_RUNS < n < CAP
    assert stop["all_met"] and [x["runs"] for x in stop["looks"]][-1] == n
    assert not any(x["met"] for x in stop["looks"][:-1])  # it stopped at the first look that met
    assert len(table["index"]) == n and (table["index"] == np.arange(n)).all()
    st = json.loads((out / store.STATS).read_text())
    assert st["runs"] == n and st["stopping"]["runs_used"] == n
    # recomputed from the written table, independently of the campaign loop
    sc = variant(*SHORT)
    params = uncertainty.resolve(sc)
    safe = mcstats.safe_distance(table, params, sc)
    for text in UNTIL:
        e = stopping.evaluate(stopping.parse_target(text, TIMES), table, safe, TIMES)
        assert e.met and e.rel_halfwidth <= stopping.parse_target(text, TIMES).rel_halfwidth
    # the look before the stop really did not meet them all
    prev = store.load_samples(out, stop["looks"][-2]["runs"])
    ev = [stopping.evaluate(stopping.parse_target(x, TIMES), prev, safe[: len(prev["index"])],
                            TIMES) for x in UNTIL]  # fmt: skip
    assert not stopping.decide(ev)


@pytest.mark.slow
def test_same_stop_whatever_the_workers_and_chunking(tmp_path, reference):
    _, stop, table = reference
    for name, chunk, threads in (("t2", 8, 2), ("c5", 5, 2), ("c24", 24, 1), ("c256", 256, 1)):
        out = _run(tmp_path, name, chunk=chunk, threads=threads)
        got = json.loads((out / store.STOP).read_text())
        assert got["runs_used"] == stop["runs_used"], name
        assert got["targets"] == stop["targets"], name
        assert_tables_identical(_table(out), table)


@pytest.mark.slow
def test_same_stop_after_a_kill_and_resume(tmp_path, reference):
    _, stop, table = reference
    sets = [a for s in SHORT for a in ("--set", s)]
    until = [a for u in UNTIL for a in ("--until", u)]
    args = ["--runs", str(CAP), "--chunk-size", "4", "--seed", str(SEED), "--threads", "1"]
    args += ["--min-runs", str(MIN_RUNS), *sets, *until]
    out = tmp_path / "killed"
    proc = subprocess.Popen(_mc_cmd(*args, "--out", str(out)), stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list((out / "chunks").glob("[0-9]*.npz"))) < 3:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / store.STOP).exists(), "the kill must land before the stop"
    r = subprocess.run(_mc_cmd("--resume", str(out)), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / store.STOP).read_text())["runs_used"] == stop["runs_used"]
    assert_tables_identical(_table(out), table)


def test_a_resumed_stopped_campaign_runs_nothing_more(tmp_path, reference):
    out = _run(tmp_path, "again", chunk=16)
    chunks = sorted(p.name for p in (out / "chunks").glob("[0-9]*.npz"))
    assert runner.run_mc(out, threads=1, progress=False)
    assert sorted(p.name for p in (out / "chunks").glob("[0-9]*.npz")) == chunks


def test_cap_reached_reports_unmet_targets(tmp_path):
    out = _run(tmp_path, "cap", chunk=64, until=("mean:d_rel_m@0.6=0.01%",))
    stop = json.loads((out / store.STOP).read_text())
    assert stop["runs_used"] == CAP and not stop["all_met"]
    assert not stop["targets"][0]["met"]


@pytest.mark.parametrize(
    ("until", "msg"),
    [
        ("mean:d_rell@0.6=1%", "did you mean d_rel"),
        ("p:clearance@0.5<1=10%", "not an analysis time"),
        ("mean:d_rel_m@2=1%", "not an analysis time"),
        ("p_unsafe@0.6=abc", "not a number"),
        ("p_unsafe@0.6=-1%", "positive"),
        ("median:d_rel_m@0.6=1%", "not a target"),
        ("mean:min_clearance_m@0.6=1%", "a window is T0..T1"),
    ],
)
def test_bad_until_is_a_clear_error_and_writes_nothing(tmp_path, capsys, until, msg):
    out = tmp_path / "x"
    sets = [a for s in SHORT for a in ("--set", s)]
    assert main(["mc", *sets, "--until", until, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert msg in err and f"--until {until}" in err and "Traceback" not in err
    assert not out.exists()


# ---------------------------------------------------------------------------
# The rule on streams with known answers


def _stop_on_stream(draw, target, min_runs, cap, rng):
    """Run the rule on an i.i.d. stream: (estimate, ci, n) where it stops."""
    x = draw(rng, cap)
    for n in stopping.check_points(min_runs, cap):
        tab = _stream_table(x[:n])
        e = stopping.evaluate(target, tab, np.full(n, 0.5), (1.0,))
        if e.met or n == cap:
            return e.estimate, e.ci95, n
    raise AssertionError("unreachable")


def _stream_table(x):
    n = len(x)
    return {
        "index": np.arange(n),
        "failed": np.zeros(n, bool),
        "recontact": x < 0.5,
        "d_rel_m": np.stack([x], axis=1),
        "rel_pos_m": np.zeros((n, 1, 3)),
    }


@pytest.mark.parametrize(
    ("kind", "text", "truth", "draw"),
    [
        # a skewed output (lognormal): the mean, stopping at 2%
        (
            "mean",
            "mean:d_rel_m@1=2%",
            np.exp(0.5 * 0.6**2),
            lambda g, n: g.lognormal(0.0, 0.6, n),
        ),  # fmt: skip
        # a small probability, stopping at 20%: P(U < 0.5 * 0.04) with U uniform
        ("p", "p_recontact=20%", 0.02, lambda g, n: g.random(n) / 0.04),
    ],
)
def test_the_rule_does_not_bias_the_estimate(kind, text, truth, draw):
    """Over 400 stopped runs: the mean estimate is within a tenth of the typical
    half-width of the truth (5 standard errors of that mean would already
    exceed it), and the reported 95% intervals cover it in >= 92% of runs
    (95% less 3 standard errors of a 400-run proportion)."""
    target = stopping.parse_target(text, (1.0,))
    rng = np.random.default_rng(12345)
    est, cover, halfw, ns = [], 0, [], []
    for _ in range(400):
        e, ci, n = _stop_on_stream(draw, target, 250, 32000, rng)
        est.append(e)
        cover += ci[0] <= truth <= ci[1]
        halfw.append((ci[1] - ci[0]) / 2)
        ns.append(n)
    assert len(set(ns)) > 1, "the stop must vary between streams for the test to mean anything"
    bias = abs(np.mean(est) - truth)
    assert bias < 0.1 * np.mean(halfw), (bias, np.mean(halfw))
    assert cover / 400 >= 0.92
