"""Executors on this machine: in process, or a pool of worker processes.

Both are `concurrent.futures` executors with the two extras a campaign loop
needs (see `sepmj.exec.base.ChunkExecutor`): the world-steps reported by the
tasks still running, and a stop request that running tasks see between steps.
Processes, not threads, keep one chunk's numpy and Python work from waiting on
another's for the GIL.
"""

from __future__ import annotations

import os
import signal
from concurrent.futures import Executor, Future, ProcessPoolExecutor

from sepmj.exec import worker
from sepmj.exec.cleanspawn import CleanSpawnContext


class InProcessExecutor(Executor):
    """Runs each task at once, in this process, when it is submitted.

    One task is in flight at a time (`window` 1), so the loop saves each
    result before the next task starts. Ctrl-C reaches the task directly.
    """

    window = 1

    def __init__(self) -> None:
        self._steps = 0
        self._listener = None
        worker.mark_set_up()  # this process keeps its own GL and log settings

    def submit(self, fn, /, *args, **kwargs) -> Future:
        f: Future = Future()
        worker.install(self._report, None)
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as e:
            if isinstance(e, KeyboardInterrupt):
                raise
            f.set_exception(e)
        finally:
            worker.install(None, None)
        return f

    def _report(self, k: int) -> None:
        self._steps += k
        if self._listener is not None:
            self._listener(self._steps)

    def on_steps(self, listener) -> None:
        """Call listener(total world-steps reported so far) as tasks report them."""
        self._listener = listener

    def live_steps(self) -> int:
        return self._steps

    def request_stop(self) -> None:
        pass  # the task runs in the caller's thread: Ctrl-C stops it


def _pool_init(counter, stop) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides on Ctrl-C
    worker.setup()

    def report(k: int) -> None:
        with counter.get_lock():
            counter.value += k

    worker.install(report, lambda: bool(stop.value))


class ProcessExecutor(ProcessPoolExecutor):
    """A pool of `workers` spawned processes sharing a step counter and a stop flag.

    The processes do not import the caller's `__main__` (`CleanSpawnContext`), so
    a script without an `if __name__ == "__main__":` guard, `python -c` and a
    notebook run a campaign as a guarded script does.

    Args:
        workers: processes (>= 1).
    """

    def __init__(self, workers: int) -> None:
        ctx = CleanSpawnContext()
        self._counter, self._stop = ctx.Value("q", 0), ctx.Value("b", 0)
        # two tasks per worker in flight: a worker never waits for the next task
        self.window = 2 * workers
        super().__init__(
            workers, mp_context=ctx, initializer=_pool_init, initargs=(self._counter, self._stop)
        )

    def live_steps(self) -> int:
        return int(self._counter.value)

    def request_stop(self) -> None:
        self._stop.value = 1


def local_executor(threads: int, tasks: int) -> Executor:
    """The executor for `threads` worker processes (0: one per CPU; 1: in process),
    never more processes than tasks."""
    workers = min(threads if threads > 0 else (os.cpu_count() or 1), max(tasks, 1))
    return InProcessExecutor() if workers <= 1 else ProcessExecutor(workers)
