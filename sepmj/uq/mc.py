"""Monte Carlo samples on the batch engine: chunks and their columns.

Sample i's inputs come from a generator keyed by (seed, i), so a chunk is a
pure function of (scenario, seed, start, stop): the samples table is
bit-identical whatever the chunk size, the executor, the thread count or the
order chunks finish in.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sepmj.core.schema import Scenario
from sepmj.exec import worker
from sepmj.sim import tablerange
from sepmj.sim.engine import Engine, RunResult
from sepmj.uq import samplers, uncertainty, vehicle
from sepmj.uq.tablecols import (  # noqa: F401  (re-exported: mc.TABLE_OUTSIDE, ...)
    TABLE_OUTSIDE,
    TABLE_QUERIED,
    table_columns,
)

# A running chunk reports its progress every this many steps.
REPORT_EVERY_STEPS = 25


@dataclass(frozen=True)
class Design:
    """How a campaign's inputs are drawn (`sepmj.uq.samplers`).

    Attributes:
        sampler: "random" (independent, Philox (seed, i)), "sobol" (scrambled
            Sobol') or "lhs" (Latin hypercube).
        replicates: R independent randomized-QMC replicates (sobol, lhs):
            sample i is point i // R of replicate i % R. None for random.
        runs: the campaign's size (an LHS replicate is a design of runs / R points).
    """

    sampler: str = "random"
    replicates: int | None = None
    runs: int | None = None


RANDOM = Design()


def draw_inputs(
    params: list[uncertainty.Param],
    corr: np.ndarray,
    seed: int,
    index: np.ndarray,
    design: Design = RANDOM,
) -> np.ndarray:
    """Physical inputs (len(index), P) of the samples `index`: a function of
    (seed, i) and, for QMC, of its replicate, whatever the chunk."""
    index = np.asarray(index, dtype=np.int64)
    if design.sampler == "random":
        return uncertainty.sample(params, corr, seed, index)
    r_count = int(design.replicates)
    n_per = design.runs // r_count if design.sampler == "lhs" else None
    x = np.empty((len(index), len(params)))
    for r in range(r_count):
        rows = np.nonzero(index % r_count == r)[0]
        if rows.size:
            x[rows] = samplers.physical(
                design.sampler, params, corr, seed=seed, index=index[rows] // r_count,
                replicate=r, n_per_replicate=n_per,
            )  # fmt: skip
    return x


def sample_columns(res: RunResult) -> dict[str, np.ndarray]:
    """Per-sample outputs of a run as named (n, ...) arrays (a vehicle's run is
    its columns already, `sepmj.uq.vehicle`)."""
    if isinstance(res, vehicle.VehicleColumns):
        return dict(res)
    return {
        "d_rel_m": res.d_rel_m,
        "rel_pos_m": res.rel_pos_m,
        "min_clearance_m": res.min_clearance_m,
        "min_clearance_time_s": res.min_clearance_time_s,
        "min_clearance_after_stroke_m": res.min_clearance_after_stroke_m,
        "min_clearance_after_stroke_time_s": res.min_clearance_after_stroke_time_s,
        "recontact": res.recontact,
        "stroke_end_s": res.stroke_end_s,
        "line_stretch_s": res.line_stretch_s,
        "mach_at_sep": res.mach_at_sep,
        "payload_axial_n_at_sep": res.payload_axial_n_at_sep,
        "d_rel_grid_m": res.d_rel_grid_m,
        "clearance_at_m": res.clearance_at_m,
        "rel_angle_deg": res.rel_angle_deg,
        "rel_rate_deg_s": res.rel_rate_deg_s,
        "min_clearance_window_m": res.min_clearance_window_m,
        "min_clearance_window_time_s": res.min_clearance_window_time_s,
        "t_reach_s": res.t_reach_s,
        "failed": res.failed,
        "fail_time_s": res.fail_time_s,
        "fail_reason": np.array(res.fail_reason, dtype="U200"),
        **{f"model:{k}": v for k, v in res.model_values.items()},
        **table_columns(res),
    }


def run_samples(
    sc: Scenario,
    params: list[uncertainty.Param],
    x: np.ndarray,
    *,
    nthread: int = 1,
    step_callback: Callable | None = None,
) -> RunResult:
    """Run the samples with inputs x (n, P) as one batch (a vehicle scenario: on
    `VehicleEngine`, its columns, `sepmj.uq.vehicle.run_samples`)."""
    if vehicle.is_vehicle(sc):
        return vehicle.run_samples(sc, params, x, nthread=nthread, step_callback=step_callback)
    ov = {q.path: x[:, k] for k, q in enumerate(params)}
    return Engine(sc, len(x), ov, nthread=nthread).run(step_callback=step_callback)


class Interrupted(Exception):
    """Raised inside a chunk when the campaign is asked to stop."""


def compute_chunk(
    sc: Scenario,
    params: list[uncertainty.Param],
    corr: np.ndarray,
    seed: int,
    start: int,
    stop_: int,
    *,
    step_callback: Callable | None = None,
    design: Design = RANDOM,
) -> dict[str, np.ndarray]:
    """The chunk of samples [start, stop_): a pure function of its arguments.

    The same arguments give the same bits on any machine, so a chunk lost with
    its worker can be recomputed anywhere. Runs on a single-threaded batch.

    Returns:
        The chunk's columns: "index" (n,), "inputs" (n, P) and `sample_columns`.
    """
    x = draw_inputs(params, corr, seed, np.arange(start, stop_), design)
    try:
        res = run_samples(sc, params, x, nthread=1, step_callback=step_callback)
    except tablerange.TablesOutsideGrid as e:  # name the samples, not the chunk's worlds
        raise tablerange.TablesOutsideGrid(tablerange.name_worlds(str(e), start)) from None
    return {"index": np.arange(start, stop_), "inputs": x, **sample_columns(res)}


def _chunk_callback(n: int) -> Callable[[int, int], None]:
    """The engine step callback of a running chunk of n worlds: it reports the
    chunk's world-steps to its executor, and stops when the executor asks."""

    def cb(k: int, _total: int) -> None:
        if worker.stop_requested():
            raise Interrupted
        if k % REPORT_EVERY_STEPS == 0:
            worker.report_steps(REPORT_EVERY_STEPS * n)

    return cb


def chunk_task(
    sc: Scenario, seed: int, start: int, stop: int, design: Design = RANDOM
) -> dict[str, np.ndarray]:
    """The task an executor runs: the chunk [start, stop) of scenario sc, in a
    worker process (a local pool, a Dask worker) or in process.

    Returns:
        the chunk's columns (`compute_chunk`), for the caller to save.
    """
    worker.setup()
    params = uncertainty.resolve(sc)
    corr = uncertainty.correlation_matrix(sc)
    cb = _chunk_callback(stop - start)
    return compute_chunk(sc, params, corr, seed, start, stop, step_callback=cb, design=design)
