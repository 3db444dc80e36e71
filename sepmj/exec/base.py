"""The one executor interface a campaign loop runs on.

Every executor is a `concurrent.futures.Executor` (submit, futures, shutdown)
with three extras:

* `window`: how many tasks it wants in flight (None: all at once, as a Dask
  cluster does to keep every worker busy; 1: in process);
* `live_steps()`: world-steps reported so far by its tasks (`worker.report_steps`),
  or None where tasks report nothing until they finish (Dask);
* `request_stop()`: ask running tasks to stop at their next step (Ctrl-C).
"""

from __future__ import annotations

from concurrent.futures import Executor
from typing import Protocol, runtime_checkable


@runtime_checkable
class ChunkExecutor(Protocol):
    window: int | None

    def submit(self, fn, /, *args, **kwargs): ...

    def live_steps(self) -> int | None: ...

    def request_stop(self) -> None: ...

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None: ...


def make_executor(*, client=None, threads: int = 0, tasks: int = 1) -> Executor:
    """The executor of a run: a Dask client's if given, else a local one.

    Args:
        client: a `distributed.Client`, or None.
        threads: local worker processes (0: one per CPU; 1: in process).
        tasks: how many tasks there are (no more local processes than that).
    """
    if client is not None:
        from sepmj.exec.cluster import DaskExecutor

        return DaskExecutor(client)
    from sepmj.exec.local import local_executor

    return local_executor(threads, tasks)
