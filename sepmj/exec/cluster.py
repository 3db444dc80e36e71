"""Campaigns on a Dask `distributed` cluster.

The cluster only computes. Each task is one chunk of samples (or one FOSM
batch), a pure function of the scenario and sample indices that are sent with
it, so remote workers need sepmj installed but no shared filesystem. Results
come back to the client, which checkpoints each chunk atomically into the
campaign directory as it completes, exactly as the in-process engine does:

* the samples table and statistics are bit-identical to a local run;
* a worker lost mid-chunk only costs that chunk, which the scheduler reruns on
  another worker (same inputs, same bits), so no sample is lost or counted
  twice;
* a restarted client resumes from the chunks on disk (`sepmj mc --resume`).

Dask is imported only when a cluster is asked for.
"""

from __future__ import annotations

import logging
import os
import sys
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from sepmj.core.errors import SepmjError

if TYPE_CHECKING:  # the engine (and MuJoCo) load only when a task runs
    import numpy as np

    from sepmj.core.scenario import Scenario

# Bounded wait for the scheduler to answer (and for its first worker): a
# wrong address must fail well within the 30 s a user will wait for an error.
DEFAULT_CONNECT_TIMEOUT_S = 10.0
# A task whose worker dies is rerun elsewhere; after this many deaths it is
# declared bad (KilledWorker) instead of taking down worker after worker.
ALLOWED_FAILURES = 3
# Reruns of a task that raised (not of a lost worker): guards against a
# transient error on one worker, e.g. out of memory.
RETRIES = 1


def check_address(address: str) -> str:
    """Validate a scheduler address such as tcp://HOST:PORT; returns it unchanged."""
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, loc = parse_address(address)
        if scheme in ("tcp", "tls"):
            parse_host_port(loc)
    except (ValueError, TypeError) as e:
        raise SepmjError(
            f"--scheduler {address}: not a scheduler address ({e}); expected tcp://HOST:PORT"
        ) from None
    return address


def _worker_sepmj_version() -> str:
    import sepmj

    return sepmj.__version__


def _check_workers(client, address: str, timeout_s: float) -> None:
    """At least one worker; the scheduler and every worker on the client's sepmj version."""
    import sepmj

    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except TimeoutError:
        raise SepmjError(
            f"the Dask scheduler at {address} has no workers (waited {timeout_s:g} s): "
            "start some with `dask worker ADDRESS --nthreads 1`, or raise --connect-timeout"
        ) from None
    mine = sepmj.__version__
    try:  # the scheduler unpickles the tasks, so it needs sepmj too
        theirs = client.run_on_scheduler(_worker_sepmj_version)
    except Exception as e:
        raise SepmjError(
            f"the Dask scheduler at {address} cannot run sepmj ({type(e).__name__}: {e}); "
            f"it needs sepmj {mine} installed, as every worker does"
        ) from None
    if theirs != mine:
        raise SepmjError(
            f"the Dask scheduler at {address} runs sepmj {theirs}; it needs sepmj {mine}, "
            "as every worker does"
        )
    try:
        versions = client.run(_worker_sepmj_version)
    except Exception as e:  # e.g. ModuleNotFoundError from a worker without sepmj
        raise SepmjError(
            f"cannot run sepmj on the Dask workers at {address} ({type(e).__name__}: {e}); "
            f"every worker needs sepmj {mine} installed"
        ) from None
    bad = {w: v for w, v in versions.items() if v != mine}
    if bad:
        w, v = next(iter(bad.items()))
        raise SepmjError(
            f"Dask worker {w} at {address} runs sepmj {v}; every worker needs sepmj {mine} "
            f"({len(bad)} of {len(versions)} workers differ)"
        )


@contextmanager
def open_client(
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S,
) -> Iterator[object | None]:
    """A Dask client for a campaign, or None for the in-process engine.

    Args:
        scheduler: address of an existing scheduler, tcp://HOST:PORT.
        workers: start a LocalCluster of this many single-threaded worker
            processes on 127.0.0.1 (no dashboard) instead.
        connect_timeout_s: bound on reaching the scheduler and its first worker, s.

    Yields:
        a `distributed.Client`, closed (and its LocalCluster shut down) on exit;
        None when neither scheduler nor workers is given.

    Raises:
        SepmjError: conflicting options, an unreachable scheduler or one with no
            usable workers, within about connect_timeout_s.
    """
    if scheduler is not None and workers is not None:
        raise SepmjError("--scheduler and --workers exclude each other: give one")
    if scheduler is None and workers is None:
        yield None
        return
    if not connect_timeout_s > 0:
        raise SepmjError("--connect-timeout must be > 0")
    if workers is not None and workers < 1:
        raise SepmjError("--workers must be >= 1")
    if scheduler is not None:
        check_address(scheduler)
    import dask
    from distributed import Client, LocalCluster

    cluster = None
    if workers is not None:
        local_config = {
            "distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
            # the statistical profiler feeds only the dashboard, which is off
            "distributed.worker.profile.enabled": False,
        }
        with dask.config.set(local_config):  # the nannies pass it on to their workers
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=logging.ERROR,  # no worker chatter on the user's console
                # the scheduler's HTTP endpoints (health, metrics) still listen:
                # on loopback and a free port, not on everyone's 8787
                scheduler_kwargs={
                    "allowed_failures": ALLOWED_FAILURES,
                    "dashboard_address": "127.0.0.1:0",
                },
            )
        client = Client(cluster, timeout=connect_timeout_s)
        address = cluster.scheduler_address
    else:
        try:
            client = Client(scheduler, timeout=connect_timeout_s)
        except (OSError, TimeoutError) as e:
            raise SepmjError(
                f"cannot reach the Dask scheduler at {scheduler} within "
                f"{connect_timeout_s:g} s ({e}); check the address and that "
                "`dask scheduler` is running there (nothing was written)"
            ) from None
        address = scheduler
    try:
        _check_workers(client, address, connect_timeout_s)
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


_READY: dict = {}


def _worker_setup() -> None:
    """Once per worker process: physics needs no OpenGL, and MuJoCo warnings are
    counted per world in the results, so keep them off the worker's console."""
    if _READY.get("pid") == os.getpid():
        return
    if "mujoco" not in sys.modules:
        os.environ["MUJOCO_GL"] = "disable"
    from sepmj.sim.mjlog import quiet_mujoco

    quiet_mujoco()
    _READY["pid"] = os.getpid()


def mc_chunk_task(sc: Scenario, seed: int, start: int, stop: int) -> dict[str, np.ndarray]:
    """Worker task: the Monte Carlo chunk [start, stop) of scenario sc.

    Returns:
        the chunk's columns (`campaign.compute_chunk`), for the client to save.
    """
    _worker_setup()
    from sepmj.uq import campaign, uncertainty

    params = uncertainty.resolve(sc)
    corr = uncertainty.correlation_matrix(sc)
    return campaign.compute_chunk(sc, params, corr, seed, start, stop)


def fosm_task(sc: Scenario) -> dict:
    """Worker task: FOSM of scenario sc (one batch of 2P + 1 worlds); stats.json content."""
    _worker_setup()
    from sepmj.uq import campaign

    return campaign.run_fosm(sc, nthread=1)


def run_campaigns(
    client,
    outs: Sequence[Path],
    *,
    progress: bool = True,
    max_chunks: int | None = None,
    on_chunk: Callable[[Path, int, int], None] | None = None,
) -> list[bool]:
    """Run (or resume) Monte Carlo campaigns with their chunks on the cluster.

    The chunks of all campaigns are submitted together, so the cluster stays
    busy across campaigns (a sweep). Each chunk is checkpointed by this process
    as it completes; complete campaigns then get their table, stats and figures.

    Args:
        client: a `distributed.Client`.
        outs: campaign directories made by `campaign.prepare`.
        progress: draw the progress bar on stderr (per finished chunk).
        max_chunks: submit at most this many new chunks per campaign (tests).
        on_chunk: called with (out, start, stop) after each chunk is saved.

    Returns:
        per campaign, True when it is complete.

    Raises:
        KeyboardInterrupt: after cancelling the rest; saved chunks are kept.
        SepmjError: a chunk that keeps killing its workers, or a lost scheduler.
    """
    from concurrent.futures import CancelledError

    from distributed import KilledWorker, as_completed

    from sepmj.uq import campaign

    plans = [campaign.plan(out, max_chunks) for out in outs]
    total = sum(p.cfg.runs * p.nsteps for p in plans)
    done = sum(p.done_samples * p.nsteps for p in plans)
    bar = campaign.Progress(total, done, enabled=progress)
    run_id = uuid.uuid4().hex[:12]
    futures = {}
    try:
        for k, p in enumerate(plans):
            for a, b in p.todo:
                f = client.submit(
                    mc_chunk_task,
                    p.sc,
                    p.cfg.seed,
                    a,
                    b,
                    key=f"sepmj-mc-{run_id}-{k}-{a:08d}-{b:08d}",
                    retries=RETRIES,
                )
                futures[f] = (p, a, b)
        for f in as_completed(list(futures)):
            p, a, b = futures[f]
            try:
                arrays = f.result()
            except KilledWorker as e:
                raise SepmjError(
                    f"chunk [{a}, {b}) of {p.out} was lost with its worker more often than "
                    f"the scheduler allows ({e}); finished chunks are kept: "
                    f"sepmj mc --resume {p.out}"
                ) from None
            except CancelledError:
                raise SepmjError(
                    f"the Dask cluster cancelled chunk [{a}, {b}) of {p.out} (scheduler lost?); "
                    f"finished chunks are kept: sepmj mc --resume {p.out}"
                ) from None
            campaign.save_chunk(p.out, a, b, arrays)
            f.release()
            bar.add((b - a) * p.nsteps)
            if on_chunk is not None:
                on_chunk(p.out, a, b)
    except BaseException:
        client.cancel(list(futures))
        raise
    finally:
        bar.close()
    return [campaign.finish_if_complete(p) for p in plans]
