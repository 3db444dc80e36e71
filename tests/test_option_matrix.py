"""Every command and option against every kind of scenario (issue #30, point 5).

`sepmj.cli.matrix` declares where each option of `sepmj --help` is refused; this
file holds that against the command line: each option, on a scenario of each
kind, either has an effect (a file it writes, an output it changes) or exits 2
with the declared reason, and never exits 0 while ignored. The fast part runs
every command on one scenario of each kind and every refusal; the slow part
runs each option on each kind, and every command on every packaged scenario.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from sepmj.cli import matrix
from sepmj.cli.main import build_parser, main
from sepmj.core import scenario
from tests.conftest import sepmj_calls

REP = {  # one packaged scenario of each kind
    "paper": "paper",
    "two-stage vehicle": "paper-vehicle",
    "vehicle": "staging",
    "undispersed vehicle": "single",
}
PAPER_FORMAT = ("paper", "wake", "wake-spring", "paper-vehicle")
GRID = {
    "paper": "spring.stiffness_n_m=15000,20000",
    "wake": "spring.stiffness_n_m=15000,20000",
    "wake-spring": "spring.stiffness_n_m=15000,20000",
    "paper-vehicle": "springs.spring.stiffness_n_m=15000,20000",
    "staging": "bodies.stage2.mass_kg=4000,4100",
    "single": "bodies.sphere.mass_kg=10,20",
}


def _sets(*items: str) -> list[str]:
    return [a for s in items for a in ("--set", s)]


def times_of(name: str) -> tuple[float, float]:
    """The two analysis times of a short run of `name`, s."""
    return (0.3, 0.6) if name in PAPER_FORMAT else (0.5, 1.0)


def short(name: str) -> list[str]:
    """--set overrides that make a run of `name` short: two analysis times (and a
    clearance window inside them where the scenario states one)."""
    t = times_of(name)
    sets = [f"analysis.end_after_release_s={t[1]}", f"analysis.times_after_release_s={list(t)}"]
    if getattr(scenario.load(name).analysis, "clearance_windows_s", ()):
        sets.append(f"analysis.clearance_windows_s=[[0.1, {t[1]}]]")
    return _sets(*sets)


def event(name: str) -> str:
    """A failure event of `name` near its nominal run."""
    return "d_rel@0.6<safe" if name in PAPER_FORMAT else "stage1-stage2:d_rel@1<14.7"


def reliability_method(name: str) -> list[str]:
    """A method that converges on `event(name)` at a small size. (FORM stalls on the
    vehicle's event, G = -1.4e-5 on the surface: issue #30 point 7, another fix;
    subset needs no design point.)"""
    if name in PAPER_FORMAT:
        return ["--method", "form"]
    return ["--method", "subset", "--level-probability", "0.5", "--runs-per-level", "20"]


def call(argv: list[str]) -> tuple[int, str, str]:
    """`sepmj ARGV` in this process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


def ok(argv: list[str]) -> str:
    rc, out, err = call(argv)
    assert rc == 0, f"{argv}: {err}"
    return out


def refused(argv: list[str], why: str) -> None:
    rc, _, err = call(argv)
    assert rc == 2, f"{argv} exited {rc}, not 2 ({why}): {err}"
    assert why in err and "Traceback" not in err, err


def js(p: Path) -> dict:
    return json.loads(Path(p).read_text())


# ------------------------------------------------------------------ the declaration


def _parser_options() -> dict[str, set[str]]:
    ap = build_parser()
    sub = next(a for a in ap._actions if a.dest == "command")
    return {
        name: {o for a in sp._actions for o in a.option_strings if o.startswith("--")} - {"--help"}
        for name, sp in sub.choices.items()
    }


def test_the_matrix_names_every_command_and_option():
    assert {c: set(o) for c, o in matrix.OPTIONS.items()} == _parser_options()


def test_every_packaged_scenario_has_a_kind_and_every_kind_a_scenario():
    kinds = {name: matrix.kind_of(scenario.load(name)) for name in scenario.packaged_names()}
    assert set(kinds.values()) == set(matrix.KINDS)
    for kind, name in REP.items():
        assert kinds[name] == kind


# ------------------------------------------------------------------ the inputs of each kind


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> dict:
    """Per kind with dispersions: a FOSM, a Monte Carlo and a reliability directory
    (its design point made by hand: one input at +1 sigma), and the run's --set."""
    root = tmp_path_factory.mktemp("matrix")
    out = {}
    for kind, name in REP.items():
        if kind == "undispersed vehicle":
            continue
        d = root / kind.replace(" ", "_")
        ok(["fosm", name, *short(name), "--threads", "1", "--out", d / "fosm", "--quiet"])
        mc = ["mc", name, *short(name), "--runs", "4", "--chunk-size", "2", "--threads", "1"]
        ok([*mc, "--out", d / "mc", "--quiet"])
        rel = d / "rel"
        rel.mkdir()
        shutil.copyfile(d / "mc" / "scenario.toml", rel / "scenario.toml")
        p = js(d / "fosm" / "stats.json")["parameters"][0]
        dp = {"design_point": {p["path"]: p["nominal"] + p["sigma"]}, "method": "form"}
        sets = [s for s in short(name) if s != "--set"]
        (rel / "reliability.json").write_text(json.dumps({**dp, "overrides": sets}))
        out[kind] = {"name": name, "fosm": d / "fosm", "mc": d / "mc", "rel": rel}
    return out


# ------------------------------------------------------------------ fast: each command per kind


@pytest.mark.parametrize("kind", list(matrix.KINDS))
def test_every_command_on_each_kind(kind, made, tmp_path):
    """Each command with its defaults at a small size: it runs and writes its
    files, or is refused with the declared reason."""
    name = REP[kind]
    s = short(name)
    o = tmp_path
    commands = {
        "simulate": (["simulate", name, *s, "--out", o / "sim", "--quiet"], o / "sim/summary.json"),
        "fosm": (
            ["fosm", name, *s, "--threads", "1", "--out", o / "f", "--quiet"],
            o / "f/stats.json",
        ),
        "mc": (
            ["mc", name, *s, "--runs", "2", "--threads", "1", "--out", o / "m", "--quiet"],
            o / "m/stats.json",
        ),
        "sweep": (
            [
                "sweep",
                name,
                *s,
                "--grid",
                GRID.get(name, "x=1,2"),
                "--threads",
                "1",
                "--out",
                o / "w",
                "--quiet",
            ],
            o / "w/sweep.json",
        ),
        "reliability": (
            [
                "reliability",
                name,
                *s,
                "--event",
                event(name),
                *reliability_method(name),
                "--threads",
                "1",
                "--out",
                o / "r",
                "--quiet",
            ],
            o / "r/reliability.json",
        ),
        "sensitivity": (
            [
                "sensitivity",
                name,
                *s,
                "--runs",
                "16",
                "--threads",
                "1",
                "--out",
                o / "n",
                "--quiet",
            ],
            o / "n/sensitivity.json",
        ),
        "init": (["init", "--scenario", name, o / "i.toml"], o / "i.toml"),
    }
    if kind in made:
        m = made[kind]
        commands["record"] = (["record", m["mc"], "--out", o / "c.rrd", "--quiet"], o / "c.rrd")
        commands["compare"] = (
            ["compare", m["fosm"], m["mc"], "--out", o / "cmp", "--quiet"],
            o / "cmp/comparison.json",
        )
    for command, (argv, written) in commands.items():
        why = matrix.COMMAND_REFUSED.get((command, kind))
        if why is None:
            ok(argv)
            assert Path(written).exists(), (command, written)
        else:
            refused(argv, why)
    # record and compare read campaigns, which an undispersed scenario cannot make (mc: above)
    assert ("record", kind) in matrix.COMMAND_REFUSED or "record" in commands


def test_render_on_each_kind(tmp_path):
    """render binds OpenGL before MuJoCo: one fresh interpreter for every kind."""
    e = dict(os.environ)
    e.pop("MUJOCO_GL", None)
    size = ["--width", "320", "--height", "180", "--fps", "5", "--quiet"]
    argvs = [
        ["render", n, *short(n), *size, "--out", str(tmp_path / f"{k}.mp4")] for k, n in REP.items()
    ]
    for (rc, _, err), kind in zip(sepmj_calls(argvs, env=e), REP, strict=True):
        assert rc == 0, (kind, err)
        assert (tmp_path / f"{kind}.mp4").stat().st_size > 0


@pytest.mark.parametrize("kind", ["vehicle", "undispersed vehicle"])
def test_render_refuses_the_paper_formats_options_on_a_vehicle(kind, made, tmp_path):
    name = REP[kind]
    for opt in ("--start", "--keyframes", "--keyframe-at", "--compare-nominal", "--from"):
        extra = {
            "--start": ["--start", "0.1"],
            "--keyframes": ["--keyframes", tmp_path / "kf"],
            "--keyframe-at": ["--keyframes", tmp_path / "kf", "--keyframe-at", "0.2"],
            "--compare-nominal": [
                "--from",
                made["vehicle"]["mc"],
                "--sample",
                "0",
                "--compare-nominal",
            ],
            "--from": ["--from", made["vehicle"]["mc"], "--sample", "0"],
        }[opt]
        argv = ["render", *([] if "--from" in extra else [name, *short(name)]), *extra]
        refused([*argv, "--out", tmp_path / "x.mp4"], matrix.support("render", opt, "vehicle"))
        assert not (tmp_path / "x.mp4").exists()


def test_record_trajectories_where_it_is_refused(made, tmp_path):
    for kind in ("paper", "two-stage vehicle", "vehicle"):
        argv = [
            "record",
            made[kind]["mc"],
            "--trajectories",
            "3",
            "--out",
            tmp_path / f"{kind}.rrd",
        ]
        why = matrix.support("record", "--trajectories", kind)
        if why is None:
            ok([*argv, "--quiet"])
        else:
            refused(argv, why)


# ------------------------------------------------------------------ options that did nothing


@pytest.mark.parametrize(
    ("argv", "why"),
    [
        (
            ["reliability", "--event", "d_rel@3<safe", "--method", "form", "--runs", "10"],
            "samples nothing",
        ),
        (
            ["reliability", "--event", "d_rel@3<safe", "--method", "sorm", "--seed", "3"],
            "samples nothing",
        ),
        (["mc", "--runs", "4", "--connect-timeout", "3"], "--connect-timeout bounds the wait"),
        (["reliability", "--event", "recontact", "--connect-timeout", "3"], "--connect-timeout"),
        (
            ["mc", "--runs", "4", "--workers", "1", "--threads", "2"],
            "--threads 2 sets this machine's",
        ),
        (["mc", "--runs", "4", "--url", "rerun+http://127.0.0.1:1/proxy"], "give --connect"),
        (["simulate", "--url", "rerun+http://127.0.0.1:1/proxy"], "give --connect"),
        (["init", "--list", "--scenario", "staging"], "--list lists the packaged scenarios"),
    ],
)
def test_an_option_that_would_do_nothing_is_refused(argv, why, tmp_path):
    refused([*argv, "--out", tmp_path / "o"] if argv[0] != "init" else argv, why)
    assert not (tmp_path / "o").exists()


def test_resume_refuses_what_it_keeps(made, tmp_path):
    for opt in (["--runs", "8"], ["--seed", "1"], ["--chunk-size", "1"]):
        refused(["mc", "--resume", made["paper"]["mc"], *opt], "it keeps its --runs, --seed")


# ---------------------------------------------------------------- slow: every option on every kind


def _probes(kind: str, m: dict | None, o: Path) -> dict:
    """(command, option) -> (argv, check): argv uses the option on `kind`'s
    scenario, and check(stdout, stderr) asserts its effect (after exit 0)."""
    name = REP[kind]
    s = short(name)
    sim = ["simulate", name, *s, "--quiet", "--out"]
    fo = ["fosm", name, *s, "--threads", "1", "--quiet", "--out"]
    mc = ["mc", name, *s, "--runs", "4", "--chunk-size", "2", "--threads", "1", "--quiet", "--out"]
    sw = [
        "sweep",
        name,
        *s,
        "--grid",
        GRID.get(name, "x=1,2"),
        "--threads",
        "1",
        "--quiet",
        "--out",
    ]
    re_ = ["reliability", name, *s, "--event", event(name), "--threads", "1", "--quiet", "--out"]
    se = ["sensitivity", name, *s, "--runs", "16", "--threads", "1", "--quiet", "--out"]
    times = list(times_of(name))
    rm = reliability_method(name)

    def exists(*paths):
        return lambda *_: all(Path(p).exists() for p in paths)

    def st_times(d):
        return lambda *_: js(Path(d) / "stats.json")["analysis_times_s"] == times

    p = {
        ("simulate", "--out"): ([*sim, o / "a"], exists(o / "a/summary.json")),
        ("simulate", "--set"): (
            [*sim, o / "b"],
            lambda *_: _ran_to(js(o / "b/summary.json"), times),
        ),
        ("simulate", "--quiet"): ([*sim, o / "c"], lambda out, *_: out == ""),
        ("fosm", "--out"): ([*fo, o / "f"], exists(o / "f/stats.json")),
        ("fosm", "--set"): ([*fo, o / "f2"], st_times(o / "f2")),
        ("fosm", "--threads"): (
            [*fo, o / "f3", "--threads", "2"],
            lambda *_: js(o / "f3/stats.json")["outputs"] == js(o / "f/stats.json")["outputs"],
        ),
        ("fosm", "--quiet"): ([*fo, o / "f4"], lambda out, *_: out == ""),
        ("mc", "--out"): ([*mc, o / "m"], exists(o / "m/samples.npz")),
        ("mc", "--set"): ([*mc, o / "m1"], st_times(o / "m1")),
        ("mc", "--threads"): (
            [*mc, o / "m2", "--threads", "2"],
            lambda *_: _same_samples(o / "m", o / "m2"),
        ),
        ("mc", "--quiet"): ([*mc, o / "m3"], lambda out, *_: out == ""),
        ("mc", "--runs"): (
            [*mc, o / "m4", "--runs", "2"],
            lambda *_: js(o / "m4/stats.json")["runs"] == 2,
        ),
        ("mc", "--seed"): (
            [*mc, o / "m5", "--seed", "5"],
            lambda *_: not _same_samples(o / "m", o / "m5"),
        ),
        ("mc", "--chunk-size"): (
            [*mc, o / "m6", "--chunk-size", "1"],
            lambda *_: len(list((o / "m6/chunks").iterdir())) == 4,
        ),
        ("mc", "--sampler"): (
            [*mc, o / "m7", "--sampler", "lhs", "--replicates", "2"],
            lambda *_: js(o / "m7/campaign.json")["sampler"] == "lhs",
        ),
        ("mc", "--rrd"): ([*mc, o / "m8", "--rrd"], exists(o / "m8/campaign.rrd")),
        ("mc", "--save"): ([*mc, o / "m9", "--save", o / "m9.rrd"], exists(o / "m9.rrd")),
        ("mc", "--no-progress"): (
            [*mc[:-2], "--out", o / "m10", "--no-progress"],
            lambda out, err: "runs" in out and "ETA" not in err,
        ),
        ("sweep", "--out"): ([*sw, o / "w"], exists(o / "w/sweep.json")),
        ("sweep", "--grid"): (
            [*sw, o / "w1"],
            lambda *_: len(js(o / "w1/sweep.json")["points"]) == 2,
        ),
        ("sweep", "--method"): (
            [*sw, o / "w2", "--method", "mc", "--runs", "2"],
            lambda *_: js(o / "w2/sweep.json")["method"] == "mc",
        ),
        ("sweep", "--quiet"): ([*sw, o / "w3"], lambda out, *_: out == ""),
        ("reliability", "--method"): (
            [*re_, o / "r", *rm],
            lambda *_: js(o / "r/reliability.json")["method"] == rm[1],
        ),
        ("reliability", "--event"): (
            [*re_, o / "r1", *rm],
            lambda *_: js(o / "r1/reliability.json")["event"] == event(name),
        ),
        ("sensitivity", "--out"): ([*se, o / "n"], exists(o / "n/sensitivity.json")),
        ("sensitivity", "--seed"): (
            [*se, o / "n1", "--seed", "3"],
            lambda *_: js(o / "n1/sensitivity.json") != js(o / "n/sensitivity.json"),
        ),
    }
    q = "d_rel@0.6" if name in PAPER_FORMAT else "stage1-stage2:d_rel@1"
    p.update(
        {
            ("mc", "--until"): (
                [*mc, o / "m11", "--until", "p_recontact=50%", "--min-runs", "2"],
                lambda *_: "stopping" in js(o / "m11/stats.json"),
            ),
            ("mc", "--min-runs"): (
                [*mc, o / "m12", "--until", "p_recontact=50%", "--min-runs", "2"],
                lambda *_: js(o / "m12/stats.json")["stopping"]["runs_used"] >= 2,
            ),
            ("mc", "--replicates"): (
                [*mc, o / "m13", "--sampler", "sobol", "--replicates", "4"],
                lambda *_: js(o / "m13/campaign.json")["replicates"] == 4,
            ),
            ("sweep", "--event"): (
                [*sw, o / "w4", "--event", event(name)],
                lambda *_: event(name) in json.dumps(js(o / "w4/sweep.json")["points"][0]),
            ),
            ("sweep", "--target"): (
                [*sw, o / "w5", "--target", "0.5"],
                lambda *_: js(o / "w5/sweep.json")["target"]["p"] == 0.5,
            ),
            ("sweep", "--runs"): (
                [
                    *sw,
                    o / "w6",
                    "--method",
                    "mc",
                    "--runs",
                    "2",
                    "--seed",
                    "3",
                    "--chunk-size",
                    "1",
                ],
                lambda *_: js(o / "w6/sweep.json")["runs_per_point"] == 2,
            ),
            ("sweep", "--seed"): (
                [*sw, o / "w7", "--method", "mc", "--runs", "2", "--seed", "3"],
                lambda *_: js(o / "w7/sweep.json")["seed"] == 3,
            ),
            ("sweep", "--resume"): (
                ["sweep", "--resume", o / "w", "--threads", "1", "--quiet"],
                exists(o / "w/sweep.json"),
            ),
            ("sensitivity", "--output"): (
                [*se, o / "n2", "--output", q],
                lambda *_: len(js(o / "n2/sensitivity.json")["outputs"]) == 1,  # q alone
            ),
            ("sweep", "--no-progress"): (
                [*sw[:-2], "--out", o / "w8", "--no-progress"],
                lambda out, err: "ETA" not in err and out != "",
            ),
            ("reliability", "--threads"): (
                [*re_, o / "r3", *rm, "--threads", "2"],
                lambda *_: js(o / "r3/reliability.json")["p"] == js(o / "r1/reliability.json")["p"],
            ),
            ("sensitivity", "--threads"): (
                [*se, o / "n3", "--threads", "2"],
                lambda *_: (
                    js(o / "n3/sensitivity.json")["outputs"]
                    == js(o / "n/sensitivity.json")["outputs"]
                ),
            ),
            ("init", "--scenario"): (
                ["init", "--scenario", name, o / "i.toml"],
                lambda *_: (o / "i.toml").read_text() == scenario.resolve(name).read_text(),
            ),
            ("init", "--force"): (
                ["init", "--scenario", name, o / "i.toml", "--force"],
                exists(o / "i.toml"),
            ),
            ("init", "--list"): (["init", "--list"], lambda out, *_: name in out.split()),
        }
    )
    if rm[1] == "form":  # importance sampling after FORM
        p[("reliability", "--runs")] = (
            [*re_, o / "r2", "--method", "is", "--runs", "20"],
            lambda *_: js(o / "r2/reliability.json")["is"]["runs"] == 20,
        )
    else:
        p[("reliability", "--runs-per-level")] = (
            [*re_, o / "r2", *rm],
            lambda *_: js(o / "r2/reliability.json")["subset"]["runs_per_level"] == 20,
        )
    if m is not None:
        rel, mcd = m["rel"], m["mc"]
        p.update(
            {
                ("simulate", "--from"): (
                    ["simulate", "--from", mcd, "--sample", "1", "--quiet", "--out", o / "s1"],
                    lambda *_: js(o / "s1/summary.json")["replay"]["sample"] == 1,
                ),
                ("simulate", "--worst"): (
                    ["simulate", "--from", mcd, "--worst", "--quiet", "--out", o / "s2"],
                    exists(o / "s2/summary.json"),
                ),
                ("simulate", "--design-point"): (
                    ["simulate", "--from", rel, "--design-point", "--quiet", "--out", o / "s3"],
                    lambda *_: "design_point" in js(o / "s3/summary.json"),
                ),
                ("mc", "--resume"): (
                    ["mc", "--resume", mcd, "--quiet", "--threads", "1"],
                    exists(mcd / "stats.json"),
                ),
                ("record", "--quiet"): (
                    ["record", mcd, "--out", o / "q.rrd", "--quiet"],
                    lambda out, *_: out == "",
                ),
                ("compare", "--out"): (
                    ["compare", m["fosm"], mcd, "--out", o / "cmp0", "--quiet"],
                    exists(o / "cmp0/report.md"),
                ),
                ("compare", "--quiet"): (
                    ["compare", m["fosm"], mcd, "--out", o / "cmp1", "--quiet"],
                    lambda out, *_: out == "",
                ),
                ("record", "--out"): (
                    ["record", mcd, "--out", o / "rec.rrd", "--quiet"],
                    exists(o / "rec.rrd"),
                ),
                ("compare", "--reliability"): (
                    [
                        "compare",
                        m["fosm"],
                        mcd,
                        "--reliability",
                        o / "r1",  # the --event probe's
                        "--out",
                        o / "cmp",
                        "--quiet",
                    ],
                    exists(o / "cmp/report.md"),
                ),
            }
        )
    return p


def _ran_to(summary: dict, times: list[float]) -> bool:
    """Whether a summary.json is of a run cut short by `short`'s --set."""
    if "end_s" in summary:  # the vehicle format
        return summary["end_s"] == pytest.approx(times[-1])
    return [a["t_after_release_s"] for a in summary["analysis_times"]] == times


def _same_samples(a: Path, b: Path) -> bool:
    with np.load(a / "samples.npz") as x, np.load(b / "samples.npz") as y:
        keys = [k for k in x.files if x[k].dtype.kind != "U"]
        return all(np.array_equal(x[k], y[k], equal_nan=x[k].dtype.kind == "f") for k in keys)


RENDER_TESTS = (
    "test_render_on_each_kind, test_render_refuses_the_paper_formats_options_on_a_vehicle, "
    "tests/test_render.py"
)
# The options the probes above leave to other tests, and why.
ELSEWHERE = {
    **{
        (c, "--strict-tables"): "tests/test_tablerange.py (a run outside a table's grid)"
        for c in ("simulate", "fosm", "mc", "sweep", "reliability", "sensitivity", "render")
    },
    **{
        (c, o): "tests/test_cluster.py, tests/test_sweep.py (a Dask cluster)"
        for c in ("mc", "sweep", "reliability")
        for o in ("--scheduler", "--workers", "--connect-timeout")
    },
    **{
        ("simulate", o): "tests/test_vehicle_options.py, tests/test_live.py (the live viewer)"
        for o in ("--headless", "--connect", "--serve", "--url", "--save", "--stdout", "--spawn")
    },
    **{
        (c, "--serve-bind"): "tests/test_sockets.py (the address a server listens on)"
        for c in ("simulate", "mc")
    },
    **{
        ("mc", o): "tests/test_live.py (the live viewer on the campaign recording)"
        for o in ("--headless", "--connect", "--serve", "--url", "--stdout", "--spawn")
    },
    ("simulate", "--frames"): "tests/test_vehicle_options.py, tests/test_render.py (OpenGL)",
    ("simulate", "--sample"): "the --from probe replays --sample 1",
    ("sweep", "--chunk-size"): "the --runs probe (with --method mc)",
    ("sweep", "--threads"): "tests/test_vehicle_sweep.py (the same whatever the threads)",
    ("reliability", "--out"): "every reliability probe writes its --out",
    ("reliability", "--set"): "every reliability probe runs with short's --set",
    ("reliability", "--quiet"): "every reliability probe runs --quiet",
    (
        "reliability",
        "--level-probability",
    ): "the --runs-per-level probe (subset), tests/test_rare_events.py",
    ("reliability", "--seed"): "tests/test_rare_events.py",
    ("reliability", "--runs-per-level"): "tests/test_rare_events.py (the booster / payload format)",
    ("reliability", "--runs"): "on a vehicle, FORM stalls on its event (issue #30 point 7, "
    "another fix), so no importance sampling follows; tests/test_events.py runs "
    "--method is --runs on the paper case",
    ("sweep", "--set"): "every sweep probe runs with short's --set",
    ("sensitivity", "--set"): "every sensitivity probe runs with short's --set",
    ("sensitivity", "--quiet"): "every sensitivity probe runs --quiet",
    ("sensitivity", "--runs"): "every sensitivity probe runs --runs 16 (the least for P = 6)",
    ("record", "--trajectories"): "test_record_trajectories_where_it_is_refused",
    **{
        (
            "render",
            o,
        ): RENDER_TESTS
        for o in matrix.OPTIONS["render"]
        if o != "--strict-tables"
    },
}


@pytest.mark.parametrize("kind", list(matrix.KINDS))
def test_every_option_is_probed_or_tested_elsewhere(kind, tmp_path):
    probed = set(_probes(kind, {"rel": tmp_path, "mc": tmp_path, "fosm": tmp_path}, tmp_path))
    missing = [
        (c, o)
        for c, opts in matrix.OPTIONS.items()
        for o in opts
        if (c, o) not in probed and (c, o) not in ELSEWHERE
    ]
    assert not missing


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(matrix.KINDS))
def test_each_option_on_each_kind(kind, made, tmp_path):
    """Each probed option has its effect where the matrix says it works, and exits 2
    with the declared reason where it says it is refused."""
    for (command, opt), (argv, check) in _probes(kind, made.get(kind), tmp_path).items():
        why = matrix.support(command, opt, kind)
        if why is None:
            rc, out, err = call(argv)
            assert rc == 0, f"{argv}: {err}"
            assert check(out, err), (command, opt, kind)
        elif REP[kind] in map(str, argv):  # not a --resume of what was refused
            refused(argv, why)


@pytest.mark.slow
@pytest.mark.parametrize("name", scenario.packaged_names())
def test_simulate_and_a_study_on_every_packaged_scenario(name, tmp_path):
    """simulate and fosm on each packaged scenario: they run, or fosm is refused
    with the declared reason."""
    kind = matrix.kind_of(scenario.load(name))
    ok(["simulate", name, *short(name), "--out", tmp_path / "s", "--quiet"])
    argv = ["fosm", name, *short(name), "--threads", "1", "--out", tmp_path / "f", "--quiet"]
    why = matrix.COMMAND_REFUSED.get(("fosm", kind))
    if why is None:
        ok(argv)
    else:
        refused(argv, why)


def test_the_api_refuses_runs_on_form():
    import sepmj
    from sepmj.core.errors import SepmjError

    with pytest.raises(SepmjError, match="samples nothing"):
        sepmj.reliability("paper", "d_rel@3<safe", method="form", runs=10)
