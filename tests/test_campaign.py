"""Monte Carlo and FOSM campaigns: determinism, batch = plain loop, read-back,
failures, kill and resume, replay. Reduced sizes; the 20,000-run paper campaign
is a command (README "Performance"), not a test."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.core.paths import mjcf_dir
from sepmj.sim import engine
from sepmj.sim.sims import BatchSim
from sepmj.uq import mc, mcstats, runner, store, uncertainty
from tests.conftest import variant

SHORT = ["analysis.end_after_release_s=0.6", "analysis.times_after_release_s=[0.3, 0.6]"]


def _default_sigint() -> None:
    """In the child before exec: SIGINT back to its default action."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def make(tmp_path, name, runs=24, chunk=8, seed=3, sets=SHORT, threads=1):
    out = tmp_path / name
    store.prepare(out, None, list(sets), "mc", runs, seed, chunk)
    assert runner.run_mc(out, threads=threads, progress=False)
    with np.load(out / store.SAMPLES_NPZ) as z:
        return out, {k: z[k] for k in z.files}


def assert_tables_identical(a, b):
    assert set(a) == set(b)
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"), k


def test_same_seed_same_table_and_other_seed_differs(tmp_path):
    _, a = make(tmp_path, "a")
    _, b = make(tmp_path, "b")
    assert_tables_identical(a, b)
    _, c = make(tmp_path, "c", seed=4)
    assert not np.array_equal(a["inputs"], c["inputs"])


@pytest.mark.slow
def test_threads_and_chunk_sizes_do_not_change_results(tmp_path):
    _, ref = make(tmp_path, "t1", chunk=8, threads=1)
    _, t2 = make(tmp_path, "t2", chunk=8, threads=2)
    _, c5 = make(tmp_path, "c5", chunk=5, threads=2)
    _, c24 = make(tmp_path, "c24", chunk=24, threads=1)
    for other in (t2, c5, c24):
        assert_tables_identical(ref, other)


def test_batch_equals_plain_loop_on_paper_case():
    sc = variant(*SHORT)
    params = uncertainty.resolve(sc)
    x = uncertainty.sample(params, uncertainty.correlation_matrix(sc), 9, np.arange(4))
    ov = {q.path: x[:, k] for k, q in enumerate(params)}
    fast = engine.Engine(sc, 4, ov, nthread=2).run()
    ref = engine.Engine(sc, 4, ov).run(reference=True)
    for k, v in mc.sample_columns(fast).items():
        w = mc.sample_columns(ref)[k]
        assert np.array_equal(v, w, equal_nan=v.dtype.kind == "f"), k  # bit for bit


def test_sampled_values_reach_the_compiled_models():
    sc = variant(*SHORT)
    n = 5
    rng = np.random.default_rng(1)
    ov = {
        "spring.stiffness_n_m": 20000 * (1 + 0.1 * rng.normal(size=n)),
        "booster.mass_kg": 90 * (1 + 0.02 * rng.normal(size=n)),
        "payload.mass_kg": 220 * (1 + 0.02 * rng.normal(size=n)),
        "parachute.riser_stiffness_n_m": 60000 * (1 + 0.1 * rng.normal(size=n)),
        "aero.payload.ca_scale": 1 + 0.1 * rng.normal(size=n),
    }
    eng = engine.Engine(sc, n, ov, nthread=1)
    sim = BatchSim(eng.vehicle.model, n, 1)
    eng.apply_model_values(sim)
    v = eng.vehicle
    for i in range(n):
        m = sim.b.get_model(i)  # the model simulation i really steps
        assert m.tendon_stiffness[v.tendon["spring"]] == ov["spring.stiffness_n_m"][i]
        assert m.tendon_stiffness[v.tendon["riser"]] == ov["parachute.riser_stiffness_n_m"][i]
        assert m.body_mass[v.body["booster"]] == ov["booster.mass_kg"][i]
        mp = m.body_mass[v.body["payload"]] + m.body_mass[v.body["chute"]]
        assert mp == pytest.approx(ov["payload.mass_kg"][i], rel=1e-14)
        # derived constants follow the masses (mj_setConst ran per world)
        assert m.body_subtreemass[v.body["booster"]] == ov["booster.mass_kg"][i]
    res = eng.run()
    for k in ("spring.stiffness_n_m", "booster.mass_kg", "parachute.riser_stiffness_n_m"):
        assert np.array_equal(res.model_values[k], ov[k])
    # a force-level value reaches the physics: axial force at separation scales with C_A
    ca = ov["aero.payload.ca_scale"]
    only_ca = engine.Engine(sc, n, {"aero.payload.ca_scale": ca}, nthread=1).run()
    base = engine.Engine(sc, 1, nthread=1).run().payload_axial_n_at_sep[0]
    assert only_ca.payload_axial_n_at_sep / base == pytest.approx(ca, rel=1e-12)
    assert np.array_equal(eng.p.aero.payload.ca_scale, ca)


def test_diverging_sample_recorded_as_failed(tmp_path, monkeypatch):
    real = uncertainty.sample

    def poisoned(params, corr, seed, index):
        x = real(params, corr, seed, index)
        k = [q.path for q in params].index("spring.stiffness_n_m")
        x[np.asarray(index) == 3, k] = 1e13  # explicit Euler is unstable at this stiffness
        return x

    monkeypatch.setattr(uncertainty, "sample", poisoned)
    out, t = make(tmp_path, "f", runs=8, chunk=4)
    assert t["failed"].tolist() == [i == 3 for i in range(8)]
    assert t["fail_reason"][3] and np.isnan(t["d_rel_m"][3]).all()
    assert np.isfinite(t["d_rel_m"][np.arange(8) != 3]).all()
    st = json.loads((out / "stats.json").read_text())
    assert st["failed"] == 1 and st["failed_samples"][0]["index"] == 3
    assert st["failed_samples"][0]["inputs"]["spring.stiffness_n_m"] == 1e13
    assert st["outputs"]["d_rel_m"]["0.3"]["n"] == 7
    p = st["p_unsafe"]["0.3"]
    assert p["n"] == 7 and p["failed_counted_as_event"]["p"] >= p["p"]


def _mc_cmd(*args):
    return [sys.executable, "-m", "sepmj", "mc", "--no-progress", "--quiet", *args]


@pytest.mark.slow
def test_killed_campaign_resumes_to_identical_table(tmp_path):
    sets = [a for s in SHORT for a in ("--set", s)]
    common = ["--runs", "60", "--chunk-size", "3", "--seed", "5", "--threads", "1", *sets]
    out = tmp_path / "killed"
    proc = subprocess.Popen(_mc_cmd(*common, "--out", str(out)), stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if len(list((out / "chunks").glob("[0-9]*.npz"))) >= 2:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = sorted(p.name for p in (out / "chunks").glob("[0-9]*.npz"))
    assert 2 <= len(done) < 20, f"the kill must land mid-campaign ({len(done)} of 20 done)"
    before = {n: (out / "chunks" / n).read_bytes() for n in done}
    r = subprocess.run(_mc_cmd("--resume", str(out)), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    for n, b in before.items():  # finished chunks were neither redone nor lost
        assert (out / "chunks" / n).read_bytes() == b
    ref_out = tmp_path / "ref"
    r = subprocess.run(_mc_cmd(*common, "--out", str(ref_out)), capture_output=True, timeout=300)
    assert r.returncode == 0
    with np.load(out / "samples.npz") as a, np.load(ref_out / "samples.npz") as b:
        assert_tables_identical({k: a[k] for k in a.files}, {k: b[k] for k in b.files})


@pytest.mark.slow
def test_ctrl_c_stops_at_chunk_boundary_and_says_how_to_resume(tmp_path):
    sets = [a for s in SHORT for a in ("--set", s)]
    out = tmp_path / "int"
    proc = subprocess.Popen(
        _mc_cmd("--runs", "200", "--chunk-size", "4", "--threads", "1", *sets, "--out", str(out)),
        stderr=subprocess.PIPE,
        text=True,
        # Ctrl-C as a terminal delivers it: with SIGINT's default action, whatever
        # this test runner inherited (a shell's background job starts with SIGINT
        # ignored, and an ignored signal stays ignored across exec)
        preexec_fn=_default_sigint,
    )
    # a fresh venv compiles numba's caches before the first chunk: on a loaded
    # 2-core machine that alone can take minutes, so wait up to 5 for it
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not list((out / "chunks").glob("[0-9]*.npz")):
        time.sleep(0.02)
    assert list((out / "chunks").glob("[0-9]*.npz")), "no chunk within 5 minutes"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert f"sepmj mc --resume {out}" in err and "Traceback" not in err
    assert not (out / "samples.npz").exists()
    for p in (out / "chunks").glob("[0-9]*.npz"):  # every kept chunk is complete
        with np.load(p) as z:
            assert len(z["index"]) == 4
    assert not list((out / "chunks").glob(".*"))


def test_an_interrupt_does_not_wait_for_cancelled_tasks_that_are_never_marked_done():
    """A Dask future cancelled just as its result arrives is never marked done
    (`distributed.cfexecutor` sets a result on a cancelled future, which fails):
    Ctrl-C then hung `sepmj mc --workers 2` for ever. The loop waits only for
    tasks that were running when it was interrupted."""
    import threading
    from concurrent.futures import Future

    class NeverDone:
        window = None

        def submit(self, fn, *args):
            return Future()  # cancel() succeeds; nothing ever notifies waiters

        def request_stop(self):
            pass

    def interrupt():
        raise KeyboardInterrupt

    raised: list = []

    def loop():
        try:
            tasks = [(k, None, ()) for k in range(3)]
            runner.run_tasks(NeverDone(), tasks, lambda k, f: None, on_poll=interrupt)
        except KeyboardInterrupt:
            raised.append(True)

    t = threading.Thread(target=loop, daemon=True)
    t.start()
    t.join(timeout=10 * runner.POLL_S + 5)
    assert raised, "run_tasks still waits for cancelled tasks after Ctrl-C"


def test_replay_sample_reproduces_stored_outputs(tmp_path, capsys):
    out, t = make(tmp_path, "r", runs=6, chunk=3)
    for args in (["--sample", "4"], ["--worst"]):
        dest = tmp_path / ("rep" + args[0])
        assert main(["simulate", "--from", str(out), *args, "--out", str(dest)]) == 0
        s = json.loads((dest / "summary.json").read_text())
        assert s["replay"]["reproduces_stored_outputs_exactly"] is True
        assert (dest / "separation.rrd").exists()
    k = s["replay"]["sample"]
    assert k == mcstats.worst_sample(t)
    assert main(["simulate", "--from", str(out), "--sample", "99"]) == 2


def test_fosm_and_compare_cli(tmp_path, capsys):
    f, m, c = tmp_path / "f", tmp_path / "m", tmp_path / "c"
    sets = [a for s in SHORT for a in ("--set", s)]
    assert main(["fosm", *sets, "--out", str(f), "--quiet"]) == 0
    st = json.loads((f / "stats.json").read_text())
    assert st["runs"] == 2 * len(st["parameters"]) + 1
    for t in ("0.3", "0.6"):
        o = st["outputs"]["d_rel_m"][t]
        assert {"mean", "std", "minus3sigma", "plus3sigma"} <= set(o)
        assert sum(o["importance"].values()) == pytest.approx(1.0)
    assert (
        main(
            [
                "mc",
                *sets,
                "--runs",
                "12",
                "--chunk-size",
                "6",
                "--out",
                str(m),
                "--quiet",
                "--no-progress",
            ]
        )
        == 0
    )
    ms = json.loads((m / "stats.json").read_text())
    assert ms["runs"] == 12 and ms["seed"] is not None and ms["method"] == "mc"
    assert main(["compare", str(f), str(m), "--out", str(c), "--quiet"]) == 0
    text = (c / "report.md").read_text()
    assert "Table 4" in text and "Table 3" in text and "P(recontact)" in text
    for name in (
        "convergence.png",
        "histograms.png",
        "payload_drag_pdf.png",
        "envelope.png",
        "samples.csv",
    ):
        assert (m / name).exists()
    assert (f / "envelope.png").exists() and (f / "importance.png").exists()
    # a reliability result beside them
    rel = tmp_path / "rel"
    rel.mkdir()
    r = {"event": "d_rel@3<safe", "method": "is", "p": 0.0197, "ci95": [0.0182, 0.0212],
         "cov": 0.039, "beta": 2.0476, "runs": 1878, "failed": 0}  # fmt: skip
    (rel / "reliability.json").write_text(json.dumps(r))
    c2 = tmp_path / "cmp2"
    assert main(["compare", str(f), str(m), "--reliability", str(rel), "--out", str(c2),
                 "--quiet"]) == 0  # fmt: skip
    text = (c2 / "report.md").read_text()
    assert "| d_rel@3<safe | IS | 0.0197 | [0.0182, 0.0212] | 0.039 | 2.048 | 1878 | 0 |" in text
    assert main(["compare", str(f), str(m), "--reliability", str(tmp_path / "none"),
                 "--out", str(tmp_path / "cmp3")]) == 2  # fmt: skip
    assert "no reliability.json" in capsys.readouterr().err
    assert not (tmp_path / "cmp3").exists()


def test_mc_bad_input(tmp_path, capsys):
    assert main(["mc", "--set", "booster.mass_kg=-3", "--out", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x").exists()
    assert main(["mc", "--resume", str(tmp_path)]) == 2
    assert "not a campaign directory" in capsys.readouterr().err


def test_record_cli_writes_campaign_recording(tmp_path, capsys):
    out, _t = make(tmp_path, "rec", runs=6, chunk=3)
    assert main(["record", str(out), "--trajectories", "4", "--quiet"]) == 0
    rrd = out / "campaign.rrd"
    assert rrd.exists() and rrd.stat().st_size > 0
    assert not list(out.glob(".*partial*"))
    assert main(["record", str(tmp_path / "nope")]) == 2


def test_a_model_next_to_the_scenario_is_pinned_in_the_campaign_copy(tmp_path):
    """The campaign keeps a copy of the scenario elsewhere: a model found next to
    the original file must still be the one the copy (and replay) uses."""
    src = tmp_path / "case"
    src.mkdir()
    shutil.copyfile(mjcf_dir() / "scene.xml", src / "my_scene.xml")
    shutil.copyfile(mjcf_dir() / "vehicle.xml", src / "vehicle.xml")
    text = scenario.packaged_scenario_path().read_text()
    (src / "case.toml").write_text(text.replace('mjcf = "scene.xml"', 'mjcf = "my_scene.xml"'))
    out = tmp_path / "mc"
    sc, cfg = store.prepare(out, str(src / "case.toml"), [], "mc", 4, 1, 2)
    assert sc.mjcf == str(src / "my_scene.xml")
    assert cfg.overrides == (f'mjcf="{src / "my_scene.xml"}"',)
    assert store.campaign_scenario(out, cfg).mjcf == sc.mjcf
