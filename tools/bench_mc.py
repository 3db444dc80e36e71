"""Monte Carlo throughput against the raw MuJoCo floor, measured in one run.

1. The campaign: `sepmj.uq.runner` on the paper case (or SCENARIO), N samples,
   its chunk size and worker threads, timed end to end (sampling, forces,
   events, stepping, checkpoints, table, statistics and figures).
2. The floor: `mujoco.batch.Batch.step` of the same compiled model, same
   timestep, same worlds and steps, same initial states, clamp released and
   parachute stowage released at the same steps, and the clearance sensor run
   for the same number of world-steps, with no force model and no Python in
   the loop, on all threads. `xfrc_applied` is non-zero in the bodies the
   engine loads (the stages throughout, the parachute from bag ejection): a
   constant 1 mN, so that MuJoCo does the same force accumulation
   (`mj_xfrcAccumulate` skips a body whose six entries are zero; callgrind
   counts 5.7% more instructions per free-flight step with them non-zero).
   The floor without it (every entry zero, the definition up to 2026-12-16)
   is measured too, alternating chunk by chunk, and reported beside it.
3. Where one chunk's time goes: the campaign's first chunk re-run in this
   process on one thread under cProfile, split into MuJoCo's step, the
   force pass, the kinematics and the rest. `ratio_bound_physics` is the
   ratio the campaign would have if nothing but those three cost time:
   step / (step + force pass + kinematics).

Reports world-steps/s of each, their ratio, the campaign's wall time and the
peak memory (ru_maxrss of this process and of the largest worker process; the
total bound adds one such worker per thread).

Usage: python tools/bench_mc.py [SCENARIO] [--runs 20000] [--threads 0] [--set K=V ...]

With --baseline REV it compares against commit REV instead: REV is installed
into a temporary venv (`git archive` + `python -m venv` + `pip install
--no-deps`, the dependencies seen through a .pth file naming this
interpreter's site-packages), and the two campaigns, each with its own floor,
run alternately in fresh processes, --pairs times (default 2). It reports
each pair's speed-up (baseline wall / new wall) and their median, each side's
ratio to its own floor (each side's tool defines it: a side from before
2026-12-16 steps its floor with xfrc_applied zero), and each side's peak
memory, main process plus workers. Each side first runs an untimed campaign of
WARM_RUNS samples, so that no pair times a numba compile.

       python tools/bench_mc.py --runs 20000 --baseline bd07347 [--pairs 2]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import resource
import site
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sepmj.core import scenario  # noqa: E402
from sepmj.sim import engine  # noqa: E402
from sepmj.sim.sims import BatchSim  # noqa: E402
from sepmj.uq import runner, store, uncertainty  # noqa: E402

# the floor's stand-in load in the bodies the engine loads, N: its value does
# not change MuJoCo's cost, only whether it is zero does
FLOOR_XFRC_N = 1e-3

# the untimed warm-up campaign of each side before the pairs (--baseline), runs
WARM_RUNS = 200


def schedule(sc) -> tuple[int, int, int]:
    """The run's steps: (steps per run, clamp release step, bag ejection step)."""
    dt = sc.integration.timestep_s
    nsteps = int(np.ceil((sc.clamp.release_time_s + sc.analysis.end_after_release_s) / dt - 1e-9))
    k_release = int(round(sc.clamp.release_time_s / dt))
    k_eject = int(round((sc.clamp.release_time_s + sc.ejection_after_release_s) / dt))
    return nsteps, k_release, k_eject


def floor(
    sc, runs: int, chunk: int, sensor_world_steps: int, nthread: int, contact_world_steps: int
) -> tuple[float, float]:
    """Seconds for the raw MuJoCo floor of the campaign's stepping: (with the
    engine's bodies' xfrc_applied non-zero, with it all zero).

    The floor collides (and runs the constraint pipeline) for as many world-steps
    as the engine's collision gate let through, and senses for as many as its
    sensor gate did, at the start of the run where the engine needs them.
    """
    params = uncertainty.resolve(sc)
    corr = uncertainty.correlation_matrix(sc)
    total = [0.0, 0.0]
    for i, (a, b) in enumerate(store.chunk_ranges(runs, chunk)):
        x = uncertainty.sample(params, corr, sc.uncertainty.seed, np.arange(a, b))
        eng = engine.Engine(sc, b - a, {q.path: x[:, k] for k, q in enumerate(params)})
        for loaded in (True, False) if i % 2 == 0 else (False, True):
            total[0 if loaded else 1] += _floor_chunk(
                eng, nthread, sensor_world_steps / runs, contact_world_steps / runs, loaded
            )
    return total[0], total[1]


def _floor_chunk(
    eng, nthread: int, sensor_steps_per_world: float, contact_steps_per_world: float, loaded: bool
) -> float:
    """Seconds of the floor's stepping of engine eng's worlds, on a batch of its own."""
    n, v = eng.n, eng.vehicle
    nsteps, k_release, k_eject = schedule(eng.scenario)
    sim = BatchSim(v.model, n, nthread)
    mv = eng.apply_model_values(sim)
    eng.stow(sim, mv)
    eng.initial_state(sim.qpos, sim.qvel)
    sim.eq_active[:, v.eq["clamp"]] = 1.0
    on = np.ones(n, bool)
    off = np.zeros(n, bool)
    sim.set_sensors(on)
    sim.forward()
    n_on = int(round(sensor_steps_per_world))
    c_on = int(round(contact_steps_per_world))
    if loaded:
        sim.xfrc_applied[:, [v.body["booster"], v.body["payload"]], 2] = FLOOR_XFRC_N
    t0 = time.perf_counter()
    for k in range(nsteps):
        if k == k_release:
            sim.eq_active[:, v.eq["clamp"]] = 0.0
        if k == k_eject:
            eng.unstow(sim, mv, np.arange(n))
            if loaded:
                sim.xfrc_applied[:, v.body["chute"], 2] = FLOOR_XFRC_N
        if k == n_on:
            sim.set_sensors(off)
        if k == c_on:
            sim.set_gates(on if k < n_on else off, off, off)
        sim.step(None)
    return time.perf_counter() - t0


# cProfile's names for the parts of a chunk's time (the rest is everything else)
PARTS = {
    "step": ("~", "<built-in method mujoco._batch.step>"),
    "force_pass": ("stepforces.py", "_kernel"),
    "kinematics": ("kinematics.py", "_positions"),
}


def _profiled(eng) -> tuple:
    """eng.run() under cProfile: (its result, seconds per part of PARTS and "rest")."""
    pr = cProfile.Profile()
    t0 = time.perf_counter()
    pr.enable()
    r = eng.run()
    pr.disable()
    total = time.perf_counter() - t0
    stats = pstats.Stats(pr).stats
    parts = {}
    for name, key in PARTS.items():
        parts[name] = sum(
            v[2] for (file, _line, fn), v in stats.items() if file.endswith(key[0]) and fn == key[1]
        )
    parts["rest"] = total - sum(parts.values())
    return r, parts


def install(rev: str, tmp: Path) -> tuple[Path, Path]:
    """Commit rev as an installed package in a venv under tmp: (python, source tree)."""
    src, venv = tmp / "src", tmp / "venv"
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev], check=True, capture_output=True
    ).stdout
    src.mkdir()
    with tarfile.open(fileobj=io.BytesIO(archive)) as t:
        t.extractall(src, filter="data")
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    purelib = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True,
    ).stdout.strip()  # fmt: skip
    # the dependencies, from this interpreter's site-packages (not its .pth files,
    # so this checkout's own editable sepmj stays out)
    Path(purelib, "_bench_deps.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    subprocess.run([str(py), "-m", "pip", "install", "--quiet", "--no-deps", str(src)], check=True)
    return py, src


def one_side(py: Path, tool: Path, argv: list[str], out: Path) -> dict:
    """One campaign + floor in a fresh process; its JSON figures."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    subprocess.run([str(py), str(tool), *argv, "--json", str(out)], check=True, env=env)
    return json.loads(out.read_text())


def compare(a: argparse.Namespace) -> None:
    """Baseline REV against this checkout, alternating, a.pairs times."""

    def argv_for(runs: int) -> list[str]:
        argv = ([a.scenario] if a.scenario else []) + ["--runs", str(runs)]
        return argv + ["--threads", str(a.threads)] + [x for kv in a.set for x in ("--set", kv)]

    argv = argv_for(a.runs)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        py_base, src = install(a.baseline, tmp)
        sides = {
            "base": (py_base, src / "tools" / "bench_mc.py"),
            "new": (Path(sys.executable), Path(__file__)),
        }
        # A short untimed campaign on each side first: the baseline's fresh venv
        # compiles its numba kernels on first use (30-50 s, in the main process
        # and in each worker), and this checkout's cache may be cold too. Without
        # it pair 1 times the compile, not the code.
        for side, (py, tool) in sides.items():
            one_side(py, tool, argv_for(WARM_RUNS), tmp / f"warm-{side}.json")
            print(f"warm-up {side}: done", flush=True)
        pairs = []
        for i in range(a.pairs):
            # alternate which side goes first, so that drift in the machine's
            # load does not favour one side
            order = ("base", "new") if i % 2 == 0 else ("new", "base")
            got = {}
            for side in order:
                py, tool = sides[side]
                got[side] = one_side(py, tool, argv, tmp / f"{side}{i}.json")
                print(f"pair {i + 1} {side}: {got[side]['campaign_wall_s']} s", flush=True)
            pairs.append(got)
    speedups = [p["base"]["campaign_wall_s"] / p["new"]["campaign_wall_s"] for p in pairs]

    def med(side: str, key: str) -> float:
        return float(np.median([p[side][key] for p in pairs]))

    res = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
        "baseline": a.baseline,
        "runs": a.runs,
        "pairs": a.pairs,
        "speedups": [round(x, 3) for x in speedups],
        "median_speedup": round(float(np.median(speedups)), 3),
    }
    for side in ("base", "new"):
        for key in (
            "timestep_s",
            "steps_per_run",
            "campaign_wall_s",
            "floor_wall_s",
            "ratio_campaign_to_floor",
            "peak_rss_mib_main",
            "peak_rss_mib_largest_worker",
            "peak_rss_mib_total_bound",
        ):
            res[f"{side}_{key}_median"] = med(side, key)
        res[f"{side}_ratio_campaign_to_floor_each"] = [
            p[side]["ratio_campaign_to_floor"] for p in pairs
        ]
        # figures an older side's tool does not report
        for key in ("ratio_campaign_to_floor_xfrc_zero", "ratio_bound_physics"):
            if all(key in p[side] for p in pairs):
                res[f"{side}_{key}_each"] = [p[side][key] for p in pairs]
    for k, v in res.items():
        print(f"{k:40s} {v}")
    if a.json:
        Path(a.json).write_text(json.dumps({**res, "pairs_detail": pairs}, indent=2) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description="Monte Carlo throughput vs the MuJoCo floor")
    ap.add_argument("scenario", nargs="?", default=None)
    ap.add_argument("--runs", type=int, default=20000)
    ap.add_argument("--threads", type=int, default=0, help="0: all CPUs")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--baseline", help="a commit to compare against (see the module doc)")
    ap.add_argument("--pairs", type=int, default=2, help="with --baseline: alternating pairs")
    a = ap.parse_args()
    if a.baseline:
        if a.pairs < 2:
            raise SystemExit("--pairs must be at least 2")
        compare(a)
        return
    sc = scenario.load(a.scenario, a.set)
    threads = a.threads or os.cpu_count() or 1
    chunk = sc.uncertainty.chunk_size
    dt = sc.integration.timestep_s
    nsteps = schedule(sc)[0]
    world_steps = a.runs * nsteps

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "mc"
        store.prepare(out, a.scenario, a.set, "mc", a.runs, sc.uncertainty.seed, chunk)
        t0 = time.perf_counter()
        runner.run_mc(out, threads=threads, progress=False)
        wall = time.perf_counter() - t0
        table = store.load_samples(out)
    rss_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    child_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    # the engine's own count of sensor and collision world-steps, and where a
    # chunk's time goes: the first chunk re-run on one thread under cProfile
    lo, hi = store.chunk_ranges(a.runs, chunk)[0]
    params = uncertainty.resolve(sc)
    corr = uncertainty.correlation_matrix(sc)
    x = uncertainty.sample(params, corr, sc.uncertainty.seed, np.arange(lo, hi))
    ov = {q.path: x[:, k] for k, q in enumerate(params)}
    # a small batch first: the compiled kernels load from numba's cache on first call
    engine.Engine(sc, 2, {p: v[:2] for p, v in ov.items()}, nthread=1).run()
    r, parts = _profiled(engine.Engine(sc, hi - lo, ov, nthread=1))
    sens = r.sensor_world_steps * a.runs / (hi - lo)
    cont = r.contact_world_steps * a.runs / (hi - lo)
    t_floor, t_floor_zero = floor(sc, a.runs, chunk, int(sens), threads, int(cont))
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
        "floor_wall_s_xfrc_zero": round(t_floor_zero, 2),
        "ratio_campaign_to_floor_xfrc_zero": round(t_floor_zero / wall, 3),
        "chunk_parts_s": {k: round(v, 3) for k, v in parts.items()},
        "ratio_bound_physics": round(
            parts["step"] / (parts["step"] + parts["force_pass"] + parts["kinematics"]), 3
        ),
        "peak_rss_mib_main": round(rss_mib, 1),
        "peak_rss_mib_largest_worker": round(child_mib, 1),
        "peak_rss_mib_total_bound": round(rss_mib + threads * child_mib, 1),
        "failed_samples": int(table["failed"].sum()),
        "collision_world_steps_per_run": round(cont / a.runs, 1),
    }
    for k, v in res.items():
        print(f"{k:30s} {v}")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
