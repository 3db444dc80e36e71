"""Cost of the vehicle engine per world-step against the number of bodies.

For B = 1, 2, 3, 5 bodies (a stack of B cylinders, a weld and a spring between
neighbours released at t = 0, a pair sensed between neighbours, aerodynamics,
gravity and Earth rotation on), it times `VehicleEngine.run(trace=False)` on N
worlds, and MuJoCo's own floor on the same compiled model in the same run:
`mujoco.batch.Batch.step` of the N worlds from the same start state, welds
released, with no force pass, no events and no measurements (the same
persistent batch, each step leaving the next state's position and velocity
    python tools/bench_bodies.py [--worlds 256] [--seconds 0.5] [--repeat 3] \
        [--json FILE]
(floor / engine: 1 is as fast as MuJoCo alone).

    python tools/bench_bodies.py [--worlds 256] [--seconds 0.5] [--repeat 3] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sepmj.core import scenario  # noqa: E402
from sepmj.sim.nbody.engine import VehicleEngine  # noqa: E402
from sepmj.sim.sims import BatchSim  # noqa: E402


def stack_toml(n_bodies: int, seconds: float) -> str:
    """A vehicle of n_bodies stacked 2 m cylinders (0.5 m diameter, 2 mm gaps)."""
    out = [
        f'name = "stack{n_bodies}"',
        f'description = "{n_bodies} stacked cylinders"',
    ]
    for i in range(n_bodies):
        out += [
            "[[bodies]]",
            f'name = "b{i}"',
            "mass_kg = 50.0\nx_cg_m = 1.0\nixx_kg_m2 = 2.0\niyy_kg_m2 = 17.0\nizz_kg_m2 = 17.0",
            "[bodies.geometry]\nlength_m = 2.0\ndiameter_m = 0.5",
            f"[bodies.placement]\nx_m = {-2.002 * i}",
            "[bodies.aero]\ncd = 0.5\ncmq_const = -5.0\ncnr_const = -5.0",
        ]
    for i in range(1, n_bodies):
        out += [
            f'[[welds]]\nname = "w{i}"\nbody_a = "b{i - 1}"\nbody_b = "b{i}"\nrelease_time_s = 0.0',
            f'[[springs]]\nname = "s{i}"\nsite_a = "b{i - 1}_base"\nsite_b = "b{i}_nose"',
            "stiffness_n_m = 20000.0\ncompression_m = 0.05",
            f'[[pairs]]\na = "b{i - 1}"\nb = "b{i}"',
        ]
    out += [
        "[separation]\nmach = 1.5\naltitude_m = 1000.0\nflight_path_angle_deg = 30.0",
        "heading_deg = 0.0",
        "[integration]\ntimestep_s = 0.001",
        f"[analysis]\ntimes_after_release_s = [{seconds}]\nend_after_release_s = {seconds}",
    ]
    return "\n".join(out) + "\n"


def _floor(model, n: int, qpos: np.ndarray, qvel: np.ndarray, inputs: list) -> float:
    """MuJoCo alone on the engine's own trajectory: from its start state, given
    each step the constraints and applied forces the engine gave it (so the
    contacts, constraints and sensors it meets are the same), with no force
    pass, no events and no measurements in between."""
    sim = BatchSim(model, n, nthread=1, persistent=True)
    sim.qpos[:], sim.qvel[:] = qpos, qvel
    sim.eq_active[:] = inputs[0][0]
    sim.forward()
    t0 = time.perf_counter()
    prev = inputs[0][0]
    for eq, xfrc in inputs:
        sim.xfrc_applied[:] = xfrc
        if eq is not prev and not np.array_equal(eq, prev):
            sim.eq_active[:] = eq
            sim.forward()
        prev = eq
        sim.step(None, stage=mujoco.mjtStage.mjSTAGE_VEL)
    return time.perf_counter() - t0


def measure(n_bodies: int, worlds: int, seconds: float, repeat: int, tmp: Path) -> dict:
    f = tmp / f"stack{n_bodies}.toml"
    f.write_text(stack_toml(n_bodies, seconds))
    sc = scenario.load(f)
    eng = VehicleEngine(sc, worlds)
    steps = int(round(seconds / sc.integration.timestep_s))
    inputs: list = []
    eng.run(trace=False, inputs=inputs)  # compile, warm, and what MuJoCo is given
    start = BatchSim(eng.compiled.model, worlds)
    eng.initial_state(start.qpos, start.qvel, eng.compiled.model)
    t_eng, t_floor = [], []
    for _ in range(repeat):  # alternate, so the machine's drift hits both alike
        t0 = time.perf_counter()
        eng.run(trace=False)
        t_eng.append(time.perf_counter() - t0)
        t_floor.append(_floor(eng.compiled.model, worlds, start.qpos, start.qvel, inputs))
    ws = worlds * steps
    e, fl = float(np.median(t_eng)) / ws * 1e6, float(np.median(t_floor)) / ws * 1e6
    return {"bodies": n_bodies, "worlds": worlds, "steps": steps, "engine_us_per_world_step": e,
            "floor_us_per_world_step": fl, "ratio_floor_over_engine": fl / e}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--seconds", type=float, default=0.5, help="simulated time per run, s")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--bodies", default="1,2,3,5")
    ap.add_argument("--json", metavar="FILE")
    a = ap.parse_args(argv)
    import tempfile

    rows = []
    with tempfile.TemporaryDirectory() as d:
        for b in (int(x) for x in a.bodies.split(",")):
            rows.append(measure(b, a.worlds, a.seconds, a.repeat, Path(d)))
            r = rows[-1]
            print(
                f"{b} bodies: engine {r['engine_us_per_world_step']:.2f} us/world-step, "
                f"MuJoCo floor {r['floor_us_per_world_step']:.2f}, "
                f"ratio {r['ratio_floor_over_engine']:.2f}",
                flush=True,
            )
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
