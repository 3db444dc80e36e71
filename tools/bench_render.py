"""Wall time of the default video: `sepmj render` of the paper case, 3 s at 1280x720, 30 fps.

1. End to end, as a user runs it: a fresh `python -m sepmj render` process per
   repeat (GL probe, simulation, every frame, H.264 encoding), timed from
   launch to exit, with the CPU load average at the start (other users of a
   shared machine slow llvmpipe down).
2. Where the time goes, in one process: simulation, frames (the four views
   and the overlay) and encoding, per frame.

Not a test: timings depend on the machine and its load. The README's
"Performance" table quotes this tool's output.

Usage: python tools/bench_render.py [--repeats 3] [--cores 2] [--set K=V ...]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

BREAKDOWN = """
import json, sys, time
t0 = time.perf_counter()
from sepmj.views.video.gl import select_gl_backend
gl = select_gl_backend()
t1 = time.perf_counter()
import numpy as np
from sepmj.core import scenario
from sepmj.sim import engine
from sepmj.views.video.compose import SeparationRenderer
from sepmj.views.video.encode import write_video
from sepmj.views.video.timeline import RenderSpec, frame_times
sc = scenario.load(None, sys.argv[2:])
eng = engine.Engine(sc, 1, nthread=1)
tr = eng.run(trace=True).trace.arrays()
t2 = time.perf_counter()
spec = RenderSpec()
r = SeparationRenderer(eng.vehicle, tr, spec, safe_distance_m=sc.analysis.safe_distance_m)
times = frame_times(tr["t_s"], spec)
frames = [r.frame(float(t)) for t in times]
t3 = time.perf_counter()
write_video(sys.argv[1], iter(frames), spec.fps, (spec.width, spec.height))
t4 = time.perf_counter()
print(json.dumps({"gl": gl, "gl_probe_s": t1 - t0, "simulate_s": t2 - t1, "frames": len(times),
                  "frames_s": t3 - t2, "encode_s": t4 - t3}))
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cores", type=int, default=2, help="pin to this many cores (taskset)")
    ap.add_argument("--set", action="append", default=[], metavar="K=V")
    a = ap.parse_args()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("MUJOCO_GL", None)
    cores = sorted(os.sched_getaffinity(0))[: a.cores]
    pin = ["taskset", "-c", ",".join(map(str, cores))]
    sets = [x for kv in a.set for x in ("--set", kv)]
    walls, loads = [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sep.mp4"
        for _ in range(a.repeats):
            loads.append(os.getloadavg()[0])
            t = time.perf_counter()
            cmd = [*pin, sys.executable, "-m", "sepmj", "render", *sets, "--quiet"]
            subprocess.run([*cmd, "--out", str(out)], check=True, env=env, cwd=tmp)
            walls.append(time.perf_counter() - t)
        import imageio_ffmpeg

        nframes, secs = imageio_ffmpeg.count_frames_and_secs(str(out))
        size_mb = out.stat().st_size / 1e6
        b = subprocess.run(
            [*pin, sys.executable, "-c", BREAKDOWN, str(Path(tmp) / "b.mp4"), *a.set],
            check=True,
            env=env,
            capture_output=True,
            text=True,
        )
        parts = json.loads(b.stdout.strip().splitlines()[-1])
    walls.sort()
    print(
        f"machine: {platform.node()} {platform.processor() or platform.machine()}, "
        f"{len(cores)} cores {cores}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
    )
    print(f"command: {' '.join(pin)} python -m sepmj render --quiet --out sep.mp4")
    print(f"video: {nframes} frames, {secs:.2f} s, 1280x720, {size_mb:.2f} MB")
    print(
        f"wall time end to end: min {walls[0]:.1f} s, median {walls[len(walls) // 2]:.1f} s "
        f"over {len(walls)} runs; 1-min load average at their starts: "
        + ", ".join(f"{x:.2f}" for x in loads)
    )
    f = parts["frames"]
    print(
        f"breakdown ({parts['gl']}): GL probe {parts['gl_probe_s']:.1f} s, simulation "
        f"{parts['simulate_s']:.1f} s, frames {parts['frames_s']:.1f} s "
        f"({1e3 * parts['frames_s'] / f:.0f} ms each), encoding {parts['encode_s']:.1f} s "
        f"({1e3 * parts['encode_s'] / f:.0f} ms each)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
