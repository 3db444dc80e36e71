"""Monte Carlo throughput against the raw MuJoCo floor, measured in one run.

1. The campaign: `sepmj.uq.campaign` on the paper case (or SCENARIO), N samples,
   its chunk size and worker threads, timed end to end (sampling, forces,
   events, stepping, checkpoints, table, statistics and figures).
2. The floor: `mujoco.batch.Batch.step` of the same compiled model, same
   timestep, same worlds and steps, same initial states, clamp released and
   parachute stowage released at the same steps, and the clearance sensor run
   for the same number of world-steps, with no force injection and no Python
   in the loop, on all threads.

Reports world-steps/s of each, their ratio, the campaign's wall time and the
peak memory (ru_maxrss of this process and of the largest worker process; the
total bound adds one such worker per thread).

Usage: python tools/bench_mc.py [SCENARIO] [--runs 20000] [--threads 0] [--set K=V ...]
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
from sepmj.sim import engine  # noqa: E402
from sepmj.sim.sims import BatchSim  # noqa: E402
from sepmj.uq import campaign, uncertainty  # noqa: E402


def floor(sc, runs: int, chunk: int, sensor_world_steps: int, nthread: int) -> float:
    """Seconds for the raw MuJoCo floor of the campaign's stepping."""
    params = uncertainty.resolve(sc)
    corr = uncertainty.correlation_matrix(sc)
    dt = sc.integration.timestep_s
    nsteps = int(np.ceil((sc.clamp.release_time_s + sc.analysis.end_after_release_s) / dt - 1e-9))
    k_release = int(round(sc.clamp.release_time_s / dt))
    k_eject = int(round((sc.clamp.release_time_s + sc.ejection_after_release_s) / dt))
    sensor_steps_per_world = sensor_world_steps / runs
    total = 0.0
    for a, b in campaign.chunk_ranges(runs, chunk):
        n = b - a
        x = uncertainty.sample(params, corr, sc.uncertainty.seed, np.arange(a, b))
        eng = engine.Engine(sc, n, {q.path: x[:, k] for k, q in enumerate(params)}, nthread=nthread)
        sim = BatchSim(eng.vehicle.model, n, nthread)
        mv = eng._apply_model_values(sim)
        eng.stow(sim, mv)
        eng._initial_state(sim.qpos, sim.qvel)
        v = eng.vehicle
        sim.eq_active[:, v.eq["clamp"]] = 1.0
        on = np.ones(n, bool)
        off = np.zeros(n, bool)
        sim.set_sensors(on)
        sim.forward()
        n_on = int(round(sensor_steps_per_world))
        t0 = time.perf_counter()
        for k in range(nsteps):
            if k == k_release:
                sim.eq_active[:, v.eq["clamp"]] = 0.0
            if k == k_eject:
                eng.unstow(sim, mv, np.arange(n))
            if k == n_on:
                sim.set_sensors(off)
            sim.step(None)
        total += time.perf_counter() - t0
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description="Monte Carlo throughput vs the MuJoCo floor")
    ap.add_argument("scenario", nargs="?", default=None)
    ap.add_argument("--runs", type=int, default=20000)
    ap.add_argument("--threads", type=int, default=0, help="0: all CPUs")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--json", help="also write the figures to this JSON file")
    a = ap.parse_args()
    sc = scenario.load(a.scenario, a.set)
    threads = a.threads or os.cpu_count() or 1
    chunk = sc.uncertainty.chunk_size
    dt = sc.integration.timestep_s
    nsteps = int(np.ceil((sc.clamp.release_time_s + sc.analysis.end_after_release_s) / dt - 1e-9))
    world_steps = a.runs * nsteps

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "mc"
        campaign.prepare(out, a.scenario, a.set, "mc", a.runs, sc.uncertainty.seed, chunk)
        t0 = time.perf_counter()
        campaign.run_mc(out, threads=threads, progress=False)
        wall = time.perf_counter() - t0
        table = campaign.load_samples(out)
    rss_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    child_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    # the engine's own count of sensor world-steps, re-run on one chunk per 10 for speed
    sens = 0
    probe = campaign.chunk_ranges(a.runs, chunk)
    params = uncertainty.resolve(sc)
    corr = uncertainty.correlation_matrix(sc)
    for lo, hi in probe:
        x = uncertainty.sample(params, corr, sc.uncertainty.seed, np.arange(lo, hi))
        r = (
            engine.Engine(
                sc, hi - lo, {q.path: x[:, k] for k, q in enumerate(params)}, nthread=threads
            ).run()
            if lo == 0
            else None
        )
        if r is not None:
            sens = r.sensor_world_steps * a.runs / (hi - lo)
            break
    t_floor = floor(sc, a.runs, chunk, int(sens), threads)
    res = {
        "date": time.strftime("%Y-%m-%d"),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
        "runs": a.runs,
        "chunk_size": chunk,
        "threads": threads,
        "timestep_s": dt,
        "steps_per_run": nsteps,
        "campaign_wall_s": round(wall, 2),
        "campaign_world_steps_per_s": round(world_steps / wall),
        "floor_wall_s": round(t_floor, 2),
        "floor_world_steps_per_s": round(world_steps / t_floor),
        "ratio_campaign_to_floor": round(t_floor / wall, 3),
        "peak_rss_mib_main": round(rss_mib, 1),
        "peak_rss_mib_largest_worker": round(child_mib, 1),
        "peak_rss_mib_total_bound": round(rss_mib + threads * child_mib, 1),
        "failed_samples": int(table["failed"].sum()),
    }
    for k, v in res.items():
        print(f"{k:30s} {v}")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
