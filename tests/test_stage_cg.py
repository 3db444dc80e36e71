"""A stage's CG outside the stage is bad input, caught when the model is loaded.

x_cg_m is measured aft of the stage's forward end; the stage's length is its
geometry in the MJCF. A CG past the aft end (or at or ahead of the forward end)
must exit 2 with one paragraph naming the scenario file (or the --set override),
the key and the reason, and write nothing, for both stages and both ends.
"""

from __future__ import annotations

import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.core.errors import ScenarioError
from sepmj.sim.model import build, stage_extent

PAPER_TEXT = scenario.packaged_scenario_path().read_text()
LINES = {"booster": "x_cg_m = 0.70 ", "payload": "x_cg_m = 1.60 "}
# (stage, x_cg_m, words in the reason); the booster is 2 m long, the payload 4.5 m
CASES = [
    ("booster", 12.0, "behind its aft end"),
    ("booster", 2.0, "behind its aft end"),
    ("booster", -0.5, "must be > 0"),
    ("booster", 0.0, "must be > 0"),
    ("payload", 4.6, "behind its aft end"),
    ("payload", -1.6, "must be > 0"),
]


def _check(rc: int, err: str, out, *needles: str) -> None:
    assert rc == 2, err
    assert "Traceback" not in err and err.count("\n") == 1, err
    for n in needles:
        assert n in err, (n, err)
    assert not out.exists()


def test_stage_lengths_are_the_mjcf_geometry(paper):
    m = build(paper).model
    lo, hi = stage_extent(m, "booster")
    assert (lo, hi) == pytest.approx((-1.30, 0.70))
    lo, hi = stage_extent(m, "payload")
    assert hi - lo == pytest.approx(4.50)


@pytest.mark.parametrize(("stage", "x", "why"), CASES)
def test_cg_outside_the_stage_in_the_file(tmp_path, capsys, stage, x, why):
    text = PAPER_TEXT.replace(LINES[stage], f"x_cg_m = {x} ", 1)
    assert text != PAPER_TEXT
    f = tmp_path / "mine.toml"
    f.write_text(text)
    out = tmp_path / "out"
    rc = main(["simulate", str(f), "--out", str(out), "--quiet"])
    _check(rc, capsys.readouterr().err, out, str(f), f"{stage}.x_cg_m", why)


@pytest.mark.parametrize(("stage", "x", "why"), CASES[:1] + CASES[4:5])
@pytest.mark.parametrize("command", ["simulate", "mc", "fosm"])
def test_cg_outside_the_stage_by_set(tmp_path, capsys, stage, x, why, command):
    out = tmp_path / "out"
    argv = [command, "--set", f"{stage}.x_cg_m={x}", "--out", str(out), "--quiet"]
    rc = main(argv + (["--runs", "4"] if command == "mc" else []))
    err = capsys.readouterr().err
    _check(rc, err, out, f"--set {stage}.x_cg_m={x}", f"{stage}.x_cg_m", why, "m long")


def test_cg_just_inside_is_accepted():
    sc = scenario.load(None, ["booster.x_cg_m=1.9", "payload.x_cg_m=4.4"])
    assert build(sc).model.nv == 15


def test_a_cg_error_found_at_model_load_names_the_file(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(PAPER_TEXT.replace(LINES["booster"], "x_cg_m = 12.0 ", 1))
    sc = scenario.load(f)  # the file alone cannot know the stage's length
    with pytest.raises(ScenarioError) as e:
        build(sc)
    assert e.value.file == str(f) and e.value.key == "booster.x_cg_m"


def test_sweep_grid_point_with_its_cg_outside_is_bad_input(tmp_path, capsys):
    """A grid value that moves a CG off its stage stops the sweep before it writes."""
    out = tmp_path / "sw"
    rc = main(["sweep", "--grid", "booster.x_cg_m=0.7,12", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and "booster.x_cg_m" in err and "Traceback" not in err
    assert not out.exists()
