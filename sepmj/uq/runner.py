"""The one campaign loop: tasks on an executor, checkpoints, progress, Ctrl-C.

Every run of many tasks goes through `run_tasks`, whatever executes them (in
process, a local process pool, a Dask cluster; `sepmj.exec`): Monte Carlo
chunks of one or many campaigns (`run_campaigns`, `run_mc`) and the FOSM
points of a sweep. Results come back to this process, which checkpoints each
one as it arrives, so a stop at any moment keeps every finished task and a
resume redoes none of them.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, CancelledError, Future, wait
from dataclasses import asdict
from pathlib import Path

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.files import atomic_savez, atomic_write_text
from sepmj.exec.base import make_executor
from sepmj.exec.progress import Progress
from sepmj.uq import mc, mcstats, stopping, store, tables, vehicle, vmcstats

# How often the loop wakes to redraw progress while tasks run, s.
POLL_S = 0.5

# Called with (campaign dir, samples table, params, scenario, stats) once a
# campaign is complete: the caller's figures (statistics never draw).
OnComplete = Callable[[Path, dict, list, object, dict], object]


def run_tasks(
    executor,
    tasks: Iterable[tuple[object, Callable, tuple]],
    on_done: Callable[[object, Future], None],
    *,
    on_poll: Callable[[], None] | None = None,
    drop: Callable[[object], bool] | None = None,
) -> None:
    """Run (key, fn, args) tasks on the executor, at most `executor.window` in flight.

    Args:
        executor: a `sepmj.exec.base.ChunkExecutor`.
        tasks: what to run, submitted in order.
        on_done: called as on_done(key, future) as each task finishes, in
            completion order; it reads `future.result()` and checkpoints.
        on_poll: called every POLL_S while tasks run (progress).
        drop: tasks whose key it returns True for are no longer wanted: those
            queued are cancelled (a running one finishes and is handed over).

    Raises:
        KeyboardInterrupt, or whatever on_done raises: after asking running
            tasks to stop, cancelling the queued ones and waiting for them.
    """
    window = executor.window
    todo = iter(tasks)
    pending: dict[Future, object] = {}

    def fill() -> None:
        while window is None or len(pending) < window:
            nxt = next(todo, None)
            if nxt is None:
                return
            key, fn, args = nxt
            pending[executor.submit(fn, *args)] = key

    try:
        fill()
        while pending:
            finished, _ = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
            for f in finished:
                on_done(pending.pop(f), f)
            if drop is not None and finished:
                for f in [f for f, key in pending.items() if drop(key)]:
                    if f.cancel():
                        del pending[f]
            fill()
            if on_poll is not None:
                on_poll()
    except BaseException:
        executor.request_stop()
        # A cancelled task never runs; wait only for those already running. (A
        # Dask future cancelled just as its result arrives is never marked done,
        # so waiting on every cancelled future could wait for ever.)
        running = [f for f in pending if not f.cancel()]
        wait(running)
        raise


def _chunk_result(f: Future, out: Path, a: int, b: int) -> dict:
    """A chunk's arrays, or a SepmjError that says how to resume."""
    hint = f"finished chunks are kept: sepmj mc --resume {out}"
    try:
        return f.result()
    except CancelledError:
        raise SepmjError(
            f"the executor cancelled chunk [{a}, {b}) of {out} (scheduler lost?); {hint}"
        ) from None
    except (SepmjError, KeyboardInterrupt, mc.Interrupted):
        raise
    except Exception as e:
        if type(e).__name__ == "KilledWorker":
            why = "was lost with its worker more often than the scheduler allows"
        else:
            why = "failed in its worker"
        what = f"{type(e).__name__}: {e}"
        raise SepmjError(f"chunk [{a}, {b}) of {out} {why} ({what}); {hint}") from e


def finish_mc(out: Path, cfg: store.CampaignConfig, sc, params) -> tuple[dict, dict]:
    """Assemble the samples table and statistics of a complete campaign.

    Returns:
        (the samples table, the stats.json content).
    """
    table = store.load_samples(out, store.runs_used(out, cfg))
    atomic_savez(
        out / store.SAMPLES_NPZ,
        **table,
        input_paths=np.array([q.path for q in params]),
    )
    if vehicle.is_vehicle(sc):  # per pair (`sepmj.uq.vehicle`)
        vehicle.write_csv(out / store.SAMPLES_CSV, table, params, sc)
        st = vmcstats.mc_stats(table, params, sc, cfg)
    else:
        tables.write_csv(out / store.SAMPLES_CSV, table, params, sc)
        st = mcstats.mc_stats(table, params, sc, cfg)
    if (out / store.STOP).exists():
        st["stopping"] = json.loads((out / store.STOP).read_text())
    atomic_write_text(out / store.STATS, json.dumps(st, indent=2) + "\n")
    return table, st


def finish_if_complete(p: store.Plan, on_complete: OnComplete | None = None) -> bool:
    """Write the table and stats (and the caller's figures) once every chunk is on disk."""
    complete = store.is_complete(p.out, p.cfg)
    if complete:
        table, st = finish_mc(p.out, p.cfg, p.sc, p.params)
        if on_complete is not None:
            on_complete(p.out, table, p.params, p.sc, st)
    return complete


class Stopper:
    """Sequential stopping of one campaign: looks at its check points as the
    contiguous prefix of finished samples reaches them.

    The looks use exactly the first n samples of the table, so the decision is
    the same whatever the order chunks finish in; on resume the looks are
    replayed from the chunks on disk.
    """

    def __init__(self, p: store.Plan) -> None:
        self.p = p
        cfg, sc = p.cfg, p.sc
        self.times = tuple(sc.analysis.times_after_release_s)
        self.targets = [stopping.parse_target(x, self.times, sc) for x in cfg.until]
        self.replicates = cfg.replicates  # RQMC: intervals from the replicates
        block = cfg.replicates or 1
        self.points = stopping.check_points(cfg.min_runs or 1, cfg.runs, block) if cfg.until else []
        self.decided = (p.out / store.STOP).exists()  # stopped by its targets
        self.ends = {
            a: b
            for a, b in store.chunk_ranges(cfg.runs, cfg.chunk_size)
            if store.chunk_path(p.out, a, b).exists()
        }
        self.looks: list[dict] = []

    def prefix(self) -> int:
        """Samples 0 .. n - 1 all on disk: n."""
        n = 0
        while n in self.ends:
            n = self.ends[n]
        return n

    def saved(self, a: int, b: int) -> None:
        """Chunk [a, b) is on disk: look at every check point it completes."""
        self.ends[a] = b
        if self.decided or not self.targets:
            return
        have = self.prefix()
        while self.points and self.points[0] <= have:
            n = self.points.pop(0)
            table = store.load_samples(self.p.out, n)
            safe = mcstats.safe_distance(table, self.p.params, self.p.sc)
            ev = [
                stopping.evaluate(t, table, safe, self.times, self.replicates) for t in self.targets
            ]
            self.looks.append({"runs": n, "met": stopping.decide(ev)})
            if stopping.decide(ev) or n >= self.p.cfg.runs:
                self._stop(n, ev)
                return

    def _stop(self, n: int, ev: list) -> None:
        cfg = self.p.cfg
        doc = {
            "runs_used": n,
            "cap": cfg.runs,
            "min_runs": cfg.min_runs,
            "all_met": stopping.decide(ev),
            "targets": [asdict(e) for e in ev],
            "looks": self.looks,
            "rule": stopping.RULE,
        }
        atomic_write_text(self.p.out / store.STOP, json.dumps(doc, indent=2) + "\n")
        self.decided = True


def run_campaigns(
    outs: list[Path],
    executor,
    *,
    progress: bool = True,
    max_chunks: int | None = None,
    on_chunk: Callable[[Path, int, int], None] | None = None,
    on_complete: OnComplete | None = None,
) -> list[bool]:
    """Run (or resume) Monte Carlo campaigns, all their chunks on one executor.

    The chunks of every campaign are submitted together, so the workers stay
    busy across campaigns (a sweep).

    Args:
        outs: campaign directories made by `store.prepare`.
        executor: where the chunks run (`sepmj.exec.base.make_executor`).
        progress: draw the progress bar on stderr.
        max_chunks: run at most this many new chunks per campaign (tests of resume).
        on_chunk: called with (out, start, stop) after each chunk is saved.
        on_complete: called for each campaign that completes (figures).

    Returns:
        per campaign, True when it is complete.

    Raises:
        KeyboardInterrupt: after finished chunks are safely on disk.
        SepmjError: a chunk that failed on the executor.
    """
    plans = [store.plan(out, max_chunks) for out in outs]
    base = sum(p.done_samples * p.nsteps for p in plans)
    bar = Progress(sum(p.cfg.runs * p.nsteps for p in plans), base, enabled=progress)
    saved = [0]  # world-steps of the chunks saved in this run

    def live() -> None:
        steps = executor.live_steps()
        bar.set(base + max(saved[0], steps or 0))

    stoppers = {p.out: Stopper(p) for p in plans}

    def on_done(key, f: Future) -> None:
        p, a, b = key
        store.save_chunk(p.out, a, b, _chunk_result(f, p.out, a, b))
        saved[0] += (b - a) * p.nsteps
        stoppers[p.out].saved(a, b)
        live()
        if on_chunk is not None:
            on_chunk(p.out, a, b)

    if hasattr(executor, "on_steps"):
        executor.on_steps(lambda steps: bar.set(base + steps))
    for s in stoppers.values():  # a resumed campaign replays its looks first
        for a in sorted(s.ends):
            s.saved(a, s.ends[a])
    tasks = (
        ((p, a, b), mc.chunk_task, (p.sc, p.cfg.seed, a, b, p.cfg.design()))
        for p in plans
        for a, b in p.todo
        if not stoppers[p.out].decided
    )

    def drop(key) -> bool:
        return stoppers[key[0].out].decided

    try:
        run_tasks(executor, tasks, on_done, on_poll=live, drop=drop)
    finally:
        bar.close()
    return [finish_if_complete(p, on_complete) for p in plans]


def run_mc(
    out: Path,
    *,
    threads: int = 0,
    progress: bool = True,
    max_chunks: int | None = None,
    client=None,
    on_complete: OnComplete | None = None,
) -> bool:
    """Run (or resume) the Monte Carlo campaign in `out` until complete.

    Args:
        out: a directory made by `store.prepare`.
        threads: local worker processes (0: one per CPU; 1: in this process).
            Each steps one chunk at a time on a single-threaded batch. Results
            do not depend on it.
        progress: draw the progress bar.
        max_chunks: stop after this many new chunks (for tests of resume).
        client: a `distributed.Client`: run the chunks on its Dask cluster
            instead (threads is then unused). Same results.
        on_complete: called once the campaign completes (figures).

    Returns:
        True when every sample is done (then the table and stats are written).

    Raises:
        KeyboardInterrupt: after finished chunks are safely on disk.
    """
    todo = len(store.plan(out, max_chunks).todo)
    with make_executor(client=client, threads=threads, tasks=todo) as ex:
        return run_campaigns(
            [out], ex, progress=progress, max_chunks=max_chunks, on_complete=on_complete
        )[0]
