"""Every statistic on a pair: mc, fosm, reliability (FORM, IS) and sensitivity of a
vehicle scenario (the packaged fairing), on outputs qualified by a pair.

Reduced size: a few samples of runs cut to 0.8 s (analysis times 0.5 and 0.8 s),
so that each command runs in seconds.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.core.errors import SepmjError
from sepmj.uq import fosm, quantities, runner, stopping, store, uncertainty, vehicle, vmcstats
from sepmj.uq.mcstats import safe_distance

SHORT = ["analysis.end_after_release_s=0.8", "analysis.times_after_release_s=[0.5,0.8]"]
SETS = [a for s in SHORT for a in ("--set", s)]
PAIRS = (
    "payload-fairing_left",
    "payload-fairing_right",
    "upper-fairing_left",
    "upper-fairing_right",
)
LEFT = "payload-fairing_left"
# nominal clearance of the left half to the payload at +0.8 s is about 0.46 m.
# The threshold: fairing's limit state is step-quantized (its hinges release at
# an angle found at a step's start), so FORM's line search meets small jumps
# near some thresholds; at 0.45 m it met one once the vehicle engine read its
# loads at mid-step velocities (0.455 m took 531 runs against 198 before), at
# 0.44 m it converges in 72 runs before and after.
THRESHOLD_M = 0.44
EVENT = f"{LEFT}:clearance@0.8<{THRESHOLD_M}"


@pytest.fixture(scope="module")
def fairing():
    return scenario.load("fairing", SHORT)


# ---------------------------------------------------------------- the grammar


def test_pair_quantities_parse(fairing):
    q = quantities.parse_quantity(f"{LEFT}:d_rel@0.8", fairing)
    assert (q.pair, q.name, q.column) == (LEFT, "d_rel", f"{LEFT}.d_rel_m")
    assert (q.index, q.time_s) == (1, 0.8)
    q = quantities.parse_quantity("upper-fairing_right:clearance@0.5", fairing)
    assert (q.column, q.index) == ("upper-fairing_right.clearance_at_m", 0)
    assert quantities.parse_quantity(f"{LEFT}:min_clearance", fairing).column == (
        f"{LEFT}.min_clearance_m"
    )
    assert quantities.parse_quantity(f"{LEFT}:t_reach@safe", fairing).unit == "s"
    # B-A names the pair A-B
    assert quantities.parse_quantity("fairing_left-payload:min_clearance", fairing).pair == LEFT
    paths = [d.path for d in fairing.dispersions]
    ev = quantities.parse_event(f"{LEFT}:recontact", fairing, paths)
    assert ev.quantity.column == f"{LEFT}.min_clearance_m" and ev.below
    ev = quantities.parse_event("any:recontact", fairing, paths)
    assert ev.quantity.column == "any.min_clearance_m"
    assert quantities.parse_event("recontact", fairing, paths).text == "any:recontact"
    ev = quantities.parse_event(EVENT, fairing, paths)
    assert (ev.threshold, ev.below, ev.quantity.index) == (THRESHOLD_M, True, 1)
    ev = quantities.parse_event(f"{LEFT}:clearance@0.8<safe", fairing, paths)
    assert ev.threshold == 5.0  # the pair's safe distance


@pytest.mark.parametrize(
    "text, says",
    [
        ("nope:min_clearance", "pairs: payload-fairing_left, payload-fairing_right"),
        ("min_clearance", "name their pair"),
        (f"{LEFT}:rel_x@0.5", "not a pair quantity"),  # rel_angle@T is one (issue 31)
        (f"{LEFT}:d_rel@3", "not an analysis time"),
    ],
)
def test_bad_pair_quantity(fairing, text, says):
    with pytest.raises(SepmjError, match=says):
        quantities.parse_quantity(text, fairing)


def test_paper_quantities_unchanged(paper):
    q = quantities.parse_quantity("clearance@0.6", paper)
    assert (q.text, q.column, q.pair) == ("clearance@0.6", "clearance_at_m", None)
    assert quantities.parse_event("recontact", paper, []).text == "recontact"


def test_dispersions_resolve_by_name(fairing):
    params = uncertainty.resolve(fairing)
    assert [q.path for q in params][:2] == [
        "joints.hinge_left.torque_n_m",
        "joints.hinge_right.torque_n_m",
    ]
    assert params[0].nominal == 1500.0 and params[3].nominal == 120.0


# ---------------------------------------------------------------- Monte Carlo


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    """Six samples in chunks of 3 (in one go) and of 5 (one chunk, then --resume)."""
    base = tmp_path_factory.mktemp("vmc")
    a, b = base / "c3", base / "c5"
    rc = main(["mc", "fairing", *SETS, "--runs", "6", "--chunk-size", "3", "--threads", "1",
               "--seed", "7", "--out", str(a), "--quiet"])  # fmt: skip
    assert rc == 0
    store.prepare(b, "fairing", SHORT, "mc", 6, 7, 5)
    assert not runner.run_mc(b, threads=1, progress=False, max_chunks=1)
    assert main(["mc", "--resume", str(b), "--threads", "1", "--quiet"]) == 0
    return a, b


def test_mc_table_has_one_column_per_pair_and_output(campaigns):
    out, _ = campaigns
    with np.load(out / store.SAMPLES_NPZ) as z:
        table = {k: z[k] for k in z.files}
    for p in PAIRS:
        assert table[f"{p}.d_rel_m"].shape == (6, 2)
        assert table[f"{p}.clearance_at_m"].shape == (6, 2)
        for f in ("min_clearance_m", "recontact", "t_reach_safe_s", "d_rel_end_m"):
            assert table[f"{p}.{f}"].shape == (6,)
    assert table["inputs"].shape == (6, 4)
    with open(out / store.SAMPLES_CSV) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6
    for p in PAIRS:
        for c in ("d_rel_m@0.5", "d_rel_m@0.8", "clearance_m@0.8", "min_clearance_m",
                  "recontact", "t_reach_safe_s"):  # fmt: skip
            assert f"{p}.{c}" in rows[0]
    assert "in:joints.hinge_left.torque_n_m" in rows[0]
    assert "in:bodies.fairing_left.mass_kg" in rows[0]


def test_mc_stats_per_pair(campaigns):
    out, _ = campaigns
    st = json.loads((out / store.STATS).read_text())
    assert set(st["pairs"]) == set(PAIRS)
    e = st["pairs"][LEFT]
    assert e["clearance_m"]["0.8"]["n"] == 6 and e["clearance_m"]["0.8"]["std"] > 0
    assert "percentiles" in e["min_clearance_m"]
    assert e["p_recontact"]["n"] == 6
    assert st["p_recontact"]["n"] == 6  # any pair
    assert f"{LEFT}:clearance@0.8" in st["quantities"]


def test_mc_chunking_and_resume_bit_identical(campaigns):
    a, b = campaigns
    with np.load(a / store.SAMPLES_NPZ) as za, np.load(b / store.SAMPLES_NPZ) as zb:
        assert set(za.files) == set(zb.files)
        for k in za.files:
            assert za[k].tobytes() == zb[k].tobytes(), k


def test_failed_samples_are_counted_with_their_inputs(campaigns, fairing, tmp_path):
    out, _ = campaigns
    table = store.load_samples(out)
    table["failed"] = table["failed"].copy()
    table["failed"][1] = True
    table["fail_reason"] = table["fail_reason"].copy()
    table["fail_reason"][1] = "state not finite (diverged)"
    for k in [k for k in table if k.startswith(LEFT + ".") and table[k].dtype != bool]:
        table[k] = table[k].astype(float)  # a failed world's readings are NaN
        table[k][1] = np.nan
    params = uncertainty.resolve(fairing)
    st = vmcstats.mc_stats(table, params, fairing, store.CampaignConfig.load(out))
    assert st["failed"] == 1
    (f,) = st["failed_samples"]
    assert f["index"] == 1 and set(f["inputs"]) == {q.path for q in params}
    assert st["pairs"][LEFT]["min_clearance_m"]["n"] == 5
    assert st["pairs"][LEFT]["p_recontact"]["n"] == 5
    vehicle.write_csv(tmp_path / "s.csv", table, params, fairing)
    with open(tmp_path / "s.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert rows[1]["failed"] == "1" and rows[1]["fail_reason"] == "state not finite (diverged)"


def test_until_takes_pair_targets(campaigns, fairing):
    out, _ = campaigns
    table = store.load_samples(out)
    params = uncertainty.resolve(fairing)
    safe = safe_distance(table, params, fairing)
    times = tuple(fairing.analysis.times_after_release_s)
    for text in (f"mean:{LEFT}:clearance@0.8=50%", f"p:{EVENT}=100%", "p_recontact=50%"):
        t = stopping.parse_target(text, times, fairing)
        ev = stopping.evaluate(t, table, safe, times)
        assert ev.runs == 6
    with pytest.raises(SepmjError, match="vehicle's targets"):
        stopping.parse_target("p_unsafe@0.8=10%", times, fairing)
    with pytest.raises(SepmjError, match="not a pair"):
        stopping.parse_target("mean:nope:min_clearance=1%", times, fairing)


# ---------------------------------------------------------------- FOSM, reliability, sensitivity


def test_fosm_per_pair(tmp_path, capsys):
    out = tmp_path / "fosm"
    assert main(["fosm", "fairing", *SETS, "--threads", "1", "--out", str(out)]) == 0
    assert LEFT in capsys.readouterr().out
    st = json.loads((out / "stats.json").read_text())
    assert st["runs"] == 9 and set(st["pairs"]) == set(PAIRS)
    c = st["pairs"][LEFT]["clearance_m"]["0.8"]
    assert c["std"] > 0 and abs(sum(c["importance"].values()) - 1) < 1e-9
    assert st["quantities"][f"{LEFT}:d_rel@0.8"]["mean"] > 0


@pytest.mark.parametrize("method", ["form", "is"])
def test_reliability_on_a_pair_event(tmp_path, capsys, method):
    out = tmp_path / method
    extra = ["--runs", "8"] if method == "is" else []
    rc = main(["reliability", "fairing", *SETS, "--threads", "1", "--out", str(out),
               "--method", method, "--event", EVENT, *extra])  # fmt: skip
    assert rc == 0
    assert LEFT in capsys.readouterr().out
    r = json.loads((out / "reliability.json").read_text())
    assert r["event"] == EVENT and 0 < r["p"] < 1 and r["failed"] == 0
    assert set(r["design_point"]) == {d.path for d in scenario.load("fairing").dispersions}
    if method == "is":
        assert r["is"]["runs"] == 8 and r["ci95"] is not None
        return
    # the design point replays with its inputs: it lies on the limit state
    dp = tmp_path / "dp"
    rc = main(["simulate", "--from", str(out), "--design-point", "--out", str(dp), "--quiet"])
    assert rc == 0
    s = json.loads((dp / "summary.json").read_text())
    assert s["design_point"]["inputs"] == r["design_point"]
    pair = next(p for p in s["pairs"] if p["name"] == LEFT)
    assert abs(pair["clearance_at_m"][1] - THRESHOLD_M) < 1e-3


def test_sensitivity_on_a_pair_quantity(tmp_path, capsys):
    out = tmp_path / "sobol"
    rc = main(["sensitivity", "fairing", *SETS, "--threads", "1", "--out", str(out),
               "--runs", "12", "--output", f"{LEFT}:clearance@0.8"])  # fmt: skip
    assert rc == 0
    assert LEFT in capsys.readouterr().out
    r = json.loads((out / "sensitivity.json").read_text())
    o = r["outputs"][f"{LEFT}:clearance@0.8"]
    assert set(o["first_order"]) == {d.path for d in scenario.load("fairing").dispersions}
    assert o["fosm_importance"] is not None


@pytest.mark.parametrize(
    "argv",
    [
        ["reliability", "--method", "form", "--event", "payload-fairng_left:recontact"],
        ["sensitivity", "--runs", "12", "--output", "nope:min_clearance"],
        ["mc", "--runs", "2", "--until", "mean:nope:min_clearance=1%"],
    ],
)
def test_bad_pair_exits_2_with_one_line(tmp_path, capsys, argv):
    out = tmp_path / "bad"
    rc = main([argv[0], "fairing", *SETS, "--out", str(out), *argv[1:]])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "payload-fairing_left" in err
    assert not out.exists()


def test_a_dispersion_the_engine_takes_the_same_everywhere_is_refused(tmp_path, capsys):
    lat = '[[dispersions]]\npath = "environment.latitude_deg"\nlaw = "normal"\nthree_sigma = 1.0'
    f = tmp_path / "fairing_lat.toml"
    f.write_text(scenario.resolve("fairing").read_text() + "\n" + lat + "\n")
    out = tmp_path / "mc"
    assert main(["mc", str(f), *SETS, "--runs", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "environment.latitude_deg" in err
    assert not out.exists()
    with pytest.raises(SepmjError, match="same in every world"):
        fosm.run_fosm(scenario.load(f, SHORT), nthread=1)
