"""The command line: outputs of `sepmj simulate`, help, and bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from sepmj.cli.main import build_parser, main
from sepmj.core import scenario
from tests.rrd_helpers import assert_verifies

PAPER_TEXT = scenario.packaged_scenario_path().read_text()
OUTPUTS = {
    "separation.rrd", "summary.json", "trajectory.csv", "relative_distance.png",
    "inertial_positions.png",
}  # fmt: skip


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "out"
    rc = main(["simulate", "--out", str(out), "--quiet"])
    return rc, out


def test_simulate_writes_recording_summary_and_plots(simulated):
    rc, out = simulated
    assert rc == 0
    assert {p.name for p in out.iterdir()} == OUTPUTS
    s = json.loads((out / "summary.json").read_text())
    assert [a["t_after_release_s"] for a in s["analysis_times"]] == [0.6, 3.0]
    for a in s["analysis_times"]:
        assert set(a["rel_pos_m"]) == {"x", "y", "z"} and a["d_rel_m"] > 0
    for key in (
        "min_clearance_m",
        "min_clearance_time_s",
        "recontact",
        "spring_stroke_end_s",
        "mach_at_separation",
        "payload_axial_force_at_separation_n",
    ):
        assert key in s
    for png in ("relative_distance.png", "inertial_positions.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_recording_passes_rerun_verify(simulated):
    _rc, out = simulated
    assert_verifies(out / "separation.rrd")


def test_help_documents_every_option(capsys):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        text = p.format_help()
        for action in p._actions:
            if action.help == "==SUPPRESS==":
                continue
            assert action.help, f"{name}: {action.dest} has no help"
            for opt in action.option_strings:
                assert opt in text
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for opt in ("--out", "--set", "--quiet", "SCENARIO"):
        assert opt in text


def _bad_cases(tmp_path):
    def case(name, text):
        p = tmp_path / f"{name}.toml"
        p.write_text(text)
        return p

    return {
        "malformed": ([str(case("malformed", "[booster\n"))], "malformed TOML"),
        "unknown key": (
            [str(case("unknown", PAPER_TEXT.replace("[spring]", "[spring]\ncolor = 1", 1)))],
            "spring.color",
        ),
        "wrong type": (
            [str(case("type", PAPER_TEXT.replace("mass_kg = 90.0", 'mass_kg = "x"', 1)))],
            "booster.mass_kg",
        ),
        "negative mass": (["--set", "payload.mass_kg=-220"], "payload.mass_kg"),
        "zero mass": (["--set", "booster.mass_kg=0"], "booster.mass_kg"),
        "nan": (["--set", "spring.stiffness_n_m=nan"], "spring.stiffness_n_m"),
        "stroke": (["--set", "spring.compression_m=0"], "spring.compression_m"),
        "table": (
            [str(case("table", PAPER_TEXT.replace("mach = [0.2, 0.6,", "mach = [0.6, 0.2,", 1)))],
            "aero.booster.mach",
        ),
        "missing file": ([str(tmp_path / "nope.toml")], "file not found"),
    }


@pytest.mark.parametrize(
    "kind",
    [
        "malformed",
        "unknown key",
        "wrong type",
        "negative mass",
        "zero mass",
        "nan",
        "stroke",
        "table",
        "missing file",
    ],
)
def test_bad_input_exit_2_no_output(tmp_path, capsys, kind):
    argv, needle = _bad_cases(tmp_path)[kind]
    out = tmp_path / "out"
    rc = main(["simulate", *argv, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert needle in err and "Traceback" not in err
    assert err.count("\n") == 1  # one paragraph
    assert not out.exists()


def test_unwritable_output_exit_2_nothing_written(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    rc = main(["simulate", "--out", str(blocker / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and "is not a directory" in err
    assert blocker.read_text() == "not a directory"


def test_process_level_error_has_no_traceback(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "sepmj",
            "simulate",
            "--set",
            "booster.mass_kg=-1",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    assert "booster.mass_kg" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()


def test_init_writes_editable_paper_case(tmp_path, capsys):
    dest = tmp_path / "case.toml"
    assert main(["init", str(dest)]) == 0
    assert dest.read_text() == PAPER_TEXT
    assert scenario.load(dest) == scenario.load()
    assert main(["init", str(dest)]) == 2  # refuses to overwrite
    assert main(["init", str(dest), "--force"]) == 0


def test_diverged_run_exits_1_with_summary_and_no_mujoco_log(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    rc = main(
        [
            "simulate",
            "--set",
            "spring.stiffness_n_m=1e12",
            "--set",
            "integration.timestep_s=0.01",
            "--out",
            "o",
        ]
    )
    cap = capsys.readouterr()
    assert rc == 1
    assert "RUN FAILED" in cap.out and "n/a" in cap.out
    assert cap.err == ""
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["failed"] and s["fail_reason"]


def test_set_errors_name_the_override(capsys):
    assert main(["simulate", "--set", "booster.mass_kg=-1"]) == 2
    err = capsys.readouterr().err
    assert "--set booster.mass_kg=-1" in err


def test_stray_scene_xml_in_cwd_is_ignored(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scene.xml").write_text("<mujoco/>")
    sc = scenario.load(
        None, ["analysis.end_after_release_s=0.1", "analysis.times_after_release_s=[0.1]"]
    )
    from sepmj.sim.model import build

    assert build(sc).model.nv == 15


def test_no_command_declares_an_argument_twice():
    """A positional added twice swallows the first word (the `sweep FILE` bug)."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        dests = [a.dest for a in p._actions if a.dest != "help"]
        dup = {d for d in dests if dests.count(d) > 1}
        assert not dup, f"sepmj {name} declares {sorted(dup)} more than once"
