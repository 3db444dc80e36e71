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

The stream goes through an explicit `rr.RecordingStream` (its sinks come from
`live_sinks`), never Rerun's global recording, so `rr.script_setup` is not used.
"""

from __future__ import annotations

import argparse
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import rerun as rr

from sepmj.core.errors import SepmjError

SPAWN_PORT = 9876  # Rerun's default viewer port


def add_live_args(parser: argparse.ArgumentParser) -> None:
    """Add Rerun's live-viewer options to parser, in a group of their own."""
    g = parser.add_argument_group(
        "live Rerun viewer",
        "Rerun's usual script options. The .rrd file is written in any case (the "
        "default, for headless machines); these also send the recording elsewhere.",
    )
    rr.script_add_args(g)
    g.add_argument(
        "--spawn", action="store_true", help="start a Rerun Viewer and stream the recording to it"
    )


def wanted(args: argparse.Namespace) -> bool:
    """Whether any live option beyond writing the file was given."""
    return bool(
        getattr(args, "spawn", False)
        or getattr(args, "connect", False)
        or getattr(args, "serve", False)
        or getattr(args, "save", None)
        or getattr(args, "stdout", False)
    )


def _rerun_exe() -> str:
    return shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")


def _spawn_viewer(port: int, timeout_s: float = 30.0) -> None:
    """Start a detached Rerun Viewer listening on port, unless one already does.

    (`rr.spawn` would need Rerun's global recording, which sepmj never enables.)
    """

    def listening() -> bool:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return True
        except OSError:
            return False

    if listening():
        return
    subprocess.Popen(
        [_rerun_exe(), "--port", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # the viewer outlives the command
    )
    deadline = time.monotonic() + timeout_s
    while not listening():
        if time.monotonic() > deadline:
            raise SepmjError(f"the spawned Rerun Viewer did not open port {port}")
        time.sleep(0.2)


def live_sinks(args: argparse.Namespace) -> list[rr.GrpcSink]:
    """The Rerun sinks that --spawn and --connect ask for (spawning the viewer).

    Call it before the computation, so that a spawned viewer is up when data comes.
    (--serve is not a sink: a server sink would stop with the recording stream,
    see `finish`.)
    """
    sinks: list[rr.GrpcSink] = []
    if getattr(args, "spawn", False):
        _spawn_viewer(SPAWN_PORT)
        sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{SPAWN_PORT}/proxy"))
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
        print(f"sepmj: serving {path} to a web viewer; Ctrl-C to stop", file=sys.stderr)
        proc = subprocess.Popen([_rerun_exe(), "--web-viewer", str(path)])
        try:
            proc.wait()
        except KeyboardInterrupt:
            proc.terminate()
            proc.wait(10)
