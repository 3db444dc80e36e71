"""A spawn start method whose worker processes never import the caller's `__main__`.

multiprocessing's "spawn" (and "forkserver") start each worker by re-running
the parent's main module as `__mp_main__`, so that functions defined there can
be unpickled. A plain script that calls `sepmj.monte_carlo` at its top level,
with no `if __name__ == "__main__":` guard, then runs again in every worker,
whose own campaign cannot start a pool while it bootstraps: the pool breaks
(`BrokenProcessPool`). sepmj's tasks are functions of sepmj's own modules and
their arguments are sepmj's data, so a worker never needs the caller's main
module. `CleanSpawnContext` is the spawn context with the main module left out
of the data each new process is prepared from (`init_main_from_path` and
`init_main_from_name` of `multiprocessing.spawn.get_preparation_data`); the
rest (sys.path, working directory, authkey) is kept. The worker computes the
same functions on the same inputs, so its results are bit-identical to those
of any other executor.

A plain script, `python -c`, `python -m module` and a notebook then all run a
campaign without a guard. The price: a task may not be a function defined in
the caller's `__main__` (no sepmj task is).
"""

from __future__ import annotations

import threading
from multiprocessing import context, popen_spawn_posix, spawn

__all__ = ["CleanSpawnContext", "preparation_data"]

MAIN_KEYS = ("init_main_from_path", "init_main_from_name")  # what re-imports __main__
_LOCK = threading.Lock()  # one process launch at a time swaps the hook below


def preparation_data(name: str) -> dict:
    """What a new process is prepared from: spawn's data without MAIN_KEYS."""
    d = _ORIGINAL(name)
    for key in MAIN_KEYS:
        d.pop(key, None)
    return d


_ORIGINAL = spawn.get_preparation_data


class _Popen(popen_spawn_posix.Popen):
    """spawn's POSIX launcher, preparing the child from `preparation_data`.

    The launcher reads `multiprocessing.spawn.get_preparation_data` while it
    writes the child's start data; the hook is swapped for that call only,
    under a lock, and restored.
    """

    def _launch(self, process_obj) -> None:
        with _LOCK:
            spawn.get_preparation_data = preparation_data
            try:
                super()._launch(process_obj)
            finally:
                spawn.get_preparation_data = _ORIGINAL


class _Process(context.SpawnProcess):
    _start_method = "spawn"

    @staticmethod
    def _Popen(process_obj):
        return _Popen(process_obj)


class CleanSpawnContext(context.SpawnContext):
    """multiprocessing's spawn context whose processes do not import `__main__`
    (pass it as `mp_context` to a `ProcessPoolExecutor`)."""

    Process = _Process
