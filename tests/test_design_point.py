"""`sepmj simulate --from DIR --design-point`: the FORM design point, replayed alone,
lands on the limit state it was found on."""

from __future__ import annotations

import json

import pytest

from sepmj.cli.main import main

# FORM stops when |g| / g0 < 1e-3 (reliability.form's tol_g): at the design
# point d_rel(+3 s) - safe is within about 1e-3 of its value at the start
# (tens of metres), so a few centimetres.
ON_LIMIT_STATE_M = 0.1


@pytest.mark.slow
def test_design_point_replay_lands_on_the_limit_state(tmp_path, capsys):
    rel, sim = tmp_path / "rel", tmp_path / "sim"
    assert main(["reliability", "--event", "d_rel@3<safe", "--method", "form",
                 "--out", str(rel), "--quiet"]) == 0  # fmt: skip
    r = json.loads((rel / "reliability.json").read_text())
    assert (rel / "scenario.toml").exists() and r["design_point"]
    assert main(["simulate", "--from", str(rel), "--design-point", "--out", str(sim),
                 "--quiet"]) == 0  # fmt: skip
    s = json.loads((sim / "summary.json").read_text())
    assert s["design_point"]["inputs"] == r["design_point"]
    d3 = next(x["d_rel_m"] for x in s["analysis_times"] if abs(x["t_after_release_s"] - 3) < 1e-9)
    safe = r["design_point"]["analysis.safe_distance_m"]
    assert abs(d3 - safe) < ON_LIMIT_STATE_M


@pytest.mark.parametrize(
    ("args", "msg"),
    [
        (["--design-point"], "needs --from DIR"),
        (["--design-point", "--from", "{tmp}"], "not a `sepmj reliability` directory"),
        (["--design-point", "--from", "{tmp}", "--sample", "3"], "give no SCENARIO"),
    ],
)
def test_design_point_bad_input(tmp_path, capsys, args, msg):
    out = tmp_path / "o"
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    assert main(["simulate", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err and not out.exists()
