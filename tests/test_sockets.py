"""Every server that sepmj starts listens on the loopback only, unless asked (issue
#38, docs/explanation/security.md): `sepmj simulate --serve` (Rerun's web viewer
and its gRPC server), `--spawn`'s Rerun Viewer (the Rerun CLI's own default for
both is 0.0.0.0) and the Dask LocalCluster of `--workers`.

Each server is started for real; the test reads the listening sockets of its
process tree (psutil) and stops it. The address asked for with `--serve-bind` is
127.0.0.2, a loopback address that is not the default: no test ever listens on
a non-loopback interface.
"""

from __future__ import annotations

import ipaddress
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from sepmj.cli.main import build_parser, main
from sepmj.core.errors import SepmjError
from sepmj.views import live

ROOT = Path(__file__).resolve().parents[1]
SHORT = [
    "--set",
    "analysis.end_after_release_s=0.6",
    "--set",
    "analysis.times_after_release_s=[0.6]",
]
ASKED = "127.0.0.2"  # loopback, but not the default: shows the option is obeyed
# The run itself (a short paper-case flight) and the server's start: generous on
# two shared cores, where the first run may compile the numba kernels.
SERVE_WAIT_S = 300.0
VIEWER_WAIT_S = 120.0  # the native viewer on software Vulkan under Xvfb


def listening(pid: int) -> set[tuple[str, int]]:
    """(address, port) of each TCP socket that process pid or a descendant listens on."""
    try:
        root = psutil.Process(pid)
        procs = [root, *root.children(recursive=True)]
    except psutil.NoSuchProcess:
        return set()
    out: set[tuple[str, int]] = set()
    for p in procs:
        try:
            conns = p.net_connections(kind="tcp")
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
        out |= {(c.laddr.ip, c.laddr.port) for c in conns if c.status == psutil.CONN_LISTEN}
    return out


def _free(port: int) -> bool:
    """Whether nothing listens on port, on any address."""
    return not any(
        c.laddr.port == port and c.status == psutil.CONN_LISTEN
        for c in psutil.net_connections(kind="tcp")
    )


def _stop(proc: subprocess.Popen) -> None:
    """Stop proc's process group (the command and the rerun it started)."""
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(15)
    except ProcessLookupError:
        return
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(15)


def _wait_listening(proc, ports: set[int], timeout_s: float, log: Path) -> set[tuple[str, int]]:
    """The listening sockets of proc's tree once all of ports are among them."""
    deadline = time.monotonic() + timeout_s
    while True:
        socks = listening(proc.pid)
        if ports <= {port for _, port in socks}:
            return socks
        if proc.poll() is not None:
            raise AssertionError(f"exited {proc.returncode} before listening:\n{log.read_text()}")
        if time.monotonic() > deadline:
            raise AssertionError(f"no listener on {ports} in {timeout_s} s: {socks}")
        time.sleep(0.5)


def _serve(tmp_path: Path, *extra: str) -> tuple[set[tuple[str, int]], str]:
    """Run `sepmj simulate --serve` until its servers listen: their sockets, stderr."""
    for port in (live.SPAWN_PORT, live.SERVE_PORT):
        if not _free(port):
            why = f"port {port} is taken here: the test needs Rerun's default ports"
            if os.environ.get("CI") == "true":
                pytest.fail(why)
            pytest.skip(why)
    log = tmp_path / "stderr.txt"
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    )
    argv = [sys.executable, "-m", "sepmj", "simulate", *SHORT, "--out", str(tmp_path / "out")]
    with log.open("w") as err:
        proc = subprocess.Popen(
            [*argv, "--quiet", "--serve", *extra],
            stdout=subprocess.DEVNULL,
            stderr=err,
            env={**env, "BROWSER": "true"},  # no browser window, whatever the desktop
            start_new_session=True,  # its own group: _stop ends rerun too
        )
        try:
            socks = _wait_listening(proc, {live.SPAWN_PORT, live.SERVE_PORT}, SERVE_WAIT_S, log)
        finally:
            _stop(proc)
    return socks, log.read_text()


def test_serve_listens_on_the_loopback_only(tmp_path):
    socks, err = _serve(tmp_path)
    assert {ip for ip, _ in socks} == {live.LOOPBACK}, socks
    assert all(ipaddress.ip_address(ip).is_loopback for ip, _ in socks)
    assert "warning" not in err, err


def test_serve_bind_listens_where_asked_and_warns(tmp_path):
    socks, err = _serve(tmp_path, "--serve-bind", ASKED)
    assert {ip for ip, _ in socks} == {ASKED}, socks
    assert f"sepmj: warning: --serve-bind {ASKED}" in err, err
    assert f"listening on {ASKED}" in err


@pytest.fixture
def display():
    """An Xvfb display for the native viewer, or a skip (a failure in CI)."""
    from tests.viewer_helpers import Xvfb, missing_requirements

    why = missing_requirements()
    if why is not None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"the spawned viewer must run in CI: {why}")
        pytest.skip(f"the spawned viewer needs Xvfb and Vulkan: {why}")
    with Xvfb(Path(os.environ.get("TMPDIR", "/tmp")) / f"xvfb-bind-{os.getpid()}.log") as x:
        yield x.display


@pytest.mark.parametrize("bind", [None, ASKED], ids=["default", "asked"])
def test_spawned_viewer_listens_on_the_loopback_only(bind, display, monkeypatch, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setenv("DISPLAY", display)
    monkeypatch.setattr(live, "SPAWN_PORT", port)
    args = build_parser().parse_args(
        ["simulate", "--spawn", *(["--serve-bind", bind] if bind else [])]
    )
    procs: list[subprocess.Popen] = []
    spawn = live._spawn_viewer
    monkeypatch.setattr(live, "_spawn_viewer", lambda *a, **k: procs.append(spawn(*a, **k)))
    try:
        (sink,) = live.live_sinks(args)
        (proc,) = procs
        assert proc is not None  # this test's viewer, not one found on the port
        socks = _wait_listening(proc, {port}, VIEWER_WAIT_S, Path(os.devnull))
    finally:
        for p in procs:
            if p is not None:
                p.kill()
                p.wait(15)
    assert {ip for ip, _ in socks} == {bind or live.LOOPBACK}, socks
    assert (bind or live.LOOPBACK) in str(sink) and f"port: {port}," in str(sink)  # streams there
    assert ("warning" in capsys.readouterr().err) == (bind is not None)


def test_the_commands_rerun_starts_bind_the_address():
    assert live.serve_argv(Path("a.rrd"), "127.0.0.1")[1:] == [
        "--web-viewer", "--bind", "127.0.0.1", "a.rrd"
    ]  # fmt: skip
    assert live.spawn_argv(9876, "::1")[1:] == ["--port", "9876", "--bind", "::1"]


def _args(*argv: str):
    return build_parser().parse_args(["simulate", *argv])


def test_serve_bind_is_checked_and_warns(capsys):
    assert live.serve_bind(_args("--serve")) == live.LOOPBACK
    assert capsys.readouterr().err == ""
    assert live.serve_bind(_args("--serve", "--serve-bind", "0.0.0.0")) == "0.0.0.0"
    err = capsys.readouterr().err
    assert "warning: --serve-bind 0.0.0.0" in err and "every network interface" in err
    assert live.serve_bind(_args("--spawn", "--serve-bind", "::1")) == "::1"
    assert "this machine only" in capsys.readouterr().err
    with pytest.raises(SepmjError, match="not an IP address"):
        live.serve_bind(_args("--serve", "--serve-bind", "my-laptop"))
    with pytest.raises(SepmjError, match="goes with --serve or --spawn"):
        live.serve_bind(_args("--serve-bind", ASKED))
    assert live.wanted(_args("--serve-bind", ASKED))  # so the commands reach the check


@pytest.mark.parametrize("command", ["simulate", "mc"])
def test_a_bad_serve_bind_exits_2_before_any_run(command, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([command, "--serve-bind", ASKED, "--out", str(out)]) == 2
    assert "goes with --serve or --spawn" in capsys.readouterr().err
    assert main([command, "--serve", "--serve-bind", "nowhere", "--out", str(out)]) == 2
    assert "not an IP address" in capsys.readouterr().err
    assert not out.exists()


def test_local_cluster_listens_on_the_loopback_only():
    """`--workers N`: the scheduler, its HTTP endpoints, the nanny and the worker."""
    pytest.importorskip("distributed")
    from sepmj.exec.cluster import open_client

    before = listening(os.getpid())
    with open_client(workers=1, connect_timeout_s=120):
        socks = listening(os.getpid()) - before
    assert len({port for _, port in socks}) >= 3, socks
    assert all(ipaddress.ip_address(ip).is_loopback for ip, _ in socks), socks
