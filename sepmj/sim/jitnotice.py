"""A word on stderr while the engine's numba kernels compile, which only a cold cache does.

The kernels are compiled once and cached (`cache=True`, under NUMBA_CACHE_DIR:
see sepmj/__init__.py); on a fresh install, or after any change to the sources
of physics/ and sim/, the first run compiles them for a minute or two. Without
a word that looks like a hang. `install` registers a listener on numba's
"numba:compile" event, which numba raises only when a kernel is not in the
cache (a kernel loaded from the cache raises none), so a warm run prints
nothing. On the first compile of one of sepmj's kernels it prints one line,
and then one line per kernel compiled, with the seconds so far.

SEPMJ_COMPILE_NOTICE=0 in the environment silences it (the command line sets
it for --quiet, which promises nothing on stderr but errors; worker processes
inherit it).
"""

from __future__ import annotations

import os
import sys
import time

from numba.core import event as nb_event

# The kernels' compile on a cold cache, rounded up, measured on the project's
# 2-core machine at load 4-5 (fresh NUMBA_CACHE_DIR; the first run against the
# second): `sepmj simulate paper` 28-42 s against 3.5-5.6 s warm (13 kernels,
# 17-24 s of compiling), `sepmj simulate fairing` 16 s against 5-6 s (the
# vehicle engine's 4 kernels, 10 s). The line says "about" this.
COLD_COMPILE_S = 30
ENV = "SEPMJ_COMPILE_NOTICE"  # "0": no notice

_installed = []


def _wanted() -> bool:
    return os.environ.get(ENV) != "0"


def _is_sepmj(event) -> bool:
    py_func = getattr(event.data.get("dispatcher"), "py_func", None)
    return getattr(py_func, "__module__", "").startswith("sepmj.")


def _name(event) -> str:
    f = event.data["dispatcher"].py_func
    return f"{f.__module__.removeprefix('sepmj.')}.{f.__qualname__}"


class CompileNotice(nb_event.Listener):
    """numba listener: the notice before the first compile, a line after each kernel.

    Only compiles at depth 0 (a kernel, not the jitted functions it calls and
    numba compiles with it) of sepmj's own functions are counted. numba
    compiles under its global compiler lock, so events never interleave.
    """

    def __init__(self, stream=None) -> None:
        self.stream = stream
        self.depth = 0
        self.kernels = 0
        self.t0_s: float | None = None
        self.started_s = 0.0

    def _print(self, line: str) -> None:
        print(line, file=self.stream or sys.stderr, flush=True)

    def on_start(self, event) -> None:
        if self.depth == 0 and _is_sepmj(event) and _wanted():
            if self.t0_s is None:
                self.t0_s = time.perf_counter()
                where = os.environ.get("NUMBA_CACHE_DIR", "numba's cache")
                self._print(
                    "sepmj: compiling the engine's kernels once (about "
                    f"{COLD_COMPILE_S} s on a 2-core machine; cached afterwards in {where})"
                )
            self.started_s = time.perf_counter()
        self.depth += 1

    def on_end(self, event) -> None:
        self.depth -= 1
        if self.depth == 0 and _is_sepmj(event) and self.t0_s is not None and _wanted():
            self.kernels += 1
            now = time.perf_counter()
            self._print(
                f"sepmj:   compiled {_name(event)} ({now - self.started_s:.1f} s; "
                f"{self.kernels} kernels, {now - self.t0_s:.0f} s so far)"
            )


def install() -> None:
    """Register the notice with numba, once per process."""
    if _installed:
        return
    notice = CompileNotice()
    nb_event.register("numba:compile", notice)
    _installed.append(notice)
