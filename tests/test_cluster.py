"""Campaigns on a Dask cluster (a LocalCluster of 2 worker processes on 127.0.0.1):
identical results to the in-process engine, a worker killed mid-chunk, resume
across a client restart, an unreachable scheduler, Ctrl-C."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.exec import cluster
from sepmj.exec.cluster import DaskExecutor
from sepmj.uq import runner, store
from tests.test_campaign import SHORT, assert_tables_identical, make

RUNS, CHUNK, SEED = 48, 6, 11  # 8 chunks: more than the 2 workers hold at once


def _default_sigint_own_group() -> None:
    """In the child before exec: SIGINT back to its default action, and a process
    group of its own (as a terminal's foreground job) for the test's Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    os.setpgid(0, 0)


@pytest.fixture(scope="module")
def local_cluster():
    with cluster.open_client(workers=2) as client:
        yield client


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The same campaign on the in-process engine."""
    out, table = make(tmp_path_factory.mktemp("ref"), "ref", RUNS, CHUNK, SEED)
    return out, table


def _table(out):
    with np.load(out / store.SAMPLES_NPZ) as z:
        return {k: z[k] for k in z.files}


def _prepare(out):
    store.prepare(out, None, list(SHORT), "mc", RUNS, SEED, CHUNK)


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_cluster_gives_the_in_process_table_and_stats(tmp_path, local_cluster, reference):
    ref_out, ref = reference
    assert len(local_cluster.scheduler_info()["workers"]) == 2
    out = tmp_path / "dask"
    _prepare(out)
    assert runner.run_mc(out, client=local_cluster, progress=False)
    assert_tables_identical(_table(out), ref)  # bit for bit
    for name in (store.STATS, store.SAMPLES_CSV):
        assert (out / name).read_text() == (ref_out / name).read_text(), name
    assert not list((out / "chunks").glob(".*"))  # no temporary file left


def test_resume_across_a_client_restart(tmp_path, local_cluster, reference):
    from distributed import Client

    address = local_cluster.scheduler.address
    out = tmp_path / "resume"
    _prepare(out)
    with Client(address, timeout=10) as first:  # this client goes away mid-campaign
        assert not runner.run_mc(out, client=first, progress=False, max_chunks=3)
    kept = {p.name: p.read_bytes() for p in (out / "chunks").glob("[0-9]*.npz")}
    assert len(kept) == 3 and not (out / store.SAMPLES_NPZ).exists()
    rc = main(["mc", "--resume", str(out), "--scheduler", address, "--quiet"])
    assert rc == 0
    for name, data in kept.items():  # finished chunks were neither redone nor lost
        assert (out / "chunks" / name).read_bytes() == data
    assert_tables_identical(_table(out), reference[1])


# The connect timeout the unreachable-scheduler test asks for, s: short, so that
# the test is quick; the bound below is on behaviour, not on the machine's speed.
SHORT_CONNECT_S = 2


@pytest.mark.slow
def test_unreachable_scheduler_exits_2_naming_its_timeout_and_writes_nothing(tmp_path):
    """An unreachable scheduler ends in exit 2 with one line that names the
    address and the timeout asked for. No wall-clock bound: a machine at load 10
    breaks those (#36); the timeout's own effect is shown by the message."""
    out = tmp_path / "never"
    address = f"tcp://127.0.0.1:{_closed_port()}"
    r = subprocess.run(
        [sys.executable, "-m", "sepmj", "mc", "--scheduler", address, "--out", str(out),
         "--connect-timeout", str(SHORT_CONNECT_S)],
        capture_output=True,
        text=True,
        timeout=600,
    )  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert "cannot reach the Dask scheduler" in r.stderr and address in r.stderr
    assert f"within {SHORT_CONNECT_S} s" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_cluster_option_errors_exit_2_and_write_nothing(tmp_path, capsys, monkeypatch):
    out = tmp_path / "x"
    closed = f"tcp://127.0.0.1:{_closed_port()}"
    cases = [
        (["--workers", "0"], "--workers must be >= 1"),
        (["--scheduler", "nonsense"], "not a scheduler address"),
        (["--scheduler", closed, "--connect-timeout", "0"], "--connect-timeout must be > 0"),
        (["--scheduler", closed, "--set", "booster.mass_kg=-3"], "booster.mass_kg"),
        (["--scheduler", closed, "--runs", "0"], "--runs and --chunk-size must be >= 1"),
    ]
    tried = []  # bad input is found before any attempt to connect
    monkeypatch.setattr(cluster, "_connect", lambda *a: tried.append(a) or 1 / 0)
    for extra, msg in cases:
        assert main(["mc", *extra, "--out", str(out), "--quiet"]) == 2, extra
        assert not tried, extra
        assert msg in capsys.readouterr().err, extra
        assert not out.exists()
    monkeypatch.undo()
    with pytest.raises(SystemExit) as e:  # argparse: the two options exclude each other
        main(["mc", "--scheduler", closed, "--workers", "2", "--out", str(out)])
    assert e.value.code == 2 and "not allowed with" in capsys.readouterr().err
    assert main(["mc", "--scheduler", closed, "--connect-timeout", "1", "--out", str(out)]) == 2
    assert "within 1 s" in capsys.readouterr().err and not out.exists()


def test_scheduler_without_workers_or_with_another_sepmj_is_refused(
    tmp_path, capsys, local_cluster, monkeypatch
):
    from distributed import LocalCluster

    out = tmp_path / "x"
    with LocalCluster(
        n_workers=0,
        host="127.0.0.1",
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
    ) as lc:
        rc = main(["mc", "--scheduler", lc.scheduler_address, "--connect-timeout", "1"])
    assert rc == 2 and "has no workers" in capsys.readouterr().err
    import sepmj

    mine = sepmj.__version__  # what the workers run (this package)
    monkeypatch.setattr(sepmj, "__version__", "0.0.0-other")
    address = local_cluster.scheduler.address
    assert main(["mc", "--scheduler", address, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"runs sepmj {mine}" in err and "needs sepmj 0.0.0-other" in err
    assert not out.exists()


@pytest.mark.slow
def test_ctrl_c_on_the_cluster_exits_130_and_keeps_whole_chunks(tmp_path):
    sets = [a for s in SHORT for a in ("--set", s)]
    out = tmp_path / "int"
    cmd = [sys.executable, "-m", "sepmj", "mc", "--no-progress", "--quiet", "--workers", "2"]
    proc = subprocess.Popen(
        [*cmd, "--runs", "400", "--chunk-size", "4", *sets, "--out", str(out)],
        stderr=subprocess.PIPE,
        text=True,
        # Ctrl-C as a terminal delivers it: with SIGINT's default action, whatever
        # this test runner inherited (a shell's background job starts with SIGINT
        # ignored, and an ignored signal stays ignored across exec), to every
        # process of the group: sepmj and its Dask workers
        preexec_fn=_default_sigint_own_group,
    )
    # a fresh venv compiles numba's caches in each worker before the first
    # chunk: on a loaded 2-core machine that can take minutes, so wait up to 5
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not list((out / "chunks").glob("[0-9]*.npz")):
        time.sleep(0.02)
    assert list((out / "chunks").glob("[0-9]*.npz")), "no chunk within 5 minutes"
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert f"sepmj mc --resume {out}" in err and "Traceback" not in err
    assert not (out / "samples.npz").exists()
    chunks = list((out / "chunks").glob("[0-9]*.npz"))
    assert 1 <= len(chunks) < 100
    for p in chunks:  # every kept chunk is complete
        with np.load(p) as z:
            assert len(z["index"]) == 4
    assert not list((out / "chunks").glob(".*"))


@pytest.mark.slow
def test_worker_killed_mid_chunk_gives_the_identical_table(tmp_path, local_cluster, reference):
    client = local_cluster
    pids = client.run(os.getpid)  # worker address -> worker process id
    killed: dict = {}
    saved: list = []

    def on_chunk(out, a, b):
        saved.append((a, b))
        if killed:
            return
        busy = {w: keys for w, keys in client.processing().items() if keys}
        w = next(iter(busy))  # a worker that holds a chunk right now
        killed.update(address=w, pid=pids[w], keys=busy[w])
        os.kill(pids[w], signal.SIGKILL)

    out = tmp_path / "killed"
    _prepare(out)
    with DaskExecutor(client) as ex:
        assert runner.run_campaigns([out], ex, progress=False, on_chunk=on_chunk) == [True]
    assert killed and killed["keys"], "the kill must land while the worker holds a chunk"
    # every chunk saved exactly once: none lost with the worker, none counted twice
    assert sorted(saved) == store.chunk_ranges(RUNS, CHUNK)
    assert_tables_identical(_table(out), reference[1])
    for key in killed["keys"]:  # the scheduler took the chunk back from the dead worker
        story = client.run_on_scheduler(
            lambda dask_scheduler, key=key: [(t[1], t[2], t[4]) for t in dask_scheduler.story(key)]
        )
        lost = [i for i, (a, b, why) in enumerate(story) if (a, b) == ("processing", "released")]
        assert lost and story[lost[0]][2].startswith("handle-worker-cleanup"), story
        assert ("processing", "memory") in [(a, b) for a, b, _ in story[lost[0] :]], story
    client.wait_for_workers(2, timeout=60)  # the nanny restarted the killed worker
    assert killed["pid"] not in client.run(os.getpid).values()


def test_sequential_stop_on_the_cluster_is_the_in_process_one(tmp_path, local_cluster):
    """`--until` stops at the same run count, with the same table, on Dask."""
    import json

    from tests.test_stopping import CAP, MIN_RUNS, SEED, UNTIL

    outs = {}
    for name, client, chunk in (("local", None, 8), ("dask", local_cluster, 12)):
        out = tmp_path / name
        store.prepare(out, None, list(SHORT), "mc", CAP, SEED, chunk, until=UNTIL,
                      min_runs=MIN_RUNS)  # fmt: skip
        assert runner.run_mc(out, threads=1, progress=False, client=client)
        outs[name] = out
    a, b = (json.loads((outs[k] / store.STOP).read_text()) for k in ("local", "dask"))
    assert a["runs_used"] == b["runs_used"] < CAP and a["targets"] == b["targets"]
    assert_tables_identical(_table(outs["local"]), _table(outs["dask"]))
