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
from collections.abc import Iterator
from concurrent.futures import Executor
from contextlib import contextmanager

from sepmj.core.errors import SepmjError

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


class DaskExecutor(Executor):
    """A Dask client as a `ChunkExecutor` (`Client.get_executor`).

    Every task goes to the scheduler at once (`window` None). A task whose
    worker dies is rerun elsewhere by the scheduler (same inputs, same bits);
    one that raised is retried RETRIES times. Shutting the executor down
    cancels its tasks but leaves the client open.
    """

    window = None

    def __init__(self, client) -> None:
        self._ex = client.get_executor(retries=RETRIES, pure=False)

    def submit(self, fn, /, *args, **kwargs):
        return self._ex.submit(fn, *args, **kwargs)

    def live_steps(self) -> None:
        return None  # a task reports when it finishes

    def request_stop(self) -> None:
        pass  # the loop cancels the futures; the scheduler drops the tasks

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._ex.shutdown(wait=wait and not cancel_futures)

    def __exit__(self, exc_type, exc, tb) -> bool:
        self.shutdown(wait=exc_type is None, cancel_futures=exc_type is not None)
        return False
