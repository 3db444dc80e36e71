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
import signal
import threading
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
    cluster = client = None
    try:
        client, cluster, address = _connect(scheduler, workers, connect_timeout_s)
        _check_workers(client, address, connect_timeout_s)
        yield client
    except BaseException:
        _close_quietly(client, cluster)  # keep the user's error, not a shutdown's
        raise
    client.close()
    if cluster is not None:
        cluster.close()


def _close_quietly(client, cluster) -> None:
    """Close what was opened after an error or Ctrl-C, whatever state it is in.

    Ctrl-C while a LocalCluster starts leaves workers half up, and closing those
    raises from deep in `distributed` (an AssertionError on a worker's status).
    """
    log = logging.getLogger("distributed")
    level = log.level
    log.setLevel(logging.CRITICAL)  # its shutdown's complaints are not the user's error
    try:
        for thing in (client, cluster):
            if thing is None:
                continue
            try:
                thing.close()
            except BaseException:  # noqa: BLE001 - a second Ctrl-C, or distributed's own
                pass
    finally:
        log.setLevel(level)


@contextmanager
def _sigint_held() -> Iterator[list]:
    """Hold Ctrl-C (SIGINT) in the block: the list it yields is non-empty if one came.

    Only in the main thread with Python's own handler installed (where Ctrl-C
    raises KeyboardInterrupt); elsewhere nothing changes.
    """
    got: list = []
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield got
        return
    signal.signal(signal.SIGINT, lambda *_: got.append(True))
    try:
        yield got
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def _forkserver_deaf_to_ctrl_c() -> None:
    """Start multiprocessing's fork server with SIGINT ignored, so the worker
    processes it forks ignore it too (`distributed.worker.multiprocessing-method`
    "forkserver").

    A terminal's Ctrl-C reaches every process in its group, and a Dask worker
    interrupted mid-import or mid-chunk prints a traceback. Workers that ignore
    it leave Ctrl-C to this process, which cancels their tasks and closes them.
    (The fork server keeps the SIGINT action it started with for the children
    it forks; an ignored action survives exec, a Python handler does not.)
    SIGINT is ignored here only while the server process is spawned.
    """
    from multiprocessing import forkserver

    if threading.current_thread() is not threading.main_thread():
        forkserver.ensure_running()  # signals are the main thread's to set
        return
    handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        forkserver.ensure_running()
    finally:
        signal.signal(signal.SIGINT, handler)


def _connect(scheduler: str | None, workers: int | None, connect_timeout_s: float):
    """(client, LocalCluster or None, scheduler address) for open_client."""
    import dask
    from distributed import Client, LocalCluster

    cluster = None
    if workers is not None:
        local_config = {
            "distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
            # the statistical profiler feeds only the dashboard, which is off
            "distributed.worker.profile.enabled": False,
            # workers forked by a fork server that ignores Ctrl-C
            # (`_forkserver_deaf_to_ctrl_c`)
            "distributed.worker.multiprocessing-method": "forkserver",
        }
        _forkserver_deaf_to_ctrl_c()
        try:
            # Ctrl-C while the cluster starts would leave half-started workers
            # that nothing can close quietly: it is held until the cluster is up
            with dask.config.set(local_config), _sigint_held() as interrupted:
                # the nannies pass the config on to their workers
                cluster = LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    # no worker chatter on the user's console, not even a heartbeat
                    # that fails as the cluster closes: a failed chunk comes back
                    # with its error, and sepmj reports it
                    silence_logs=logging.CRITICAL,
                    # the scheduler's HTTP endpoints (health, metrics) still listen:
                    # on loopback and a free port, not on everyone's 8787
                    scheduler_kwargs={
                        "allowed_failures": ALLOWED_FAILURES,
                        "dashboard_address": "127.0.0.1:0",
                    },
                )
            if interrupted:
                raise KeyboardInterrupt
            client = Client(cluster, timeout=connect_timeout_s)
        except BaseException:  # Ctrl-C, held until the cluster was up, lands here
            _close_quietly(None, cluster)
            raise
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
    return client, cluster, address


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
