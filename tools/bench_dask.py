"""Monte Carlo on a Dask LocalCluster against the in-process engine, in one run.

Both run the same campaign (paper case or SCENARIO, same runs, seed and chunk
size) with the same number of single-threaded worker processes:

1. in-process: `runner.run_mc(threads=W)`, the spawn process pool;
2. cluster: `sepmj.exec.cluster.open_client(workers=W)` (a LocalCluster on
   127.0.0.1, as `sepmj mc --workers W`), then `runner.run_mc(client=...)`.
   Cluster start-up (scheduler, nannies, workers) is timed apart, and the
   overhead is given both with and without it. The in-process wall includes
   its own pool's start-up (spawning the worker processes), so the fair
   comparison is the one with cluster start-up included.

With --repeat R the two alternate R times and the medians are reported, so a
change in the machine's load hits both sides. Each pair also reports the CPU
seconds that other processes took meanwhile: on a shared machine, a pair with
a large figure is noise, not overhead.

Both walls run from the first chunk to the statistics and figures. The two
samples tables must be identical bit for bit, and the script checks that they
are.

Usage: python tools/bench_dask.py [SCENARIO] [--runs 20000] [--workers W]
       [--chunk-size C] [--repeat R] [--set K=V ...] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sepmj.core import scenario  # noqa: E402
from sepmj.exec import cluster  # noqa: E402
from sepmj.sim.mjlog import quiet_mujoco  # noqa: E402
from sepmj.uq import runner, store  # noqa: E402


def _machine_busy_s() -> float | None:
    """CPU seconds all processes have used since boot (Linux /proc/stat), or None."""
    try:
        f = [int(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    except (OSError, ValueError):
        return None
    idle = f[3] + (f[4] if len(f) > 4 else 0)
    return (sum(f[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def _own_cpu_s() -> float:
    """CPU seconds of this process and its finished children (the pools' workers)."""
    me, ch = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def _others_cpu_s(busy0: float | None, own0: float) -> float | None:
    """CPU seconds other processes took from the machine since (busy0, own0)."""
    busy = _machine_busy_s()
    return None if busy is None or busy0 is None else busy - busy0 - (_own_cpu_s() - own0)


def once(a, workers: int, seed: int, chunk: int) -> tuple:
    """One in-process campaign and one cluster campaign: walls (s), whether
    their samples tables are identical, and the CPU seconds other processes
    used meanwhile (a shared machine's noise)."""
    busy0, own0 = _machine_busy_s(), _own_cpu_s()
    with tempfile.TemporaryDirectory() as tmp:
        local, dist = Path(tmp) / "local", Path(tmp) / "dask"
        store.prepare(local, a.scenario, a.set, "mc", a.runs, seed, chunk)
        t0 = time.perf_counter()
        runner.run_mc(local, threads=workers, progress=False)
        t_local = time.perf_counter() - t0

        t0 = time.perf_counter()
        with cluster.open_client(workers=workers) as client:
            t_start = time.perf_counter() - t0
            store.prepare(dist, a.scenario, a.set, "mc", a.runs, seed, chunk)
            t1 = time.perf_counter()
            runner.run_mc(dist, client=client, progress=False)
            t_run = time.perf_counter() - t1
        t_close = time.perf_counter() - t0 - t_start - t_run
        ta, tb = store.load_samples(local), store.load_samples(dist)
        same = set(ta) == set(tb) and all(
            np.array_equal(ta[k], tb[k], equal_nan=ta[k].dtype.kind == "f") for k in ta
        )
    return t_local, t_start, t_run, t_close, same, _others_cpu_s(busy0, own0)


def main() -> None:
    ap = argparse.ArgumentParser(description="Dask LocalCluster vs in-process Monte Carlo")
    ap.add_argument("scenario", nargs="?", default=None)
    ap.add_argument("--runs", type=int, default=20000)
    ap.add_argument("--workers", type=int, default=0, help="worker processes (0: all CPUs)")
    ap.add_argument("--chunk-size", type=int, default=None, help="default: the scenario's")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--repeat", type=int, default=1, help="alternate both R times; medians")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    a = ap.parse_args()
    os.environ.setdefault("MUJOCO_GL", "disable")
    quiet_mujoco()
    sc = scenario.load(a.scenario, a.set)
    workers = a.workers or os.cpu_count() or 1
    chunk = a.chunk_size or sc.uncertainty.chunk_size
    seed = sc.uncertainty.seed
    dt = sc.integration.timestep_s
    nsteps = int(np.ceil((sc.clamp.release_time_s + sc.analysis.end_after_release_s) / dt - 1e-9))
    world_steps = a.runs * nsteps

    walls: dict[str, list[float]] = {"local": [], "start": [], "run": [], "close": []}
    same, others = True, []
    for _ in range(a.repeat):  # alternate, so that a load change hits both sides
        t_local, t_start, t_run, t_close, ok, other = once(a, workers, seed, chunk)
        for k, v in zip(walls, (t_local, t_start, t_run, t_close), strict=True):
            walls[k].append(v)
        same &= ok
        others.append(None if other is None else round(other, 1))
    med = {k: float(np.median(v)) for k, v in walls.items()}
    t_local, t_start, t_run = med["local"], med["start"], med["run"]
    t_with = t_start + t_run
    res = {
        "date": time.strftime("%Y-%m-%d"),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
        "runs": a.runs,
        "chunk_size": chunk,
        "chunks": len(store.chunk_ranges(a.runs, chunk)),
        "workers": workers,
        "steps_per_run": nsteps,
        "repeats": a.repeat,
        "in_process_wall_s": round(t_local, 2),
        "in_process_world_steps_per_s": round(world_steps / t_local),
        "cluster_startup_s": round(t_start, 2),
        "cluster_wall_s": round(t_run, 2),
        "cluster_world_steps_per_s": round(world_steps / t_run),
        "cluster_world_steps_per_s_with_startup": round(world_steps / t_with),
        "cluster_shutdown_s": round(med["close"], 2),
        "overhead_pct": round(100 * (t_run / t_local - 1), 1),
        "overhead_pct_with_startup": round(100 * (t_with / t_local - 1), 1),
        "each_in_process_wall_s": [round(v, 2) for v in walls["local"]],
        "each_cluster_wall_with_startup_s": [
            round(s + r, 2) for s, r in zip(walls["start"], walls["run"], strict=True)
        ],
        "other_processes_cpu_s_each": others,
        "tables_identical": bool(same),
    }
    for k, v in res.items():
        print(f"{k:40s} {v}")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    if not same:
        sys.exit("the cluster's samples table differs from the in-process one")


if __name__ == "__main__":
    main()
