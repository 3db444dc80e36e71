"""Design sweeps: grid parsing and bad input, FOSM on a 2-worker LocalCluster equal to
each point run alone, Monte Carlo sweeps on the cluster equal to local ones,
resume, failed points, and the --target verdict."""

from __future__ import annotations

import json
import socket

import pytest

from sepmj.cli.main import main
from sepmj.core.errors import SepmjError
from sepmj.uq import store, sweep, sweeptable
from tests.test_campaign import SHORT

SETS = [a for s in SHORT for a in ("--set", s)]


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_parse_grid():
    axes = sweep.parse_grid(["spring.stiffness_n_m=15000, 2.5e4", "separation.altitude_m=500"])
    assert axes == (
        sweep.Axis("spring.stiffness_n_m", (15000.0, 25000.0)),
        sweep.Axis("separation.altitude_m", (500.0,)),
    )
    cfg = sweep.SweepConfig("fosm", axes, ("a.b=1",))
    assert cfg.points() == [(15000.0, 500.0), (25000.0, 500.0)]
    assert cfg.point_overrides((0.1, 500.0)) == [
        "a.b=1",
        "spring.stiffness_n_m=0.1",
        "separation.altitude_m=500.0",
    ]
    bad = {
        "": [],
        "expected KEY=V1,V2": ["spring.stiffness_n_m"],
        "did you mean spring.stiffness_n_m": ["spring.stiffnes_n_m=1,2"],
        "not a numeric scenario key": ["integration.integrator=1,2"],
        "values must be numbers": ["spring.stiffness_n_m=1,abc"],
        "comma-separated list": ["spring.stiffness_n_m="],
        "must be finite": ["spring.stiffness_n_m=1,inf"],
        "repeated": ["spring.stiffness_n_m=1,1.0"],
        "given twice": ["spring.stiffness_n_m=1", "spring.stiffness_n_m=2"],
    }
    for msg, items in bad.items():
        with pytest.raises(SepmjError, match=msg or "at least one --grid"):
            sweep.parse_grid(items)


def test_sweep_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "sw"
    grid = ["--grid", "spring.stiffness_n_m=15000,25000"]
    cases = {
        "at least one --grid": [],
        "did you mean parachute.mortar_speed_m_s": ["--grid", "parachute.mortar_speed=1,2"],
        "values must be numbers": ["--grid", "spring.stiffness_n_m=1e4,stiff"],
        "needs a comma-separated list": ["--grid", "spring.stiffness_n_m=1,,2"],
        # an out-of-range value names its grid point and the key
        "grid point spring.stiffness_n_m=-5": ["--grid", "spring.stiffness_n_m=-5,1"],
        "apply to --method mc only": [*grid, "--runs", "10"],
        "--target must be a probability": [*grid, "--target", "1.5"],
        "unknown": [*grid, "--set", "spring.colour=1"],
        "cannot reach the Dask scheduler": [
            *grid,
            "--scheduler",
            f"tcp://127.0.0.1:{_closed_port()}",
            "--connect-timeout",
            "1",
        ],
    }
    for msg, args in cases.items():
        assert main(["sweep", *args, "--out", str(out), "--quiet"]) == 2, args
        err = capsys.readouterr().err
        assert msg in err and "Traceback" not in err, (args, err)
        assert not out.exists(), args
    assert main(["sweep", "--resume", str(tmp_path)]) == 2
    assert "not a sweep directory" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["sweep", *grid, "--method", "rk4"])
    assert e.value.code == 2


def _p_columns(row):
    return {t: p["p"] for t, p in row["p_unsafe"].items()}, row["p_recontact"]["p"]


@pytest.mark.slow
def test_fosm_sweep_on_a_cluster_matches_each_point_run_alone(tmp_path, capsys):
    """A 2 x 3 sweep of the paper case (full 3 s, both critical times) with FOSM on a
    LocalCluster of 2 workers, against `sepmj fosm --set ...` at each point."""
    out = tmp_path / "sw"
    stiff, mortar = (15000.0, 25000.0), (25.0, 31.1216, 40.0)
    args = ["sweep", "--method", "fosm", "--workers", "2", "--out", str(out), "--target", "0.02"]
    args += ["--grid", "spring.stiffness_n_m=15000,25000"]
    args += ["--grid", "parachute.mortar_speed_m_s=25,31.1216,40", "--quiet"]
    assert main(args) == 0
    res = json.loads((out / "sweep.json").read_text())
    assert [r["values"] for r in res["points"]] == [
        {"spring.stiffness_n_m": k, "parachute.mortar_speed_m_s": v} for k in stiff for v in mortar
    ]
    assert res["analysis_times_s"] == [0.6, 3.0]
    for r in res["points"]:
        alone = tmp_path / f"alone{r['point']}"
        sets = [f"{key}={val}" for key, val in r["values"].items()]
        assert main(["fosm", *(a for s in sets for a in ("--set", s)), "--out", str(alone)]) == 0
        st = json.loads((alone / "stats.json").read_text())
        assert st["p_recontact"]["p"] is not None
        # the same engine on the same scenario: exactly the same numbers
        assert _p_columns(r) == (
            {t: p["p"] for t, p in st["p_unsafe"].items()},
            st["p_recontact"]["p"],
        )
        for t, o in st["outputs"]["d_rel_m"].items():
            d = r["d_rel_m"][t]
            assert (d["minus3sigma"], d["mean"], d["plus3sigma"]) == (
                o["minus3sigma"],
                o["mean"],
                o["plus3sigma"],
            )
        assert r["meets_target"] == all(
            p <= 0.02 for p in [*_p_columns(r)[0].values(), _p_columns(r)[1]]
        )
    # the mortar speed matters at +3 s (the chute is out), and so does the trade study
    p3 = [r["p_unsafe"]["3"]["p"] for r in res["points"]]
    assert p3[0] < p3[1] < p3[2] and p3[3] < p3[4] < p3[5]
    assert res["target"]["meeting"] == [r["point"] for r in res["points"] if r["meets_target"]]
    assert 0 < len(res["target"]["meeting"]) < 6
    lines = (out / "sweep.csv").read_text().splitlines()
    assert len(lines) == 7 and lines[0].startswith(
        "point,spring.stiffness_n_m,parachute.mortar_speed_m_s"
    )
    assert lines[2].split(",")[1:3] == ["15000.0", "31.1216"]
    assert (out / "p_unsafe.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_mc_sweep_on_a_cluster_equals_local_and_resumes(tmp_path, capsys):
    grid = ["--grid", "parachute.cd_s_scale=0.8,1.2"]
    common = ["sweep", "--method", "mc", *grid, *SETS, "--runs", "12", "--chunk-size", "6"]
    common += ["--seed", "4", "--quiet", "--target", "0.5"]
    local, dist = tmp_path / "local", tmp_path / "dask"
    assert main([*common, "--out", str(local)]) == 0
    assert main([*common, "--out", str(dist), "--workers", "2"]) == 0
    assert (local / "sweep.csv").read_text() == (dist / "sweep.csv").read_text()
    res = json.loads((local / "sweep.json").read_text())
    for r in res["points"]:
        st = json.loads((local / r["dir"] / "stats.json").read_text())  # a whole campaign
        assert r["runs"] == 12 and r["failed_samples"] == 0
        for t, p in st["p_unsafe"].items():
            assert r["p_unsafe"][t] == {
                "p": p["p"],
                "ci95": p["ci95"],
                "ci95_failed_as_unsafe": p["failed_counted_as_event"]["ci95"],
            }
        # the requirement is shown on the 95% upper bounds (12 runs cannot show 0.5 at
        # +0.3 s, where nearly every sample is inside the safe distance)
        assert r["meets_target"] is False
    # common random numbers: every point sees the same input draws, but its own grid value
    ins = [store.load_samples(local / r["dir"])["inputs"] for r in res["points"]]
    assert (ins[0][:, :3] == ins[1][:, :3]).all() and not (ins[0] == ins[1]).all()
    # interrupted: one point lost a chunk and the summary; resume finishes it alone
    last = local / "points" / "001"
    kept = (local / "points" / "000" / "samples.npz").read_bytes()
    for name in ("stats.json", "samples.npz", "sweep.json"):
        (last / name if name != "sweep.json" else local / name).unlink()
    sorted((last / "chunks").glob("[0-9]*.npz"))[-1].unlink()
    assert main(["sweep", "--resume", str(local), "--quiet", "--target", "0.5"]) == 0
    assert (local / "sweep.csv").read_text() == (dist / "sweep.csv").read_text()
    assert (local / "points" / "000" / "samples.npz").read_bytes() == kept


def test_diverged_fosm_point_is_recorded_and_the_sweep_completes(tmp_path, capsys):
    out = tmp_path / "sw"
    # explicit Euler is unstable at this spring stiffness (see test_campaign)
    args = ["sweep", "--grid", "spring.stiffness_n_m=20000,1e13", *SETS, "--out", str(out)]
    assert main([*args, "--target", "0.9"]) == 0
    res = json.loads((out / "sweep.json").read_text())
    good, bad = res["points"]
    assert good["ok"] and good["meets_target"] is False  # P(unsafe at +0.3 s) ~ 1
    assert not bad["ok"] and "diverged" in bad["error"] and bad["meets_target"] is None
    assert (out / "points" / "001" / "failed.json").exists()
    assert "failed: FOSM points" in capsys.readouterr().out
    row = (out / "sweep.csv").read_text().splitlines()[2]
    assert row.startswith("1,10000000000000.0,") and "diverged" in row


def test_target_is_checked_on_the_mc_upper_bound_and_the_fosm_estimate():
    def row(p, ci=None):
        q = {"p": p, "ci95": ci}
        if ci is not None:
            q["ci95_failed_as_unsafe"] = ci
        return {"p_unsafe": {"0.6": q, "3": q}, "p_recontact": q}

    assert sweeptable.meets(row(0.005), 0.01)  # FOSM: the normal estimate
    assert not sweeptable.meets(row(0.02), 0.01)
    assert not sweeptable.meets(row(0.0, [0.0, 0.036]), 0.01)  # 0 of 100: not shown at 95%
    assert sweeptable.meets(row(0.0, [0.0, 0.0018]), 0.01)  # 0 of 2000: shown
    assert not sweeptable.meets(row(None), 0.01)
