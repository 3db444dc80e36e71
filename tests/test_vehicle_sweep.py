"""`sepmj sweep` and `sepmj compare` on a vehicle scenario (the packaged fairing):
grid keys by name, the table per pair (one column per pair and output), a
pair-qualified --event, P(unsafe) against each pair's safe distance, the same
table whatever the chunking and threads, bad input, and the per-pair report.

Reduced size: 4 samples (Monte Carlo) or 2P + 1 = 9 runs (FOSM) per point, runs cut
to 0.8 s (as tests/test_vehicle_stats.py).
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from scipy.stats import norm

from sepmj.cli.main import main
from sepmj.uq import store
from tests.test_vehicle_stats import EVENT, LEFT, PAIRS, SETS

TORQUE = "joints.hinge_left.torque_n_m"
GRID = ["--grid", f"{TORQUE}=1200,1800"]
EVENTS = ["--event", EVENT, "--event", "recontact"]


def _sweep(out, *args) -> None:
    rc = main(["sweep", "fairing", *SETS, *GRID, *EVENTS, *args, "--out", str(out), "--quiet"])
    assert rc == 0


@pytest.fixture(scope="module")
def mc_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("vsweep") / "mc"
    _sweep(out, "--method", "mc", "--runs", "4", "--chunk-size", "2", "--threads", "1",
           "--seed", "7", "--target", "0.5")  # fmt: skip
    return out


@pytest.fixture(scope="module")
def fosm_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("vsweep") / "fosm"
    rc = main(["sweep", "fairing", *SETS, "--grid", f"{TORQUE}=1200", *EVENTS,
               "--threads", "1", "--out", str(out), "--quiet"])  # fmt: skip
    assert rc == 0
    return out


def test_mc_sweep_table_has_one_column_per_pair_and_output(mc_sweep):
    with open(mc_sweep / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert [float(r[TORQUE]) for r in rows] == [1200.0, 1800.0]
    for p in PAIRS:
        for c in ("d_rel_mean@0.5", "clearance_minus3sigma@0.8", "clearance_plus3sigma@0.8",
                  "p_unsafe@0.8", "p_unsafe_hi95@0.5", "min_clearance_mean", "p_recontact",
                  "p_recontact_hi95"):  # fmt: skip
            assert f"{p}:{c}" in rows[0], c
            assert rows[0][f"{p}:{c}"] != ""
    assert {f"p:{EVENT}", "p:any:recontact", "any:p_recontact"} <= set(rows[0])
    assert not any(k.startswith("d_rel_mean@") or k == "p_unsafe@0.8" for k in rows[0])
    res = json.loads((mc_sweep / "sweep.json").read_text())
    assert res["format"] == "vehicle" and res["pairs"] == list(PAIRS)
    assert res["events"] == [EVENT, "any:recontact"]
    assert (mc_sweep / "p_unsafe.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_mc_sweep_rows_are_each_points_campaign(mc_sweep):
    res = json.loads((mc_sweep / "sweep.json").read_text())
    ps = []
    for r, torque in zip(res["points"], (1200.0, 1800.0), strict=True):
        d = mc_sweep / r["dir"]
        cfg = store.CampaignConfig.load(d)
        sc = store.campaign_scenario(d, cfg)
        assert next(j for j in sc.joints if j.name == "hinge_left").torque_n_m == torque
        st = json.loads((d / "stats.json").read_text())
        table = store.load_samples(d)
        ok = ~table["failed"].astype(bool)
        assert r["runs"] == 4 and ok.all()
        for p in PAIRS:
            e, s = r["pairs"][p], st["pairs"][p]
            assert e["clearance_m"]["0.8"]["mean"] == s["clearance_m"]["0.8"]["mean"]
            assert e["p_recontact"]["p"] == s["p_recontact"]["p"]
            # P(unsafe): the pair's safe measure (clearance) under its safe distance
            c = table[f"{p}.clearance_at_m"][:, 1]
            assert e["p_unsafe"]["0.8"]["p"] == float(np.mean(c < e["safe_distance_m"]))
        # the pair-qualified event, counted from the samples themselves
        pe = r["p_events"][EVENT]
        c = table[f"{LEFT}.clearance_at_m"][:, 1]
        assert pe["p"] == float(np.mean(c < 0.45)) and pe["count"] == int((c < 0.45).sum())
        assert r["p_events"]["any:recontact"]["p"] == float(np.mean(table["recontact"]))
        ps.append(pe["p"])
        # 4 runs cannot show P(unsafe) <= 0.5 at 95 %: the target is not met
        assert r["meets_target"] is False
    # a stiffer left hinge spring opens the left half faster: fewer runs under 0.45 m
    assert ps[0] > ps[1]


@pytest.mark.slow
def test_mc_sweep_is_the_same_whatever_the_chunking_and_threads(mc_sweep, tmp_path):
    other = tmp_path / "mc4"
    _sweep(other, "--method", "mc", "--runs", "4", "--chunk-size", "4", "--threads", "2",
           "--seed", "7", "--target", "0.5")  # fmt: skip
    assert (other / "sweep.csv").read_text() == (mc_sweep / "sweep.csv").read_text()
    for k in ("000", "001"):
        a = store.load_samples(mc_sweep / "points" / k)
        b = store.load_samples(other / "points" / k)
        for key in a:
            assert np.asarray(a[key]).tobytes() == np.asarray(b[key]).tobytes(), key


def test_fosm_sweep_per_pair_in_the_normal_law(fosm_sweep):
    res = json.loads((fosm_sweep / "sweep.json").read_text())
    (r,) = res["points"]
    st = json.loads((fosm_sweep / r["dir"] / "stats.json").read_text())
    assert st["format"] == "vehicle" and r["ok"]
    q = st["quantities"][f"{LEFT}:clearance@0.8"]
    assert r["p_events"][EVENT]["p"] == pytest.approx(norm.cdf((0.45 - q["mean"]) / q["std"]))
    e = r["pairs"][LEFT]
    assert e["p_unsafe"]["0.8"]["p"] == pytest.approx(norm.cdf((5.0 - q["mean"]) / q["std"]))
    assert (
        e["clearance_m"]["0.8"]["plus3sigma"]
        == st["pairs"][LEFT]["clearance_m"]["0.8"]["plus3sigma"]
    )
    header = (fosm_sweep / "sweep.csv").read_text().splitlines()[0].split(",")
    assert sum(h.startswith(f"{LEFT}:") for h in header) == 2 * 9 + 3 + 3


@pytest.mark.parametrize(
    "args, says",
    [
        (["--event", "payload-fairng_left:recontact"], "payload-fairing_left"),
        (["--event", f"{LEFT}:rel_x@0.5<1"], "not a pair quantity"),  # rel_angle@T is one
        (["--event", "clearance@0.8<1"], "name their pair"),
        (["--grid", "bodies.fairing_left.mass=100,110"], "bodies.fairing_left.mass_kg"),
        (["--grid", "spring.stiffness_n_m=1,2"], "not a numeric key of vehicle 'fairing'"),
        (["--grid", "bodies.fairing_left.mass_kg=100,-1"], "bodies.fairing_left.mass_kg=-1"),
    ],
)
def test_sweep_bad_pair_input_exits_2_and_writes_nothing(tmp_path, capsys, args, says):
    out = tmp_path / "bad"
    grid = [] if args[0] == "--grid" else GRID
    assert main(["sweep", "fairing", *SETS, *grid, *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err and "Traceback" not in err, err
    assert not out.exists()


def test_compare_a_vehicle_pair_by_pair(fosm_sweep, mc_sweep, tmp_path, capsys):
    f, m = fosm_sweep / "points" / "000", mc_sweep / "points" / "000"  # both at 1200 N m
    out = tmp_path / "cmp"
    assert main(["compare", str(f), str(m), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    c = json.loads((out / "comparison.json").read_text())
    fs, ms = (json.loads((d / "stats.json").read_text()) for d in (f, m))
    assert c["format"] == "vehicle" and list(c["pairs"]) == list(PAIRS)
    assert c["reference"] is None
    row = c["pairs"][LEFT]["outputs"]["clearance_m@0.8"]
    assert row["fosm"][1] == fs["pairs"][LEFT]["clearance_m"]["0.8"]["mean"]
    assert row["mc"][2] == ms["pairs"][LEFT]["clearance_m"]["0.8"]["plus3sigma"]
    mf, mm = row["fosm"][1], row["mc"][1]
    assert row["mean_diff_pct"] == pytest.approx(100 * (mf - mm) / mm)
    assert c["p_recontact_mc"] == ms["p_recontact"]
    for p in PAIRS:
        assert f"## Pair `{p}`" in text and f"`{p}:clearance@0.8`" in text
    assert "paper" not in text.lower() and "Table" not in text
    assert (out / "report.md").read_text() == text.removesuffix("\n")
    assert (out / "envelope_compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # campaigns of different pairs: exit 2, one paragraph, nothing written
    fewer = tmp_path / "fewer"
    fewer.mkdir()
    fs["pairs"].pop(LEFT)
    (fewer / "stats.json").write_text(json.dumps(fs))
    bad = tmp_path / "bad"
    assert main(["compare", str(fewer), str(m), "--out", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "same vehicle" in err
    assert not bad.exists()


def test_an_interrupted_vehicle_sweep_resumes_to_the_same_table(mc_sweep, tmp_path):
    import shutil

    out = tmp_path / "resumed"
    shutil.copytree(mc_sweep, out)
    last = out / "points" / "001"
    for f in (last / "stats.json", last / "samples.npz", out / "sweep.json", out / "sweep.csv"):
        f.unlink()
    sorted((last / "chunks").glob("[0-9]*.npz"))[-1].unlink()
    assert main(["sweep", "--resume", str(out), "--target", "0.5", "--quiet"]) == 0
    assert (out / "sweep.csv").read_text() == (mc_sweep / "sweep.csv").read_text()
    assert not (last / "envelope.png").exists()  # a vehicle's campaign: no paper figures
