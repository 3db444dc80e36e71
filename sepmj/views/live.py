"""Rerun's usual live options on sepmj's commands, beside the .rrd file they always write.

`add_live_args` adds Rerun's script options (`rr.script_add_args`: `--connect`,
`--url`, `--serve`, `--save`, `--stdout`, `--headless`) and `--spawn` to a
command's parser. The recording is written to its file in every case, the
default for headless machines; the options add where else it goes:

- `--spawn`: start a Rerun Viewer and stream to it;
- `--connect [--url URL]`: stream to a running viewer;
- `--serve`: once the file is written, serve it to a web viewer
  (`rerun --web-viewer FILE`) until Ctrl-C;
- `--save PATH`: also copy the file to PATH;
- `--stdout`: also write the .rrd stream to standard output (`| rerun -`);
  the command's own text then goes to standard error;
- `--headless`: nothing more than the file (the default; kept for Rerun's CLI).

Every server started here (the web viewer and gRPC server of `--serve`, the
viewer of `--spawn`) listens on 127.0.0.1 only: the Rerun CLI's own default
is 0.0.0.0, every interface. `--serve-bind ADDR` binds ADDR instead, with a
warning naming it: the recording is then open to whoever reaches ADDR.

The stream goes through an explicit `rr.RecordingStream` (its sinks come from
`live_sinks`), never Rerun's global recording, so `rr.script_setup` is not used.
"""

from __future__ import annotations

import argparse
import ipaddress
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import rerun as rr

from sepmj.core.errors import SepmjError
from sepmj.views.liveargs import LOOPBACK
from sepmj.views.liveargs import add_live_args as add_live_args  # parsers: no rerun

SPAWN_PORT = 9876  # Rerun's default viewer port
SERVE_PORT = 9090  # Rerun's default web viewer port (--serve)


def wanted(args: argparse.Namespace) -> bool:
    """Whether any live option beyond writing the file was given."""
    return bool(
        getattr(args, "spawn", False)
        or getattr(args, "connect", False)
        or getattr(args, "serve", False)
        or getattr(args, "save", None)
        or getattr(args, "stdout", False)
        or getattr(args, "serve_bind", None)  # refused by live_sinks without a server
    )


def _rerun_exe() -> str:
    return shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")


def serve_bind(args: argparse.Namespace, warn: bool = True) -> str:
    """The address the servers listen on: LOOPBACK, or --serve-bind's (checked).

    With --serve-bind and warn, prints a warning naming the address to stderr.
    Raises SepmjError (exit 2) for an address that is not an IP address, or for
    --serve-bind without --serve or --spawn (it would bind nothing).
    """
    addr = getattr(args, "serve_bind", None)
    if addr is None:
        return LOOPBACK
    if not (getattr(args, "serve", False) or getattr(args, "spawn", False)):
        raise SepmjError("--serve-bind: no server to bind; it goes with --serve or --spawn")
    try:
        ip = ipaddress.ip_address(addr)
    except ValueError:
        raise SepmjError(
            f"--serve-bind {addr!r}: not an IP address (for example 127.0.0.1, 0.0.0.0 or ::)"
        ) from None
    if ip.is_loopback:
        reach = "this machine only (a loopback address)"
    elif ip.is_unspecified:
        reach = "every network interface of this machine: anyone who can reach it"
    else:
        reach = "anyone who can reach that address"
    if not warn:
        return addr
    print(
        f"sepmj: warning: --serve-bind {addr}: the recording's server listens on {addr}, "
        f"open to {reach}",
        file=sys.stderr,
    )
    return addr


def _client_host(bind: str) -> str:
    """The host a local client connects to for a server bound to bind."""
    ip = ipaddress.ip_address(bind)
    if ip.is_unspecified:
        return "::1" if ip.version == 6 else LOOPBACK
    return bind


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host else host


def spawn_argv(port: int, bind: str) -> list[str]:
    """The Rerun Viewer that --spawn starts: its gRPC server on bind:port."""
    return [_rerun_exe(), "--port", str(port), "--bind", bind]


def serve_argv(path: Path, bind: str) -> list[str]:
    """The web viewer that --serve starts for the file at path: its HTTP server
    (port SERVE_PORT) and its gRPC server (port SPAWN_PORT), both on bind."""
    return [_rerun_exe(), "--web-viewer", "--bind", bind, str(path)]


def _spawn_viewer(port: int, bind: str = LOOPBACK, timeout_s: float = 30.0):
    """Start a detached Rerun Viewer listening on bind:port, unless one already does.

    Returns the viewer's Popen, or None where one already listened.
    (`rr.spawn` would need Rerun's global recording, which sepmj never enables.)
    """
    host = _client_host(bind)

    def listening() -> bool:
        try:
            socket.create_connection((host, port), timeout=0.5).close()
            return True
        except OSError:
            return False

    if listening():
        return None
    proc = subprocess.Popen(
        spawn_argv(port, bind),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # the viewer outlives the command
    )
    deadline = time.monotonic() + timeout_s
    while not listening():
        if proc.poll() is not None:
            raise SepmjError(
                f"the spawned Rerun Viewer exited ({proc.returncode}) before opening port {port}"
            )
        if time.monotonic() > deadline:
            raise SepmjError(f"the spawned Rerun Viewer did not open port {port}")
        time.sleep(0.2)
    return proc


def live_sinks(args: argparse.Namespace) -> list[rr.GrpcSink]:
    """The Rerun sinks that --spawn and --connect ask for (spawning the viewer).

    Call it before the computation, so that a spawned viewer is up when data comes,
    and a bad --serve-bind stops the command before anything is computed.
    (--serve is not a sink: a server sink would stop with the recording stream,
    see `finish`.)
    """
    sinks: list[rr.GrpcSink] = []
    bind = serve_bind(args)  # before any work: a bad address stops the command here
    if getattr(args, "spawn", False):
        _spawn_viewer(SPAWN_PORT, bind)
        host = _url_host(_client_host(bind))
        sinks.append(rr.GrpcSink(f"rerun+http://{host}:{SPAWN_PORT}/proxy"))
    if getattr(args, "connect", False):
        url = getattr(args, "url", None)
        sink = rr.GrpcSink(url) if url else rr.GrpcSink()
        if not any(str(s) == str(sink) for s in sinks):
            sinks.append(sink)
    return sinks


def finish(args: argparse.Namespace, path: Path, sinks: list) -> None:
    """After the file at path is complete: --save and --stdout copies; --serve waits.

    Args:
        args: the parsed options.
        path: the .rrd file written.
        sinks: what `live_sinks` returned for args (streamed already; unused here).
    """
    save = getattr(args, "save", None)
    if save:
        Path(save).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, save)
    if getattr(args, "stdout", False):
        # the process's own stdout: the command's text may be redirected to stderr
        out = sys.__stdout__
        out.flush()
        with path.open("rb") as f:
            shutil.copyfileobj(f, out.buffer)
        out.buffer.flush()
    if getattr(args, "serve", False):
        bind = getattr(args, "serve_bind", None) or LOOPBACK  # checked by live_sinks
        host = _url_host(_client_host(bind))
        print(
            f"sepmj: serving {path} to a web viewer at http://{host}:{SERVE_PORT} "
            f"(listening on {bind}); Ctrl-C to stop",
            file=sys.stderr,
        )
        proc = subprocess.Popen(serve_argv(path, bind))
        try:
            proc.wait()
        except KeyboardInterrupt:
            proc.terminate()
            proc.wait(10)
