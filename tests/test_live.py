"""Rerun's live options on `sepmj simulate` and `sepmj mc` (sepmj.views.live)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from sepmj.cli.main import build_parser, main
from sepmj.views import live

SETS = ["analysis.end_after_release_s=0.6", "analysis.times_after_release_s=[0.3, 0.6]"]
SHORT = [a for s in SETS for a in ("--set", s)]
LIVE = ("--spawn", "--connect", "--url", "--serve", "--save", "--stdout", "--headless")


@pytest.mark.parametrize("command", ["simulate", "mc"])
def test_live_options_on_the_command(command):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    opts = [o for a in sub._actions for o in a.option_strings]
    for opt in LIVE:
        assert opts.count(opt) == 1, opt  # present once: no clash with sepmj's own options
    args = parser.parse_args([command])
    # the default stays writing the file only, for headless machines
    assert not live.wanted(args) and live.live_sinks(args) == []
    args = parser.parse_args([command, "--connect", "--url", "rerun+http://127.0.0.1:1/proxy"])
    assert live.wanted(args) and len(live.live_sinks(args)) == 1


def test_stdout_carries_the_recording_and_save_copies_it(tmp_path):
    out, copy = tmp_path / "out", tmp_path / "copy.rrd"
    code = (
        "import sys; from sepmj.cli.main import main; "
        f"sys.exit(main(['simulate', *{SHORT!r}, '--out', {str(out)!r}, '--stdout', "
        f"'--save', {str(copy)!r}]))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=600)
    assert proc.returncode == 0, proc.stderr.decode()
    written = (out / "separation.rrd").read_bytes()
    assert proc.stdout == written  # the .rrd stream alone: `| rerun -` reads it
    assert copy.read_bytes() == written
    assert b"wrote" in proc.stderr  # the summary went to stderr


def test_mc_says_it_wrote_the_recording(tmp_path, capsys):
    out = tmp_path / "mc"
    args = ["mc", *SHORT, "--runs", "4", "--chunk-size", "4", "--out", str(out), "--rrd"]
    assert main([*args, "--no-progress"]) == 0
    assert (out / "campaign.rrd").is_file()
    assert "campaign.rrd" in capsys.readouterr().out
