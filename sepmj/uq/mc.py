"""Monte Carlo samples on the batch engine: chunks and their columns.

Sample i's inputs come from a generator keyed by (seed, i), so a chunk is a
pure function of (scenario, seed, start, stop): the samples table is
bit-identical whatever the chunk size, the executor, the thread count or the
order chunks finish in.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from sepmj.core.schema import Scenario
from sepmj.exec import worker
from sepmj.sim.engine import Engine, RunResult
from sepmj.uq import uncertainty

# A running chunk reports its progress every this many steps.
REPORT_EVERY_STEPS = 25


def sample_columns(res: RunResult) -> dict[str, np.ndarray]:
    """Per-sample outputs of a run as named (n, ...) arrays."""
    return {
        "d_rel_m": res.d_rel_m,
        "rel_pos_m": res.rel_pos_m,
        "min_clearance_m": res.min_clearance_m,
        "min_clearance_time_s": res.min_clearance_time_s,
        "min_clearance_after_stroke_m": res.min_clearance_after_stroke_m,
        "recontact": res.recontact,
        "stroke_end_s": res.stroke_end_s,
        "line_stretch_s": res.line_stretch_s,
        "mach_at_sep": res.mach_at_sep,
        "payload_axial_n_at_sep": res.payload_axial_n_at_sep,
        "d_rel_grid_m": res.d_rel_grid_m,
        "failed": res.failed,
        "fail_time_s": res.fail_time_s,
        "fail_reason": np.array(res.fail_reason, dtype="U200"),
        **{f"model:{k}": v for k, v in res.model_values.items()},
    }


def run_samples(
    sc: Scenario,
    params: list[uncertainty.Param],
    x: np.ndarray,
    *,
    nthread: int = 1,
    step_callback: Callable | None = None,
) -> RunResult:
    """Run the samples with inputs x (n, P) as one batch."""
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
) -> dict[str, np.ndarray]:
    """The chunk of samples [start, stop_): a pure function of its arguments.

    The same arguments give the same bits on any machine, so a chunk lost with
    its worker can be recomputed anywhere. Runs on a single-threaded batch.

    Returns:
        The chunk's columns: "index" (n,), "inputs" (n, P) and `sample_columns`.
    """
    x = uncertainty.sample(params, corr, seed, np.arange(start, stop_))
    res = run_samples(sc, params, x, nthread=1, step_callback=step_callback)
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


def chunk_task(sc: Scenario, seed: int, start: int, stop: int) -> dict[str, np.ndarray]:
    """The task an executor runs: the chunk [start, stop) of scenario sc, in a
    worker process (a local pool, a Dask worker) or in process.

    Returns:
        the chunk's columns (`compute_chunk`), for the caller to save.
    """
    worker.setup()
    params = uncertainty.resolve(sc)
    corr = uncertainty.correlation_matrix(sc)
    cb = _chunk_callback(stop - start)
    return compute_chunk(sc, params, corr, seed, start, stop, step_callback=cb)
