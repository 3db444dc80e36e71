"""Driving the real Rerun Viewer in tests: Xvfb, `rerun --renderer vulkan`, `rerun viewer-mcp`.

`Viewer` opens an .rrd in the native viewer under an X display and talks to it
through `rerun viewer-mcp` (JSON-RPC 2.0, the MCP protocol, over the server's
stdin/stdout): `rerun_get_state` for the views, `rerun_set_time_cursor`,
`rerun_save_screenshot` with a `view_id`. The pixel checks below read those
screenshots as a user would: is there a solid shape of a stage's colour, are
there curves in a plot.

The recipe (issue #20): Xvfb needs the Composite extension, or the viewer's
transparent window screenshots all black; `--renderer gl` fails on llvmpipe
("does not support drawing to texture format R32Float"), Vulkan (lavapipe) works.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from PIL import Image
from scipy import ndimage

from tests.rrd_helpers import rerun_cli

WINDOW = (1600, 1000)  # logical points, the default window
LOAD_TIMEOUT_S = 180.0  # software Vulkan on two shared cores is slow to start
CALL_TIMEOUT_S = 120.0
SETTLE_S = 1.5  # after moving the time cursor, let a few frames render

# A stage's colour band in HSV (hue in degrees), wide enough for the shading of
# its lit and unlit sides: booster_visual rgba (0.85, 0.45, 0.2), payload_visual
# (0.25, 0.45, 0.85) in mjcf/vehicle.xml.
STAGE_HUES = {"booster": (10.0, 35.0), "payload": (200.0, 235.0)}
STAGE_MIN_SAT, STAGE_MIN_VAL = 0.4, 0.2
# Solid, not a line: what is left after eroding SOLID_ERODE_PX pixels from each
# side (the relative paths and trajectories are 1.5 points, 3 px, wide) must hold
# a connected blob of at least SOLID_MIN_PX pixels.
SOLID_ERODE_PX = 3
SOLID_MIN_PX = 150
# A plot has curves: at least CURVE_MIN_PX saturated pixels (grid, axes, text
# and the time cursor are grey or white; the legend's dots are a few dozen).
CURVE_MIN_SAT, CURVE_MIN_VAL = 0.35, 0.3
CURVE_MIN_PX = 400
# The viewer's start-up notices (software rasterizer, graphics backend, wgpu
# adapter) are toasts stacked in the window's top-right corner for some seconds
# after it opens; a 3D view under them is hidden at the first screenshots (seen
# in CI, 2026-12-23: the campaign's booster view at +0.1 s, 29 px). A view whose
# check fails is shot again every SHOT_RETRY_S until SHOT_PATIENCE_S has passed.
SHOT_RETRY_S = 2.0
SHOT_PATIENCE_S = 60.0


def missing_requirements() -> str | None:
    """Why the viewer cannot run here (no Xvfb, no Vulkan driver, no rerun CLI), or None."""
    if shutil.which("Xvfb") is None:
        return "Xvfb is not installed (apt-get install xvfb)"
    icd_dirs = [Path("/usr/share/vulkan/icd.d"), Path("/etc/vulkan/icd.d")]
    if not any(d.is_dir() and any(d.glob("*.json")) for d in icd_dirs):
        return "no Vulkan driver (apt-get install mesa-vulkan-drivers)"
    if shutil.which(rerun_cli()) is None and not Path(rerun_cli()).exists():
        return "the rerun CLI is missing (pip install rerun-sdk)"
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Xvfb:
    """A private X display (context manager): `display` is its DISPLAY value."""

    def __init__(self, log: Path):
        n = next(n for n in range(98, 160) if not Path(f"/tmp/.X{n}-lock").exists())
        self.display = f":{n}"
        w, h = WINDOW
        self._log = log.open("w")
        self._proc = subprocess.Popen(
            ["Xvfb", self.display, "-screen", "0", f"{w}x{h}x24", "-extension", "Composite"],
            stdout=self._log,
            stderr=subprocess.STDOUT,
        )
        sock = Path(f"/tmp/.X11-unix/X{n}")
        deadline = time.monotonic() + 20
        while not sock.exists():
            if self._proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"Xvfb {self.display} did not start: see {log}")
            time.sleep(0.1)

    def __enter__(self) -> Xvfb:
        return self

    def __exit__(self, *exc) -> None:
        self._proc.terminate()
        try:
            self._proc.wait(10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
        self._log.close()


class Viewer:
    """One .rrd open in the native viewer, driven over `rerun viewer-mcp` (context manager)."""

    def __init__(self, rrd: Path, display: str, logdir: Path):
        self.port = _free_port()
        env = dict(os.environ, DISPLAY=display)
        w, h = WINDOW
        self._vlog = (logdir / f"viewer-{rrd.stem}.log").open("w")
        self._viewer = subprocess.Popen(
            [rerun_cli(), "--renderer", "vulkan", "--window-size", f"{w}x{h}",
             "--port", str(self.port), str(rrd)],
            env=env, stdout=self._vlog, stderr=subprocess.STDOUT,
        )  # fmt: skip
        self._mlog = (logdir / f"mcp-{rrd.stem}.log").open("w")
        self._mcp = None
        self._id = 0
        deadline = time.monotonic() + LOAD_TIMEOUT_S
        while True:  # the viewer's gRPC port opens once it has started
            if self._viewer.poll() is not None:
                raise RuntimeError(f"the viewer exited: see {self._vlog.name}")
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=1).close()
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise RuntimeError("the viewer did not open its port") from None
                time.sleep(0.5)
        self._mcp = subprocess.Popen(
            [rerun_cli(), "viewer-mcp", "--endpoint", f"http://127.0.0.1:{self.port}"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._mlog, text=True,
        )  # fmt: skip
        client = {"name": "sepmj-tests", "version": "0"}
        self._rpc(
            "initialize",
            {"protocolVersion": "2025-03-26", "capabilities": {}, "clientInfo": client},
        )
        self._send({"jsonrpc": "2.0", "method": "notifications/initialized"})

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc) -> None:
        for p in (self._mcp, self._viewer):
            if p is None:
                continue
            p.terminate()
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        self._vlog.close()
        self._mlog.close()

    # ------------------------------------------------------------ JSON-RPC
    def _send(self, msg: dict) -> None:
        self._mcp.stdin.write(json.dumps(msg) + "\n")
        self._mcp.stdin.flush()

    def _rpc(self, method: str, params: dict) -> dict:
        self._id += 1
        self._send({"jsonrpc": "2.0", "id": self._id, "method": method, "params": params})
        while True:  # skip notifications; one request in flight at a time
            line = self._mcp.stdout.readline()
            if not line:
                raise RuntimeError(f"viewer-mcp closed: see {self._mlog.name}")
            msg = json.loads(line)
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg["result"]

    def call(self, tool: str, **arguments) -> dict:
        """Call an MCP tool; its first text content parsed as JSON where it is JSON."""
        res = self._rpc("tools/call", {"name": tool, "arguments": arguments})
        texts = [c["text"] for c in res.get("content", []) if c.get("type") == "text"]
        if res.get("isError"):
            raise RuntimeError(f"{tool}: {' '.join(texts)}")
        try:
            return json.loads(texts[0]) if texts else {}
        except json.JSONDecodeError:
            return {"text": texts[0]}

    # ------------------------------------------------------------ actions
    def wait_loaded(self, min_views: int) -> dict:
        """The viewer state once the recording and at least min_views views are there."""
        deadline = time.monotonic() + LOAD_TIMEOUT_S
        while True:
            st = self.call("rerun_get_state")
            recs = st.get("recordings", [])
            if recs and len(st.get("views", [])) >= min_views:
                return st
            if time.monotonic() > deadline:
                raise RuntimeError(f"not loaded after {LOAD_TIMEOUT_S} s: {st}")
            time.sleep(1.0)

    def views(self) -> dict[str, dict]:
        """The current blueprint's views by name: {"view_id", "class", ...}."""
        return {v["name"]: v for v in self.call("rerun_get_state")["views"]}

    def set_time(self, t_s: float, timeline: str = "sim_time") -> None:
        """Pause with the time cursor at t_s s."""
        self.call(
            "rerun_set_time_cursor",
            timeline={"name": timeline},
            time={"time": int(round(t_s * 1e9))},
            play_state="PLAY_STATE_PAUSED",
        )
        time.sleep(SETTLE_S)

    def screenshot(self, path: Path, view_id: str | None = None, max_size: int = 0) -> np.ndarray:
        """Save a screenshot (of one view, or the window) to path; its RGB pixels (H, W, 3)."""
        path.unlink(missing_ok=True)  # a retake: wait for the new file, not the old one
        args = {"file_path": str(path.resolve()), "max_size": max_size}
        if view_id is not None:
            args["view_id"] = view_id
        self.call("rerun_save_screenshot", **args)
        deadline = time.monotonic() + CALL_TIMEOUT_S
        while not path.exists():
            if time.monotonic() > deadline:
                raise RuntimeError(f"no screenshot at {path}")
            time.sleep(0.2)
        time.sleep(0.2)
        return np.asarray(Image.open(path).convert("RGB"))

    def screenshot_until(
        self, path: Path, view_id: str, passes: Callable[[np.ndarray], bool]
    ) -> np.ndarray:
        """A screenshot of a view, retaken while passes(pixels) is false for up to
        SHOT_PATIENCE_S (the start-up toasts may cover it); the last one taken."""
        deadline = time.monotonic() + SHOT_PATIENCE_S
        while True:
            img = self.screenshot(path, view_id)
            if passes(img) or time.monotonic() > deadline:
                return img
            time.sleep(SHOT_RETRY_S)


# ---------------------------------------------------------------- pixels
def _hsv(img: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue (deg), saturation, value of (H, W, 3) uint8 RGB."""
    rgb = img.astype(float) / 255.0
    mx, mn = rgb.max(axis=2), rgb.min(axis=2)
    d = np.where(mx > mn, mx - mn, 1.0)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    h = np.select(
        [mx == r, mx == g],
        [((g - b) / d) % 6.0, (b - r) / d + 2.0],
        (r - g) / d + 4.0,
    )
    h = np.where(mx > mn, 60.0 * h, 0.0)
    s = np.where(mx > 0, (mx - mn) / np.where(mx > 0, mx, 1.0), 0.0)
    return h, s, mx


def solid_px(img: np.ndarray, stage: str) -> int:
    """Pixels of the largest solid blob of the stage's colour (0: none)."""
    h, s, v = _hsv(img)
    lo, hi = STAGE_HUES[stage]
    mask = (h >= lo) & (h <= hi) & (s >= STAGE_MIN_SAT) & (v >= STAGE_MIN_VAL)
    core = ndimage.binary_erosion(mask, iterations=SOLID_ERODE_PX)
    labels, n = ndimage.label(core)
    return int(np.bincount(labels.ravel())[1:].max()) if n else 0


def curve_px(img: np.ndarray) -> int:
    """Saturated (coloured) pixels in a plot: its curves and bars."""
    _, s, v = _hsv(img)
    return int(((s >= CURVE_MIN_SAT) & (v >= CURVE_MIN_VAL)).sum())
