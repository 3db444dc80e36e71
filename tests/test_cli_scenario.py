"""Every command that accepts a scenario runs THAT scenario, wherever it stands.

For each command, a scenario file that is not the paper case (its own name and
one changed number: a stiffer spring) is given in each order argparse allows:
first, last, and between two options. The outputs must record its name, and
the changed number must change the result against the same file with the
paper's spring. The same holds for `--set` (the base file with the stiffer
spring set on the command line) and for a packaged scenario given by name
(`wake`, which must differ from the paper case it is built from).

The runs are shortened to one analysis time at +0.6 s so that 40-odd runs fit
in a few minutes; the spring decides d_rel there.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from tests.conftest import sepmj_calls

pytestmark = pytest.mark.slow

SHORT = {
    "analysis.times_after_release_s": "[0.6]",
    "analysis.end_after_release_s": "0.6",
}
STIFF = ("spring.stiffness_n_m", "20000.0", "30000.0")


def _scenario_text(name: str, stiffness: str) -> str:
    text = scenario.packaged_scenario_path().read_text()
    text = text.replace('name = "paper"', f'name = "{name}"', 1)
    text = text.replace(f"stiffness_n_m = {STIFF[1]}", f"stiffness_n_m = {stiffness}", 1)
    text = re.sub(r"times_after_release_s = \[[^\]]*\]", "times_after_release_s = [0.6]", text)
    text = re.sub(r"end_after_release_s = [0-9.]+", "end_after_release_s = 0.6", text)
    assert f'name = "{name}"' in text and f"stiffness_n_m = {stiffness}" in text
    return text


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("scen")
    base, mine = d / "base.toml", d / "mine.toml"
    base.write_text(_scenario_text("base", STIFF[1]))
    mine.write_text(_scenario_text("mine", STIFF[2]))
    return base, mine


def _json(out: Path, name: str) -> dict:
    return json.loads((out / name).read_text())


# command -> (its options besides the scenario, as (flag, value | None) pairs in
# the order given; how to read (scenario name, result) from what it wrote)
def _sim(out):
    s = _json(out, "summary.json")
    return s["scenario"], s["analysis_times"][0]["d_rel_m"]


def _stats(out):
    s = _json(out, "stats.json")
    return s["scenario"], s["outputs"]["d_rel_m"]["0.6"]["mean"]


def _sweep(out):
    s = _json(out, "sweep.json")
    return s["scenario"], s["points"][0]["d_rel_m"]["0.6"]["mean"]


def _rel(out):
    s = _json(out, "reliability.json")
    return s["scenario"], s["beta"]


def _sens(out):
    s = _json(out, "sensitivity.json")
    return s["scenario"], json.dumps(s["outputs"], sort_keys=True)


COMMANDS = {
    "simulate": ([("--quiet", None)], _sim),
    "fosm": ([("--quiet", None)], _stats),
    "mc": ([("--runs", "12"), ("--threads", "1"), ("--quiet", None)], _stats),
    "sweep": ([("--grid", "thrust.level_n=4568.4758"), ("--quiet", None)], _sweep),
    "reliability": (
        [("--event", "d_rel@0.6<safe"), ("--method", "form"), ("--quiet", None)],
        _rel,
    ),
    "sensitivity": ([("--runs", "64"), ("--quiet", None)], _sens),
}
ORDERS = ("first", "last", "between")
# FORM has no design point in the wake scenario (recontact makes its limit state
# discontinuous: docs/explanation/proximity-aero.md), so reliability skips it.
NO_WAKE = {"reliability"}


def _ordered(scen: str, opts: list[list[str]], order: str) -> list[str]:
    """The scenario first, last, or between the first option and the rest."""
    if order == "first":
        parts = [[scen], *opts]
    elif order == "last":
        parts = [*opts, [scen]]
    else:
        parts = [opts[0], [scen], *opts[1:]]
    return [a for p in parts for a in p]


def _argv(cmd: str, scen: str, out: Path, order: str, sets=()) -> list[str]:
    opts = [("--out", str(out)), *COMMANDS[cmd][0], *(("--set", s) for s in sets)]
    return [cmd, *_ordered(scen, [[f] if v is None else [f, v] for f, v in opts], order)]


def _short_sets() -> list[str]:
    return [f"{k}={v}" for k, v in SHORT.items()]


@pytest.mark.parametrize("cmd", list(COMMANDS))
def test_command_runs_the_scenario_it_is_given(cmd, files, tmp_path):
    base, mine = files
    read = COMMANDS[cmd][1]
    assert main(_argv(cmd, str(base), tmp_path / "base", "first")) == 0
    name0, r0 = read(tmp_path / "base")
    assert name0 == "base"
    results = {}
    for order in ORDERS:
        out = tmp_path / order
        assert main(_argv(cmd, str(mine), out, order)) == 0, order
        name, r = read(out)
        assert name == "mine", f"{cmd} ({order}): ran {name!r}, not the given file"
        assert r != r0, f"{cmd} ({order}): the stiffer spring left the result unchanged"
        results[order] = r
    assert len(set(map(str, results.values()))) == 1, results

    # --set on the base file changes the same number on the command line
    out = tmp_path / "set"
    assert main(_argv(cmd, str(base), out, "last", [f"{STIFF[0]}={STIFF[2]}"])) == 0
    name, r = read(out)
    assert name == "base" and r == results["first"], (name, r, results["first"])

    # a packaged scenario by name: the paper case, as is and with the stiffer
    # spring set, and wake, which must differ from the paper case it is built from
    out = tmp_path / "paper"
    assert main(_argv(cmd, "paper", out, "between", _short_sets())) == 0
    assert read(out) == ("paper", r0), "the paper case by name differs from its file copy"
    out = tmp_path / "paper-stiff"
    stiff = [*_short_sets(), f"{STIFF[0]}={STIFF[2]}"]
    assert main(_argv(cmd, "paper", out, "first", stiff)) == 0
    assert read(out) == ("paper", results["first"])
    if cmd in NO_WAKE:
        return
    out = tmp_path / "wake"
    assert main(_argv(cmd, "wake", out, "between", _short_sets())) == 0
    name, r = read(out)
    assert name == "wake" and r != r0, "the wake scenario by name ran the paper case"


def _render_argv(scen: str, out: Path, order: str, sets=()) -> list[str]:
    opts = [
        ["--out", str(out / "v.mp4")],
        ["--width", "320", "--height", "180"],
        ["--keyframes", str(out / "kf")],
        ["--keyframe-at", "0.5"],
        *(["--set", s] for s in sets),
    ]
    return ["render", *_ordered(scen, opts, order)]


def _rendered(call, out: Path) -> tuple[str, bytes]:
    rc, stdout, stderr = call
    assert rc == 0, stderr
    m = re.search(r"of scenario '([^']+)'", stdout)
    assert m, stdout
    return m.group(1), (out / "kf" / "000.500s.png").read_bytes()


def test_render_runs_the_scenario_it_is_given(files, tmp_path):
    """`sepmj render` in a fresh interpreter (it binds OpenGL before MuJoCo loads),
    all its calls in one (`sepmj_calls`)."""
    base, mine = files
    runs = [
        (str(base), tmp_path / "base", "first", ()),
        *((str(mine), tmp_path / order, order, ()) for order in ORDERS),
        (str(base), tmp_path / "set", "last", [f"{STIFF[0]}={STIFF[2]}"]),
        ("wake", tmp_path / "wake", "between", _short_sets()),
    ]
    calls = sepmj_calls([_render_argv(*r) for r in runs], timeout=300 * len(runs))
    got = [_rendered(c, r[1]) for c, r in zip(calls, runs, strict=True)]
    name0, png0 = got[0]
    assert name0 == "base"
    for order, (name, png) in zip(ORDERS, got[1:4], strict=True):
        assert name == "mine", f"render ({order}) ran {name!r}"
        assert png != png0, f"render ({order}): the stiffer spring left the frame unchanged"
    name, png = got[4]
    assert name == "base" and png != png0
    name, _ = got[5]
    assert name == "wake"
