"""The Python API (`sepmj.api`, the names of `sepmj`): load with overrides,
validation as `--set`, simulate with arrays and units, and the four studies.

* `sepmj simulate` and `sepmj.simulate()` write and return the same
  summary.json, for the paper case and for a vehicle;
* a change made in Python (`dataclasses.replace`) is refused with the message
  `--set` gives for it, by every function;
* each result's tables agree with its JSON document and with the physics they
  describe (d_rel is the distance between the bodies' CGs; alpha^2 shares sum
  to 1; FORM's P is Phi(-beta)).
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import sepmj
from sepmj.cli.main import main
from sepmj.core.errors import ScenarioError, SepmjError

ROOT = Path(__file__).resolve().parents[1]

SHORT = {"analysis.end_after_release_s": 0.6, "analysis.times_after_release_s": [0.3, 0.6]}
SHORT_SET = [f"{k}={v}" for k, v in SHORT.items()]


@pytest.fixture(scope="module")
def short():
    return sepmj.load("paper", SHORT)


@pytest.fixture(scope="module")
def short_run(short):
    return sepmj.simulate(short)


def _env() -> dict[str, str]:
    """The environment of a fresh interpreter that imports this checkout's sepmj."""
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    return dict(os.environ, PYTHONPATH=path)


def _cli_error(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("sepmj: error: ")
    return err.removeprefix("sepmj: error: ")


def test_the_package_exports_the_facade():
    for name in ("load", "simulate", "fosm", "monte_carlo", "reliability", "sensitivity"):
        assert name in sepmj.__all__
        assert getattr(sepmj, name) is getattr(sepmj.api, name)
        assert getattr(sepmj, name).__doc__
    assert sepmj.SepmjError is SepmjError


def test_importing_the_api_leaves_mujoco_unimported():
    code = "import sys, sepmj; sepmj.load; sepmj.simulate; print('mujoco' in sys.modules)"
    r = subprocess.run(
        [sys.executable, "-c", code], env=_env(), capture_output=True, text=True, timeout=120
    )
    assert r.stdout.strip() == "False", r.stderr


def test_overrides_as_a_dict_as_keywords_and_as_set_strings_agree():
    a = sepmj.load("paper", {"payload.mass_kg": 400.0, "analysis.times_after_release_s": [0.6]})
    b = sepmj.load("paper", ["payload.mass_kg=400.0", "analysis.times_after_release_s=[0.6]"])
    c = sepmj.load(payload__mass_kg=400.0, analysis__times_after_release_s=(0.6,))
    assert a == b == c
    assert a.payload.mass_kg == 400.0 and a.analysis.times_after_release_s == (0.6,)
    assert a != sepmj.load("paper")
    v = sepmj.load("strapon", bodies__core__mass_kg=1234.5)
    assert v.body("core").mass_kg == 1234.5


@pytest.mark.parametrize(
    "value",
    [1, -2.5, 1e300, True, "a \"quoted\" path\\x", [1.0, 2.0], ((0.0, 1.0), (2.0, 3.0)),
     {"a": 1, "b c": [True]}, np.float64(0.1), np.arange(3)],
)  # fmt: skip
def test_a_python_value_reads_back_from_its_toml_text(value):
    from sepmj.api.scenarios import to_raw, toml_value

    back = tomllib.loads(f"v = {toml_value(value)}")["v"]
    assert back == to_raw(value)


def test_a_value_toml_cannot_hold_is_refused():
    with pytest.raises(ScenarioError, match="payload.mass_kg.*no TOML value"):
        sepmj.load("paper", {"payload.mass_kg": None})


@pytest.mark.parametrize(
    ("name", "key"), [("paper", "payload.mass_kg"), ("paper-vehicle", "bodies.payload.mass_kg")]
)
def test_a_bad_override_gives_the_message_of_set(capsys, tmp_path, name, key):
    cli = _cli_error(capsys, ["simulate", name, "--set", f"{key}=-1", "--out", str(tmp_path)])
    with pytest.raises(ScenarioError) as e:
        sepmj.load(name, {key: -1})
    assert str(e.value) == cli
    assert "must be > 0" in cli and f"--set {key}=-1" in cli


def _negative_mass(sc):
    if hasattr(sc, "bodies"):
        bodies = tuple(
            dataclasses.replace(b, mass_kg=-1.0) if b.name == "payload" else b for b in sc.bodies
        )
        return dataclasses.replace(sc, bodies=bodies), "bodies.payload.mass_kg"
    # a vehicle flown in its two-stage form (paper-vehicle) is checked in its own paths
    key = "bodies.payload.mass_kg" if sc.origin.vehicle_format else "payload.mass_kg"
    return dataclasses.replace(sc, payload=dataclasses.replace(sc.payload, mass_kg=-1.0)), key


@pytest.mark.parametrize("name", ["paper", "paper-vehicle"])
def test_a_replaced_value_is_checked_as_set_checks_it(capsys, tmp_path, name):
    """The issue's new user: a negative mass set with dataclasses.replace ended
    in a MuJoCo compile error; now every function refuses it as --set does."""
    bad, key = _negative_mass(sepmj.load(name))
    cli = _cli_error(capsys, ["simulate", name, "--set", f"{key}=-1.0", "--out", str(tmp_path)])
    calls = [
        sepmj.check,
        sepmj.simulate,
        sepmj.fosm,
        lambda s: sepmj.monte_carlo(s, 4),
        lambda s: sepmj.reliability(s, "recontact", method="form"),
        lambda s: sepmj.sensitivity(s, 16),
    ]
    for f in calls:
        with pytest.raises(ScenarioError) as e:
            f(bad)
        assert str(e.value) == cli
    assert not any(tmp_path.iterdir())


def test_check_keeps_a_valid_change_as_an_override(short):
    sc = dataclasses.replace(short, spring=dataclasses.replace(short.spring, stiffness_n_m=25e3))
    c = sepmj.check(sc)
    assert c == sc and c.spring.stiffness_n_m == 25e3
    assert c.origin.overrides == (*short.origin.overrides, "spring.stiffness_n_m=25000.0")
    assert sepmj.check(short) == short and sepmj.check(short).origin == short.origin
    # a cross-field rule names the change too
    heavy = dataclasses.replace(short, parachute=dataclasses.replace(short.parachute, mass_kg=1e6))
    with pytest.raises(ScenarioError, match=r"--set parachute.mass_kg=1000000.0 .*less than"):
        sepmj.check(heavy)


def test_check_names_the_change_not_the_override_it_replaces():
    sc = sepmj.load("paper", {"payload.mass_kg": 400.0, "spring.stiffness_n_m": 21e3})
    bad, _ = _negative_mass(sc)
    with pytest.raises(ScenarioError, match=r"--set payload.mass_kg=-1.0 \(on"):
        sepmj.check(bad)
    ok = dataclasses.replace(bad, payload=dataclasses.replace(bad.payload, mass_kg=300.0))
    assert sepmj.check(ok).origin.overrides == (
        "spring.stiffness_n_m=21000.0",
        "payload.mass_kg=300.0",
    )


def test_check_of_a_change_no_override_can_say_and_of_a_scenario_without_file(short):
    from sepmj.core.schema import Origin

    assert sepmj.check(dataclasses.replace(short, reference=None)).reference is None
    loose = dataclasses.replace(short, origin=Origin())
    assert sepmj.check(loose) == short
    bad, _ = _negative_mass(loose)
    with pytest.raises(ScenarioError, match=r"<dict>: key 'payload.mass_kg': must be > 0"):
        sepmj.check(bad)
    with pytest.raises(ScenarioError, match="has no file to keep"):
        sepmj.monte_carlo(loose, 4)
    with pytest.raises(TypeError):
        sepmj.check({"name": "x"})


def test_cli_and_api_give_the_same_paper_summary(tmp_path, short_run):
    out = tmp_path / "cli"
    argv = ["simulate", "--out", str(out), "--quiet"]
    assert main(argv + [a for s in SHORT_SET for a in ("--set", s)]) == 0
    assert (out / "summary.json").read_text() == json.dumps(short_run.summary, indent=2) + "\n"


def test_cli_and_api_give_the_same_vehicle_summary(tmp_path):
    sets = ["analysis.end_after_release_s=1.0", "analysis.times_after_release_s=[0.5, 1.0]"]
    run = sepmj.simulate(sepmj.load("fairing", sets))
    out = tmp_path / "cli"
    argv = ["simulate", "fairing", "--out", str(out), "--quiet"]
    assert main(argv + [a for s in sets for a in ("--set", s)]) == 0
    assert (out / "summary.json").read_text() == json.dumps(run.summary, indent=2) + "\n"
    assert run.scenario_format == "vehicle" and not run.failed
    _trajectories_are_consistent(run)
    assert list(run.pairs) == [p.name for p in run.run.pairs]
    assert list(run.bodies) == list(run.scenario.body_names)


def _trajectories_are_consistent(run):
    """Every series has its unit and T samples; each pair's d_rel is the
    distance between its bodies' CGs."""
    t = run.t_s
    assert t.ndim == 1 and np.all(np.diff(t) > 0)
    assert set(run.series) == set(run.units)
    for k, v in run.series.items():
        assert v.shape[0] == t.size, k
    for b in run.bodies.values():
        assert b.pos_m.shape == b.vel_m_s.shape == (t.size, 3)
        assert set(b.series) == set(b.units) and b.units["pos_m"] == "m"
    for name, p in run.pairs.items():
        a, b = name.split("-")
        d = np.linalg.norm(run.bodies[a].pos_m - run.bodies[b].pos_m, axis=1)
        np.testing.assert_allclose(p["d_rel_m"], d, rtol=1e-9, atol=1e-9)
        assert np.all(p["clearance_m"] <= p["d_rel_m"] + 1e-9)


def test_simulate_gives_each_body_its_trajectory_with_units(short_run, tmp_path):
    r = short_run
    assert r.scenario_format == "paper" and not r.failed
    assert set(r.bodies) == {"booster", "payload", "chute"} and r.bodies["chute"].quat_wxyz is None
    _trajectories_are_consistent(r)
    assert r.units["booster-payload.d_rel_m"] == "m" and r.units["t_s"] == "s"
    assert r.units["riser_tension_n"] == "N" and r.units["booster.q_pa"] == "Pa"
    # the series are the engine's trace, renamed; the summary is the run's
    raw = r.run.trace.arrays()
    np.testing.assert_array_equal(r.series["booster-payload.d_rel_m"], raw["d_rel"][:, 0])
    assert r.summary["scenario"] == "paper"
    q = np.linalg.norm(r.bodies["payload"].quat_wxyz, axis=1)
    np.testing.assert_allclose(q, 1.0, atol=1e-9)
    fig = r.plot(tmp_path / "run.png")
    assert (tmp_path / "run.png").stat().st_size > 1000 and len(fig.axes) == 2


def test_a_diverging_run_is_a_result_and_leaves_no_mujoco_log(tmp_path):
    """As on the command line, MuJoCo's warnings are data: a run that diverges
    returns failed, and writes no MUJOCO_LOG.TXT into the working directory."""
    code = (
        "import sepmj; r = sepmj.simulate(sepmj.load('paper', {'analysis.end_after_release_s': "
        "0.6, 'analysis.times_after_release_s': [0.6], 'spring.stiffness_n_m': 1e13})); "
        "print(r.failed, r.summary['fail_reason'])"
    )
    r = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("True diverged") and "WARNING" not in r.stdout + r.stderr
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_simulate_takes_a_name_or_a_path(tmp_path):
    f = tmp_path / "mine.toml"
    from sepmj.core.scenario import packaged_scenario_path

    text = packaged_scenario_path("paper").read_text()
    short = text.replace("end_after_release_s = 3.0", "end_after_release_s = 0.6")
    f.write_text(
        short.replace("times_after_release_s = [0.6, 3.0]", "times_after_release_s = [0.6]")
    )
    r = sepmj.simulate(f)
    assert r.scenario.origin.file == str(f) and r.t_s[-1] == pytest.approx(0.6)
    assert r.scenario == sepmj.load(
        "paper", SHORT_SET[:1] + ["analysis.times_after_release_s=[0.6]"]
    )
    # what a name or None stands for
    from sepmj.api.scenarios import resolve_scenario

    assert resolve_scenario("paper") == resolve_scenario(None) == sepmj.load()
    assert resolve_scenario("fairing").name == "fairing"


def test_fosm_tables_are_its_statistics(short, tmp_path):
    f = sepmj.fosm(short, threads=1)
    assert f.stats["method"] == "fosm" and f.stats["runs"] == 2 * len(f.parameters) + 1
    t = f.table
    n = len(t["output"])
    assert n == sum(len(v) for v in f.stats["outputs"].values()) and n > 0
    for i in range(n):
        o = f.stats["outputs"][t["output"][i]][f"{t['t_s'][i]:g}"]
        assert t["mean"][i] == o["mean"] and t["std"][i] == o["std"]
        assert t["minus3sigma"][i] < t["mean"][i] < t["plus3sigma"][i]
    for per_t in f.importance.values():
        for imp in per_t.values():
            if any(imp.values()):
                assert sum(imp.values()) == pytest.approx(1.0)
    assert set(f.p_unsafe) == {0.3, 0.6}
    assert len(f.plot(tmp_path / "f.png").axes) == len(f.stats["outputs"])


def test_monte_carlo_returns_its_samples(short, tmp_path):
    out = tmp_path / "mc"
    m = sepmj.monte_carlo(short, 8, seed=3, chunk_size=4, threads=1, out=out)
    assert m.out == out and (out / "stats.json").exists()
    assert m.stats == json.loads((out / "stats.json").read_text())
    assert m.inputs.shape == (8, len(m.parameters))
    with np.load(out / "samples.npz") as z:
        np.testing.assert_array_equal(z["d_rel_m"], m.samples["d_rel_m"])
        assert tuple(z["input_paths"]) == m.parameters
    # a temporary campaign: the same samples, nothing left behind
    t = sepmj.monte_carlo(short, 8, seed=3, chunk_size=4, threads=1)
    assert t.out is None
    np.testing.assert_array_equal(t.inputs, m.inputs)
    np.testing.assert_array_equal(t.samples["d_rel_m"], m.samples["d_rel_m"])
    k = (t.table["output"] == "d_rel_m") & (t.table["t_s"] == 0.6)
    good = ~m.samples["failed"].astype(bool)
    assert t.table["mean"][k][0] == pytest.approx(m.samples["d_rel_m"][good, 1].mean())


def test_reliability_form(short):
    from scipy.stats import norm

    r = sepmj.reliability(short, "d_rel@0.6<safe", method="form", threads=1)
    assert r.method == "form" and r.beta is not None and r.runs > 0
    assert r.data["form"]["p"] == pytest.approx(norm.cdf(-r.beta))
    assert set(r.design_point) == set(r.importance) and len(r.design_point) == 6
    assert sum(r.importance.values()) == pytest.approx(1.0)


def test_reliability_refuses_options_the_method_does_not_use(short):
    with pytest.raises(SepmjError, match="--runs-per-level"):
        sepmj.reliability(short, "recontact", method="subset", runs=100)
    with pytest.raises(SepmjError, match="search"):
        sepmj.reliability(short, "recontact", method="form", runs_per_level=100)


def test_sensitivity_indices(short, tmp_path):
    s = sepmj.sensitivity(short, 64, seed=1, outputs=["d_rel@0.6"], threads=1)
    assert s.outputs == ("d_rel_m@0.6",) and s.n_base == 8 and s.runs == s.data["runs"]
    for o in s.outputs:
        assert set(s.first_order[o]) == set(s.total_order[o]) == set(s.parameters)
        for p in s.parameters:
            lo, hi = s.first_order_ci95[o][p]
            assert lo <= hi
    assert s.data["outputs"]["d_rel_m@0.6"]["total_order"] == s.total_order["d_rel_m@0.6"]
    assert len(s.plot(tmp_path / "s.png").axes) == 1


@pytest.mark.slow
def test_the_studies_write_what_the_api_returns(short, tmp_path):
    """fosm and mc: the command's JSON is the API's document, byte for byte."""
    sets = [a for s in SHORT_SET for a in ("--set", s)]
    assert main(["fosm", "--out", str(tmp_path / "f"), "--quiet", "--threads", "1", *sets]) == 0
    f = sepmj.fosm(short, threads=1)
    assert (tmp_path / "f" / "stats.json").read_text() == json.dumps(f.stats, indent=2) + "\n"
    argv = ["mc", "--out", str(tmp_path / "m"), "--quiet", "--runs", "6", "--chunk-size", "3"]
    assert main([*argv, "--threads", "1", "--seed", "5", *sets]) == 0
    m = sepmj.monte_carlo(short, 6, seed=5, chunk_size=3, threads=1)
    assert json.loads((tmp_path / "m" / "stats.json").read_text()) == m.stats
