"""Tables queried outside their grids are counted, reported, and with
--strict-tables an error (issue #22 §2).

* The count: a run's fraction of steps outside the payload's Mach table (cut
  below the flight Mach) equals the share of its traced steps (trace row =
  step) whose Mach is beyond the grid's end; the queried range is the traced
  one; the paper case gives all zeros; a value exactly at a grid end is
  inside; a failed world is counted no further; the wind profile's altitude
  and the wake's Mach table are counted too.
* The batch engine and `Engine.run(reference=True)` count the same, and a
  campaign's columns do not depend on its chunking.
* summary.json and the `simulate` console carry it; the Monte Carlo
  stats.json reports the share of samples affected and the worst sample,
  samples.npz and samples.csv the per-sample fractions, the `mc` console a
  warning; a campaign without the columns still loads.
* `--strict-tables` (every scenario-taking command) and
  `analysis.strict_tables`: exit 2, one paragraph naming the file, the key,
  the extreme, the grid and the fraction, nothing written.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from sepmj.cli.common import STRICT_TABLES_SET
from sepmj.cli.main import build_parser, main
from sepmj.core import scenario
from sepmj.core.errors import ScenarioError
from sepmj.sim import engine, stepforces, tablerange
from sepmj.uq import mc, mcstats, runner, store

# Fractions are counts over counts: the traced share and the counter's agree to
# the rounding of one division.
FRACTION_TOL = 1e-12
# The payload's Mach table cut to its rows up to this Mach (the paper case
# separates at Mach 1.5 and slows to about 0.6 in 3 s).
CUT_MACH = 1.2
# Per-world dispersion of the separation Mach around the cut, so that some
# Monte Carlo samples stay inside the cut table and some do not.
MACH_SPREAD = 0.15
TIMESTEP = 0.004  # the paper case's step: trace every step with it


def _cut_payload_text(text: str) -> str:
    """paper.toml with [aero.payload]'s tables cut to the Mach rows <= CUT_MACH."""
    a = scenario.load().aero.payload
    keep = [i for i, m in enumerate(a.mach) if m <= CUT_MACH]

    def arr(v):
        return "[" + ", ".join(arr(x) if isinstance(x, tuple) else repr(x) for x in v) + "]"

    lines = ["[aero.payload]"]
    lines += [f"{k} = {getattr(a, k)!r}" for k in ("ref_area_m2", "ref_length_m", "moment_ref_m")]
    lines.append(f"ca_scale = {a.ca_scale!r}")
    lines.append(f"alpha_deg = {arr(a.alpha_deg)}")
    for k in ("mach", "cmq", "clp", "cl0", "ca", "cn", "cm"):
        lines.append(f"{k} = {arr(tuple(getattr(a, k)[i] for i in keep))}")
    start = text.index("\n[aero.payload]") + 1
    end = text.index("\n[", start) + 1
    return text[:start] + "\n".join(lines) + "\n\n" + text[end:]


def _scenario_file(tmp_path, name="cut", mach_dispersion=False):
    text = scenario.packaged_scenario_path().read_text()
    text = text.replace('name = "paper"', f'name = "{name}"', 1)
    text = _cut_payload_text(text)
    if mach_dispersion:
        text = re.sub(r"(?m)^mach = 1\.5 ", f"mach = {CUT_MACH} ", text, count=1)
        text += (
            '\n[[dispersions]]\npath = "separation.mach"\nlaw = "uniform"\n'
            f"half_width = {MACH_SPREAD}\n"
        )
    f = tmp_path / f"{name}.toml"
    f.write_text(text)
    return f


@pytest.fixture(scope="module")
def cut(tmp_path_factory):
    """The cut scenario file and its traced nominal run (one trace row per step)."""
    f = _scenario_file(tmp_path_factory.mktemp("cut"))
    sc = scenario.load(f, [f"analysis.trace_interval_s={TIMESTEP}"])
    assert sc.integration.timestep_s == TIMESTEP
    assert sc.aero.payload.mach[-1] == CUT_MACH and len(sc.aero.payload.ca) < 11
    return f, sc, engine.Engine(sc, 1).run(trace=True)


def test_paper_case_uses_every_table_inside_its_grid(paper):
    res = engine.Engine(paper, 1).run()
    keys = [a.key for a in tablerange.axes(paper)]
    assert keys == [
        "aero.booster.mach",
        "aero.booster.alpha_deg",
        "aero.payload.mach",
        "aero.payload.alpha_deg",
        "environment.wind_profile.altitude_m",  # the paper case's wind is on (calm)
    ]
    assert sorted(res.table_outside_fraction) == sorted(keys)
    for k in keys:
        assert res.table_outside_fraction[k].tolist() == [0.0], k
        assert res.table_queried_range[k].shape == (1, 2)
    lo, hi = res.table_queried_range["aero.payload.mach"][0]
    assert 0.5 < lo < hi and abs(hi - 1.5) < 0.01


def test_fraction_is_the_traced_share_of_steps_beyond_the_grid(cut):
    _f, sc, res = cut
    tr = res.trace.arrays()
    mach = tr["mach_payload"][:, 0]
    nsteps = round(sc.analysis.end_after_release_s / TIMESTEP)
    assert len(mach) == nsteps + 1  # a trace row per step, the last included
    want = float(np.mean(mach > CUT_MACH))
    got = float(res.table_outside_fraction["aero.payload.mach"][0])
    assert 0.05 < want < 0.95  # the run crosses the cut
    assert abs(got - want) <= FRACTION_TOL
    np.testing.assert_array_equal(
        res.table_queried_range["aero.payload.mach"][0], [mach.min(), mach.max()]
    )
    # the booster's table is whole, and the incidence stays inside
    for k in ("aero.booster.mach", "aero.booster.alpha_deg", "aero.payload.alpha_deg"):
        assert res.table_outside_fraction[k][0] == 0.0, k
    alpha = np.degrees(tr["alpha_payload"][:, 0])
    np.testing.assert_allclose(
        res.table_queried_range["aero.payload.alpha_deg"][0], [alpha.min(), alpha.max()]
    )


def test_a_grid_end_is_inside_and_failed_worlds_count_no_further(paper):
    c = tablerange.Counter(paper, 3)
    j = {a.key: i for i, a in enumerate(c.axes)}
    diag = np.zeros((3, len(stepforces.OUT_COLUMNS)))
    grid = paper.aero.payload.mach
    col = stepforces.OUT["mach_payload"]
    diag[:, stepforces.OUT["mach_booster"]] = 1.0
    diag[:, [stepforces.OUT[f"alt_{b}_m"] for b in ("booster", "payload", "chute")]] = 500.0
    diag[:, col] = [grid[0], grid[-1], np.nextafter(grid[-1], np.inf)]
    c.update(diag, np.array([False, False, False]))
    c.update(diag, np.array([False, False, True]))  # world 2 failed: not counted
    assert c.steps.tolist() == [2, 2, 1]
    assert c.outside[:, j["aero.payload.mach"]].tolist() == [0, 0, 1]
    frac, rng = c.result()
    assert frac["aero.payload.mach"].tolist() == [0.0, 0.0, 1.0]
    assert rng["aero.payload.mach"][2, 1] > grid[-1]
    # any of the three mass points' altitudes outside the wind profile counts
    diag[0, stepforces.OUT["alt_chute_m"]] = paper.environment.wind_profile.altitude_m[-1] + 1
    c.update(diag, np.zeros(3, bool))
    assert c.outside[:, j["environment.wind_profile.altitude_m"]].tolist() == [1, 0, 0]


def test_wind_altitude_and_wake_mach_are_counted(tmp_path):
    # the paper case climbs from 517 m to about 1.1 km in 3 s
    sc = scenario.load(
        "wake",
        [
            "environment.wind_profile.altitude_m=[0.0, 800.0]",
            "aero.wake.mach=[0.0, 1.0]",
            "aero.wake.spread_factor=[1.0, 1.0]",
            f"analysis.trace_interval_s={TIMESTEP}",
        ],
    )
    res = engine.Engine(sc, 1).run(trace=True)
    tr = res.trace.arrays()
    f = res.table_outside_fraction
    wake = float(np.mean(tr["mach_payload"][:, 0] > 1.0))
    assert 0 < wake < 1 and abs(f["aero.wake.mach"][0] - wake) <= FRACTION_TOL
    # altitude from the bodies' frame origins: within a few steps of the mass
    # points' (the payload's structure CoM is a metre from its origin)
    z = np.max([tr[f"{b}_pos"][:, 0, 2] for b in ("booster", "payload", "chute")], axis=0)
    alt = float(np.mean(z > 800.0))
    assert 0 < alt < 1 and abs(f["environment.wind_profile.altitude_m"][0] - alt) < 0.02
    assert res.table_queried_range["environment.wind_profile.altitude_m"][0, 1] > 800.0
    # no wind: its profile is not an axis at all
    calm = scenario.load(None, ["environment.wind=false"])
    assert "environment.wind_profile.altitude_m" not in [a.key for a in tablerange.axes(calm)]


def test_batch_and_reference_engines_count_the_same(cut):
    _f, sc, _res = cut
    mach = np.array([1.1, 1.25, 1.4])
    ov = {"separation.mach": mach}
    fast = engine.Engine(sc, 3, ov, nthread=2).run()
    ref = engine.Engine(sc, 3, ov).run(reference=True)
    for k, v in fast.table_outside_fraction.items():
        np.testing.assert_array_equal(v, ref.table_outside_fraction[k], err_msg=k)
        np.testing.assert_array_equal(
            fast.table_queried_range[k], ref.table_queried_range[k], err_msg=k
        )
    f = fast.table_outside_fraction["aero.payload.mach"]
    assert f[0] == 0.0 and 0 < f[1] < f[2] < 1
    # a world alone counts as it does in the batch (chunking)
    one = engine.Engine(sc, 1, {"separation.mach": mach[1:2]}).run()
    assert one.table_outside_fraction["aero.payload.mach"][0] == f[1]


def test_summary_json_and_console(cut, tmp_path, capsys):
    f, _sc, _res = cut
    out = tmp_path / "sim"
    assert main(["simulate", str(f), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    e = s["tables_outside_grid"]["aero.payload.mach"]
    assert 0 < e["fraction_of_steps"] < 1 and e["grid"] == [0.2, CUT_MACH]
    assert e["queried"][1] > CUT_MACH and e["unit"] == ""
    assert s["tables_outside_grid"]["aero.booster.mach"]["fraction_of_steps"] == 0.0
    assert s["tables_outside_grid"]["aero.payload.alpha_deg"]["grid"] == [0.0, 180.0]
    lines = [x for x in err.splitlines() if x.startswith("warning:")]
    assert len(lines) == 1, err
    pct = f"{100 * e['fraction_of_steps']:.3g}%"
    assert "aero.payload.mach queried up to 1.5" in lines[0]
    assert f"outside its grid [0.2, {CUT_MACH:g}] in {pct} of steps" in lines[0]
    assert "--strict-tables makes this an error" in lines[0]
    # all inside: no warning
    assert main(["simulate", "--out", str(tmp_path / "paper"), "--quiet"]) == 0
    assert "warning" not in capsys.readouterr().err


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("mc")
    f = _scenario_file(d, "cutmc", mach_dispersion=True)
    out = d / "mc"
    rc = main(["mc", str(f), "--runs", "20", "--chunk-size", "7", "--seed", "3",
               "--threads", "1", "--out", str(out), "--no-progress"])  # fmt: skip
    assert rc == 0
    return f, out


def test_mc_reports_the_share_of_samples_and_the_worst(campaign, capsys):
    _f, out = campaign
    st = json.loads((out / "stats.json").read_text())
    e = st["tables_outside_grid"]["aero.payload.mach"]
    with np.load(out / "samples.npz") as z:
        frac = z["table_outside:aero.payload.mach"]
        rng = z["table_queried:aero.payload.mach"]
        assert frac.shape == (20,) and rng.shape == (20, 2)
        assert z["failed"].sum() == 0
    k = int((frac > 0).sum())
    assert 0 < k < 20  # some samples separate below the cut
    assert e["samples_affected"] == k and e["n"] == 20 and e["share_of_samples"] == k / 20
    w = e["worst_sample"]
    assert w["index"] == int(np.argmax(frac)) and w["fraction_of_steps"] == frac.max()
    assert w["queried"] == rng[w["index"]].tolist() and e["grid"] == [0.2, CUT_MACH]
    assert st["tables_outside_grid"]["aero.booster.mach"]["samples_affected"] == 0
    assert st["tables_outside_grid"]["aero.booster.mach"]["worst_sample"] is None
    head = (out / "samples.csv").read_text().splitlines()[0].split(",")
    assert "table_outside:aero.payload.mach" in head
    assert "table_queried:aero.payload.mach:max" in head


def test_mc_console_warns(tmp_path, capsys):
    f = _scenario_file(tmp_path, "cutmc", mach_dispersion=True)
    args = ["--runs", "6", "--seed", "3", "--threads", "1", "--no-progress"]
    for x in ("analysis.end_after_release_s=0.6", "analysis.times_after_release_s=[0.6]"):
        args += ["--set", x]
    assert main(["mc", str(f), *args, "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    st = json.loads((tmp_path / "a" / "stats.json").read_text())
    e = st["tables_outside_grid"]["aero.payload.mach"]
    assert e["samples_affected"] > 0
    line = [x for x in err.splitlines() if x.startswith("warning:")]
    assert len(line) == 1, err
    assert f"{e['samples_affected']} of 6 samples" in line[0]
    assert f"sample {e['worst_sample']['index']}:" in line[0] and "aero.payload.mach" in line[0]


def test_campaign_columns_do_not_depend_on_chunking(campaign, tmp_path):
    f, out = campaign
    other = tmp_path / "c4"
    assert main(["mc", str(f), "--runs", "20", "--chunk-size", "4", "--seed", "3",
                 "--threads", "1", "--out", str(other), "--quiet"]) == 0  # fmt: skip
    with np.load(out / "samples.npz") as a, np.load(other / "samples.npz") as b:
        keys = [k for k in a.files if k.startswith("table_")]
        assert len(keys) == 10 and sorted(keys) == sorted(k for k in b.files if "table_" in k)
        for k in keys:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_a_campaign_without_the_columns_still_loads(campaign, tmp_path):
    import shutil

    _f, src = campaign
    out = tmp_path / "old"
    shutil.copytree(src, out)
    chunks = sorted((out / store.CHUNKS).glob("*.npz"))
    for p in chunks[:1]:  # the first chunk as an older sepmj wrote it; the rest newer
        with np.load(p) as z:
            old = {k: z[k] for k in z.files if not k.startswith("table_")}
        np.savez(p, **old)
    table = store.load_samples(out)
    assert not any(k.startswith("table_") for k in table) and len(table["index"]) == 20
    cfg = store.CampaignConfig.load(out)
    params = store.plan(out).params
    sc = store.campaign_scenario(out, cfg)
    assert mcstats.mc_stats(table, params, sc, cfg)["tables_outside_grid"] == {}
    runner.finish_mc(out, cfg, sc, params)  # samples.npz, csv and stats rewritten
    assert main(["record", str(out), "--out", str(tmp_path / "c.rrd")]) == 0
    assert main(["simulate", "--from", str(out), "--sample", "2", "--out",
                 str(tmp_path / "replay"), "--quiet"]) == 0  # fmt: skip


def _error_paragraph(capsys) -> str:
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err and not cap.out
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    return lines[0]


def test_strict_tables_simulate_exits_2_and_writes_nothing(cut, tmp_path, capsys):
    f, _sc, res = cut
    out = tmp_path / "sim"
    assert main(["simulate", str(f), "--strict-tables", "--out", str(out)]) == 2
    msg = _error_paragraph(capsys)
    assert msg.startswith(f"sepmj: error: scenario {f}: analysis.strict_tables: ")
    hi = res.table_queried_range["aero.payload.mach"][0, 1]
    pct = f"{100 * res.table_outside_fraction['aero.payload.mach'][0]:.3g}%"
    assert f"aero.payload.mach queried up to {hi:.4g} outside its grid [0.2, {CUT_MACH:g}]" in msg
    assert f"in {pct} of steps" in msg
    assert not out.exists()
    # the scenario key does the same; the paper case passes strict
    strict = ["--set", "analysis.strict_tables=true"]
    assert main(["simulate", str(f), *strict, "--out", str(out)]) == 2
    capsys.readouterr()
    assert not out.exists()
    assert main(["simulate", "--strict-tables", "--out", str(out), "--quiet"]) == 0


def test_strict_tables_mc_exits_2_and_writes_nothing(campaign, tmp_path, capsys):
    f, _out = campaign
    out = tmp_path / "mc"
    args = ["--runs", "20", "--chunk-size", "7", "--seed", "3", "--threads", "1", "--quiet"]
    assert main(["mc", str(f), *args, "--strict-tables", "--out", str(out)]) == 2
    msg = _error_paragraph(capsys)
    assert msg.startswith(f"sepmj: error: scenario {f}: analysis.strict_tables: ")
    assert "aero.payload.mach queried up to" in msg and re.search(r"\(sample \d+\)", msg)
    assert not out.exists()
    # into an existing directory: it is left as it was
    out.mkdir()
    (out / "keep.txt").write_text("x")
    assert main(["mc", str(f), *args, "--strict-tables", "--out", str(out)]) == 2
    capsys.readouterr()
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_every_scenario_command_takes_strict_tables():
    ap = build_parser()
    required = {"reliability": ["--event", "recontact"]}
    for cmd in ("simulate", "fosm", "mc", "sweep", "reliability", "sensitivity", "render"):
        more = required.get(cmd, [])
        args = ap.parse_args([cmd, *more, "--strict-tables", "--set", "spring.compression_m=0.1"])
        assert args.set == [STRICT_TABLES_SET, "spring.compression_m=0.1"], cmd
        assert args.strict_tables is True, cmd
        args = ap.parse_args([cmd, *more, "--set", "spring.compression_m=0.1", "--strict-tables"])
        assert args.set == ["spring.compression_m=0.1", STRICT_TABLES_SET], cmd
        assert ap.parse_args([cmd, *more]).set == [], cmd


def test_strict_tables_key_is_checked():
    assert scenario.load().analysis.strict_tables is False
    assert scenario.load(None, [STRICT_TABLES_SET]).analysis.strict_tables is True
    with pytest.raises(ScenarioError, match="analysis.strict_tables.*true or false"):
        scenario.load(None, ["analysis.strict_tables=1"])


def test_fosm_reports_its_points(cut, tmp_path, capsys):
    from sepmj.uq import fosm

    f, sc, _res = cut
    st = fosm.run_fosm(scenario.load(f, ["separation.mach=1.1"]), nthread=1)
    e = st["tables_outside_grid"]["aero.payload.mach"]
    assert e["samples_affected"] == 0 and e["n"] == st["runs"]
    st = fosm.run_fosm(sc, nthread=1)
    e = st["tables_outside_grid"]["aero.payload.mach"]
    assert e["samples_affected"] == e["n"] == st["runs"] == 13
    assert mc.TABLE_OUTSIDE == "table_outside:"
    # its console: one warning line, in points
    short = ["--set", "analysis.end_after_release_s=0.3"]
    short += ["--set", "analysis.times_after_release_s=[0.3]"]
    assert main(["fosm", str(f), *short, "--quiet", "--out", str(tmp_path / "f")]) == 0
    lines = [x for x in capsys.readouterr().err.splitlines() if x.startswith("warning:")]
    assert len(lines) == 1 and lines[0].startswith("warning: 13 of 13 points (100%) queried")


def test_strict_tables_sweep_and_fosm_exit_2(cut, tmp_path, capsys):
    f, _sc, _res = cut
    short = []
    for x in ("analysis.end_after_release_s=0.3", "analysis.times_after_release_s=[0.3]"):
        short += ["--set", x]
    for cmd in (["fosm"], ["sweep", "--grid", "spring.stiffness_n_m=20000,25000"]):
        out = tmp_path / cmd[0]
        rc = main([*cmd[:1], str(f), *cmd[1:], *short, "--strict-tables", "--threads", "1",
                   "--quiet", "--out", str(out)])  # fmt: skip
        assert rc == 2, cmd
        msg = _error_paragraph(capsys)
        assert msg.startswith(f"sepmj: error: scenario {f}: analysis.strict_tables: "), msg
        assert "aero.payload.mach queried up to" in msg


def test_strict_tables_replay_of_a_sample(campaign, tmp_path, capsys):
    _f, src = campaign
    with np.load(src / "samples.npz") as z:
        frac = z["table_outside:aero.payload.mach"]
    inside, outside = int(np.argmin(frac)), int(np.argmax(frac))
    assert frac[inside] == 0 < frac[outside]
    out = tmp_path / "r"
    base = ["simulate", "--from", str(src), "--strict-tables", "--quiet", "--out", str(out)]
    assert main([*base, "--sample", str(inside)]) == 0
    assert main([*base, "--sample", str(outside)]) == 2
    msg = _error_paragraph(capsys)
    assert msg.startswith(f"sepmj: error: scenario {src / 'scenario.toml'}: analysis.strict_tables")
    # a campaign keeps its overrides: resume takes none
    assert main(["mc", "--resume", str(src), "--strict-tables"]) == 2
    assert "--strict-tables" in _error_paragraph(capsys)
