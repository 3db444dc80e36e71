"""What a running task sees of its executor: progress reports and stop requests.

A task (a chunk of worlds) calls `report_steps` as it steps and `stop_requested`
between steps. Each executor installs the hooks that suit it in the process
that runs the task:

* a process pool: counters in shared memory, read by the parent;
* in process: the parent's own counter and stop flag;
* Dask: nothing (progress comes per finished task; the scheduler cancels).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

_HOOKS: dict = {"report": None, "stop": None}
_READY: dict = {}


def install(
    report: Callable[[int], None] | None = None, stop: Callable[[], bool] | None = None
) -> None:
    """Set this process's hooks (None: report nothing / never stop)."""
    _HOOKS.update(report=report, stop=stop)


def report_steps(k: int) -> None:
    """k more world-steps done by the running task."""
    f = _HOOKS["report"]
    if f is not None:
        f(k)


def stop_requested() -> bool:
    """Whether the executor asked the running task to stop."""
    f = _HOOKS["stop"]
    return bool(f is not None and f())


def setup() -> None:
    """Once per worker process: physics needs no OpenGL, and MuJoCo warnings are
    counted per world in the results, so they stay off the worker's console."""
    if _READY.get("pid") == os.getpid():
        return
    if "mujoco" not in sys.modules:
        os.environ["MUJOCO_GL"] = "disable"
    from sepmj.sim.mjlog import quiet_mujoco

    quiet_mujoco()
    _READY["pid"] = os.getpid()


def mark_set_up() -> None:
    """Treat this process as set up: `setup` then leaves it as it is (in process)."""
    _READY["pid"] = os.getpid()
