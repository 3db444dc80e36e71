"""Monte Carlo and FOSM campaigns on the batch engine.

Both methods share the scenario's dispersion vector (`sepmj.uq.uncertainty`) and
the one batch engine:

* FOSM is one batch of the 2P + 1 central-difference points;
* Monte Carlo is N samples in chunks. Sample i's inputs come from a generator
  keyed by (seed, i), so the samples table is bit-identical whatever the chunk
  size, the thread count or the order chunks finish in.

A campaign directory holds `campaign.json` (what to run), `scenario.toml` (a
copy of the scenario), `chunks/` (one .npz per finished chunk, written
atomically), and once complete `samples.npz` (every column, exact float64),
`samples.csv` (the same table, readable), `stats.json` and figures. An
interrupted campaign resumes from its finished chunks: none is redone or lost.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sepmj.core import scenario as scn
from sepmj.core.errors import SepmjError
from sepmj.core.files import atomic_savez, atomic_write_text, read_config, write_config
from sepmj.core.scenario import Scenario
from sepmj.sim.engine import Engine, RunResult
from sepmj.uq import stats, uncertainty

CONFIG = "campaign.json"
SCENARIO_COPY = "scenario.toml"
CHUNKS = "chunks"
SAMPLES_NPZ = "samples.npz"
SAMPLES_CSV = "samples.csv"
STATS = "stats.json"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class CampaignConfig:
    """What a campaign runs; enough to resume it or replay any sample."""

    method: str
    runs: int
    seed: int
    chunk_size: int
    overrides: tuple[str, ...]
    format_version: int = FORMAT_VERSION

    def save(self, out: Path) -> None:
        write_config(out / CONFIG, asdict(self))

    @classmethod
    def load(cls, out: Path) -> CampaignConfig:
        raw = read_config(out, CONFIG, "campaign", FORMAT_VERSION)
        raw["overrides"] = tuple(raw["overrides"])
        return cls(**raw)


def campaign_scenario(out: Path, cfg: CampaignConfig) -> Scenario:
    """The campaign's scenario, from its copy and recorded overrides."""
    return scn.load(out / SCENARIO_COPY, cfg.overrides)


def check_new(out: Path, sc: Scenario, runs: int, chunk_size: int) -> None:
    """The checks `prepare` makes before writing anything, for callers that
    must fail early (before connecting to a cluster)."""
    if not sc.dispersions:
        raise SepmjError("the scenario has no [[dispersions]]: nothing to disperse")
    if runs < 1 or chunk_size < 1:
        raise SepmjError("--runs and --chunk-size must be >= 1")
    if (out / CONFIG).exists():
        raise SepmjError(f"{out} already holds a campaign: use --resume {out}, or another --out")


def prepare(
    out: Path,
    scenario_path: str | None,
    overrides: list[str],
    method: str,
    runs: int,
    seed: int,
    chunk_size: int,
) -> tuple[Scenario, CampaignConfig]:
    """Validate inputs, then create the campaign directory. Nothing is written on error."""
    sc = scn.load(scenario_path, overrides)
    check_new(out, sc, runs, chunk_size)
    src, ov = scn.copy_inputs(scenario_path, sc, overrides)
    cfg = CampaignConfig(method, runs, seed, chunk_size, ov)
    try:
        (out / CHUNKS).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, out / SCENARIO_COPY)
        cfg.save(out)
    except OSError as e:
        raise SepmjError(f"cannot write campaign directory {out}: {e.strerror}") from None
    return sc, cfg


# ---------------------------------------------------------------------------
# Sample tables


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


def _chunk_path(out: Path, start: int, stop: int) -> Path:
    return out / CHUNKS / f"{start:08d}-{stop:08d}.npz"


def chunk_ranges(runs: int, chunk_size: int) -> list[tuple[int, int]]:
    return [(s, min(s + chunk_size, runs)) for s in range(0, runs, chunk_size)]


class Interrupted(Exception):
    """Raised inside a chunk when the campaign is asked to stop."""


class Progress:
    """A progress bar with ETA on stderr, fed with completed world-steps."""

    def __init__(self, total: int, done: int = 0, enabled: bool = True, label: str = "mc"):
        self.total, self.done, self.enabled, self.label = total, done, enabled, label
        self.t0 = time.monotonic()
        self.start_done = done
        self.lock = threading.Lock()
        self._last = 0.0

    def add(self, k: int) -> None:
        with self.lock:
            self.done += k
            now = time.monotonic()
            if self.enabled and (now - self._last > 0.5 or self.done >= self.total):
                self._last = now
                self._draw(now)

    def _draw(self, now: float) -> None:
        frac = self.done / self.total if self.total else 1.0
        rate = (self.done - self.start_done) / max(now - self.t0, 1e-9)
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        bar = "#" * int(30 * frac)
        eta_s = f"{int(eta // 60)}m{int(eta % 60):02d}s" if np.isfinite(eta) else "?"
        sys.stderr.write(f"\r{self.label} [{bar:<30s}] {100 * frac:5.1f}%  ETA {eta_s}  ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


# Worker processes: each holds its campaign's scenario once, steps its chunks
# on a single-threaded batch, and reports progress and watches for a stop
# request through shared memory. Processes (not threads) keep the numpy force
# evaluation of one chunk from waiting on another's for the GIL.
_W: dict = {}


def _worker_init(out: str, counter, stop) -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides on Ctrl-C
    from sepmj.sim.mjlog import quiet_mujoco

    quiet_mujoco()
    _W.update(out=Path(out), counter=counter, stop=stop)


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


def save_chunk(out: Path, start: int, stop_: int, arrays: dict[str, np.ndarray]) -> Path:
    """Checkpoint a computed chunk atomically into the campaign directory."""
    idx = np.asarray(arrays.get("index"))
    if idx.shape != (stop_ - start,) or not np.array_equal(idx, np.arange(start, stop_)):
        raise SepmjError(f"chunk [{start}, {stop_}) came back with the wrong samples")
    path = _chunk_path(out, start, stop_)
    atomic_savez(path, **arrays)
    return path


def _run_chunk(out: Path, start: int, stop_: int, on_steps=None, should_stop=None) -> int:
    """Run samples [start, stop_) and write their chunk file atomically."""
    cfg = CampaignConfig.load(out)
    if _W.get("key") != str(out):
        sc = campaign_scenario(out, cfg)
        _W.update(
            key=str(out),
            sc=sc,
            params=uncertainty.resolve(sc),
            corr=uncertainty.correlation_matrix(sc),
        )
    sc, params, corr = _W["sc"], _W["params"], _W["corr"]
    n = stop_ - start

    def cb(k: int, _total: int) -> None:
        if should_stop is not None and should_stop():
            raise Interrupted
        if on_steps is not None and k % 25 == 0:
            on_steps(25 * n)

    save_chunk(
        out, start, stop_, compute_chunk(sc, params, corr, cfg.seed, start, stop_, step_callback=cb)
    )
    return n


def _pool_job(start: int, stop_: int) -> int:
    counter, stop = _W["counter"], _W["stop"]

    def on_steps(k: int) -> None:
        with counter.get_lock():
            counter.value += k

    return _run_chunk(_W["out"], start, stop_, on_steps, lambda: bool(stop.value))


@dataclass(frozen=True)
class Plan:
    """What is left of a campaign: its config, scenario and the chunks to run.

    Attributes:
        out: the campaign directory.
        todo: (start, stop) of the chunks not yet on disk, in order.
        done_samples: samples already on disk.
        nsteps: engine steps per sample (progress accounting).
    """

    out: Path
    cfg: CampaignConfig
    sc: Scenario
    params: list
    todo: list
    done_samples: int
    nsteps: int


def plan(out: Path, max_chunks: int | None = None) -> Plan:
    """The chunks of the campaign in `out` still to run (at most max_chunks)."""
    cfg = CampaignConfig.load(out)
    sc = campaign_scenario(out, cfg)
    todo = [r for r in chunk_ranges(cfg.runs, cfg.chunk_size) if not _chunk_path(out, *r).exists()]
    done_samples = cfg.runs - sum(b - a for a, b in todo)
    nsteps = int(
        np.ceil(
            (sc.clamp.release_time_s + sc.analysis.end_after_release_s) / sc.integration.timestep_s
            - 1e-9
        )
    )
    todo = todo[:max_chunks] if max_chunks is not None else todo
    return Plan(out, cfg, sc, uncertainty.resolve(sc), todo, done_samples, nsteps)


def finish_if_complete(p: Plan) -> bool:
    """Write the table, stats and figures once every chunk is on disk."""
    ranges = chunk_ranges(p.cfg.runs, p.cfg.chunk_size)
    complete = all(_chunk_path(p.out, *r).exists() for r in ranges)
    if complete:
        finish_mc(p.out, p.cfg, p.sc, p.params)
    return complete


def run_mc(
    out: Path,
    *,
    threads: int = 0,
    progress: bool = True,
    max_chunks: int | None = None,
    client=None,
) -> bool:
    """Run (or resume) the Monte Carlo campaign in `out` until complete.

    Args:
        out: a directory made by `prepare`.
        threads: worker processes (0: one per CPU; 1: in this process). Each
            steps one chunk at a time on a single-threaded batch. Results do
            not depend on it.
        progress: draw the progress bar.
        max_chunks: stop after this many new chunks (for tests of resume).
        client: a `distributed.Client`: run the chunks on its Dask cluster
            instead (`sepmj.exec.cluster`; threads is then unused). Same results.

    Returns:
        True when every sample is done (then the table and stats are written).

    Raises:
        KeyboardInterrupt: after finished chunks are safely on disk.
    """
    if client is not None:
        from sepmj.exec import cluster

        return cluster.run_campaigns(client, [out], progress=progress, max_chunks=max_chunks)[0]
    import multiprocessing as mp

    p = plan(out, max_chunks)
    todo, nsteps = p.todo, p.nsteps
    bar = Progress(p.cfg.runs * nsteps, p.done_samples * nsteps, enabled=progress)
    workers = min(threads if threads > 0 else (os.cpu_count() or 1), max(len(todo), 1))
    ctx = mp.get_context("spawn")
    counter, stop = ctx.Value("q", 0), ctx.Value("b", 0)
    try:
        if workers <= 1:
            for a, b in todo:
                _run_chunk(out, a, b, bar.add)
        else:
            with ProcessPoolExecutor(
                workers,
                mp_context=ctx,
                initializer=_worker_init,
                initargs=(str(out), counter, stop),
            ) as pool:
                pending = {pool.submit(_pool_job, a, b) for a, b in todo}
                try:
                    while pending:
                        finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                        for f in finished:
                            f.result()
                        bar.done = p.done_samples * nsteps
                        bar.add(counter.value)  # redraws
                except KeyboardInterrupt:
                    stop.value = 1
                    for f in pending:
                        f.cancel()
                    wait(pending)
                    raise
    finally:
        bar.close()
    return finish_if_complete(p)


def load_samples(out: Path) -> dict[str, np.ndarray]:
    """The assembled samples table of a complete campaign (from its chunks)."""
    cfg = CampaignConfig.load(out)
    parts = []
    for r in chunk_ranges(cfg.runs, cfg.chunk_size):
        p = _chunk_path(out, *r)
        if not p.exists():
            raise SepmjError(f"campaign {out} is incomplete: chunk {r} missing (use --resume)")
        with np.load(p) as z:
            parts.append({k: z[k] for k in z.files})
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def finish_mc(out: Path, cfg: CampaignConfig, sc: Scenario, params) -> dict:
    """Assemble the samples table, statistics and figures of a complete campaign."""
    table = load_samples(out)
    atomic_savez(out / SAMPLES_NPZ, **table, input_paths=np.array([q.path for q in params]))
    write_csv(out / SAMPLES_CSV, table, params, sc)
    st = mc_stats(table, params, sc, cfg)
    atomic_write_text(out / STATS, json.dumps(st, indent=2) + "\n")
    from sepmj.views import uqplots  # figures only consume results

    uqplots.mc_figures(out, table, params, sc, st)
    return st


def write_csv(path: Path, table: dict, params, sc: Scenario) -> None:
    times = sc.analysis.times_after_release_s
    cols: list[tuple[str, np.ndarray, str]] = [("index", table["index"], "d")]
    for k, q in enumerate(params):
        cols.append((f"in:{q.path}", table["inputs"][:, k], ".17g"))
    for j, t in enumerate(times):
        cols.append((f"d_rel_m@{t:g}", table["d_rel_m"][:, j], ".17g"))
        for c, name in enumerate("xyz"):
            cols.append((f"rel_{name}_m@{t:g}", table["rel_pos_m"][:, j, c], ".17g"))
    for k in (
        "min_clearance_m",
        "min_clearance_after_stroke_m",
        "stroke_end_s",
        "line_stretch_s",
        "mach_at_sep",
        "payload_axial_n_at_sep",
    ):
        cols.append((k, table[k], ".17g"))
    cols += [
        ("recontact", table["recontact"].astype(int), "d"),
        ("failed", table["failed"].astype(int), "d"),
    ]
    lines = [",".join([c[0] for c in cols] + ["fail_reason"])]
    for i in range(len(table["index"])):
        row = [format(c[1][i], c[2]) for c in cols]
        row.append('"' + str(table["fail_reason"][i]).replace('"', "'") + '"')
        lines.append(",".join(row))
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)


def _safe_distance(table: dict, params, sc: Scenario) -> np.ndarray:
    paths = [q.path for q in params]
    if "analysis.safe_distance_m" in paths:
        return table["inputs"][:, paths.index("analysis.safe_distance_m")]
    return np.full(len(table["index"]), sc.analysis.safe_distance_m)


OUTPUT_NAMES = ("d_rel_m", "rel_x_m", "rel_y_m", "rel_z_m")


def _outputs_at(table: dict, j: int) -> dict[str, np.ndarray]:
    return {
        "d_rel_m": table["d_rel_m"][:, j],
        "rel_x_m": table["rel_pos_m"][:, j, 0],
        "rel_y_m": table["rel_pos_m"][:, j, 1],
        "rel_z_m": table["rel_pos_m"][:, j, 2],
    }


def mc_stats(table: dict, params, sc: Scenario, cfg: CampaignConfig) -> dict:
    """stats.json content of a Monte Carlo campaign."""
    failed = table["failed"].astype(bool)
    ok = ~failed
    times = sc.analysis.times_after_release_s
    safe = _safe_distance(table, params, sc)
    outputs: dict = {k: {} for k in OUTPUT_NAMES}
    p_unsafe = {}
    for j, t in enumerate(times):
        key = f"{t:g}"
        for name, x in _outputs_at(table, j).items():
            m = stats.moments(x[ok])
            m["order_statistic_bounds"] = {
                "upper_99.865_at_90": stats.order_statistic_bound(x[ok], upper=True),
                "lower_0.135_at_90": stats.order_statistic_bound(x[ok], upper=False),
            }
            outputs[name][key] = m
        d = table["d_rel_m"][:, j]
        p_unsafe[key] = stats.probability(d < safe, ok)
    grid = table["d_rel_grid_m"][ok]
    return {
        "method": "mc",
        "scenario": sc.name,
        "runs": int(cfg.runs),
        "failed": int(failed.sum()),
        "failed_samples": [
            {
                "index": int(i),
                "reason": str(table["fail_reason"][k]),
                "inputs": {q.path: float(table["inputs"][k, c]) for c, q in enumerate(params)},
            }
            for k, i in enumerate(table["index"])
            if failed[k]
        ],
        "seed": int(cfg.seed),
        "chunk_size": int(cfg.chunk_size),
        "analysis_times_s": list(times),
        "parameters": [asdict(q) for q in params],
        "outputs": outputs,
        "p_unsafe": p_unsafe,
        "p_recontact": stats.probability(table["recontact"].astype(bool), ok),
        "min_clearance_after_stroke_m": stats.moments(table["min_clearance_after_stroke_m"][ok]),
        "worst_clearance_sample": worst_sample(table),
        "grid": {
            "t_s": _grid_t(sc, grid.shape[1]),
            "mean": np.nanmean(grid, axis=0).tolist() if len(grid) else [],
            "std": np.nanstd(grid, axis=0, ddof=1).tolist() if len(grid) > 1 else [],
        },
    }


def _grid_t(sc: Scenario, g: int) -> list[float]:
    return [round(0.05 * k, 10) for k in range(g)]


def worst_sample(table: dict) -> int | None:
    """Index of the good sample with the smallest clearance after the spring stroke."""
    ok = ~table["failed"].astype(bool)
    if not ok.any():
        return None
    c = np.where(ok, table["min_clearance_after_stroke_m"], np.inf)
    return int(table["index"][int(np.argmin(c))])


# ---------------------------------------------------------------------------
# FOSM


def normal_below(x: float, mean: float, std: float) -> dict:
    """P(X <= x) for X normal(mean, std): {"p", "z"}; z is None when std is 0.

    A non-finite mean or std (an output that was never measured) gives p None.
    """
    from scipy.stats import norm

    if not (np.isfinite(mean) and np.isfinite(std)):
        return {"p": None, "z": None}
    if std == 0:
        return {"p": float(mean <= x), "z": None}
    z = (x - mean) / std
    return {"p": float(norm.cdf(z)), "z": float(z)}


def run_fosm(sc: Scenario, *, nthread: int = 0) -> dict:
    """FOSM (Eq. 7.1) of the scenario: one batch of 2P + 1 worlds; the stats.json content."""
    params = uncertainty.resolve(sc)
    if not params:
        raise SepmjError("the scenario has no [[dispersions]]: nothing to disperse")
    corr = uncertainty.correlation_matrix(sc)
    pts = uncertainty.fosm_points(params)
    res = run_samples(sc, params, pts, nthread=nthread)
    if res.failed.any():
        bad = [int(i) for i in np.nonzero(res.failed)[0]]
        raise SepmjError(f"FOSM points {bad} diverged: {res.fail_reason[bad[0]]}")
    sigma = np.array([q.sigma for q in params])
    times = sc.analysis.times_after_release_s
    outputs: dict = {k: {} for k in OUTPUT_NAMES}
    p_unsafe = {}
    safe_mom = None
    paths = [q.path for q in params]
    cols = sample_columns(res)
    for j, t in enumerate(times):
        key = f"{t:g}"
        for name, f in _outputs_at(cols, j).items():
            mo = uncertainty.fosm_moments(f, sigma, corr)
            outputs[name][key] = {
                "mean": float(mo.mean),
                "std": float(mo.std),
                "minus3sigma": float(mo.mean - 3 * mo.std),
                "plus3sigma": float(mo.mean + 3 * mo.std),
                "first_order_mean": float(mo.value0),
                "second_order_term": float(mo.mean - mo.value0),
                "gradient": {q.path: float(g) for q, g in zip(params, mo.grad, strict=True)},
                "importance": {
                    q.path: float(v) for q, v in zip(params, mo.importance, strict=True)
                },
            }
        # P(d_rel < safe) with d and the safe distance normal (FOSM's assumption)
        from scipy.stats import norm

        od = outputs["d_rel_m"][key]
        if "analysis.safe_distance_m" in paths:
            qs = params[paths.index("analysis.safe_distance_m")]
            ms, ss = qs.nominal, qs.sigma
        else:
            ms, ss = sc.analysis.safe_distance_m, 0.0
        safe_mom = (ms, ss)
        z = (ms - od["mean"]) / np.hypot(od["std"], ss)
        p_unsafe[key] = {"p": float(norm.cdf(z)), "z": float(z)}
    # P(recontact) in FOSM's normal reading of the minimum clearance: the
    # engine flags recontact exactly when min_clearance_m <= the threshold.
    clear = uncertainty.fosm_moments(res.min_clearance_m, sigma, corr)
    thr = sc.analysis.recontact_threshold_m
    p_recontact = normal_below(thr, float(clear.mean), float(clear.std))
    p_recontact["basis"] = "normal law of the FOSM mean and std of min_clearance_m"
    grid = uncertainty.fosm_moments(res.d_rel_grid_m, sigma, corr)
    st = {
        "method": "fosm",
        "scenario": sc.name,
        "runs": len(pts),
        "failed": 0,
        "seed": None,
        "step_sigma": uncertainty.FOSM_STEP_SIGMA,
        "analysis_times_s": list(times),
        "parameters": [asdict(q) for q in params],
        "outputs": outputs,
        "p_unsafe": p_unsafe,
        "safe_distance_m": {"mean": safe_mom[0], "std": safe_mom[1]},
        "min_clearance_m": {"mean": float(clear.mean), "std": float(clear.std)},
        "p_recontact": p_recontact,
        "grid": {
            "t_s": _grid_t(sc, len(grid.mean)),
            "mean": grid.mean.tolist(),
            "std": grid.std.tolist(),
            "nominal": grid.value0.tolist(),
        },
        "points": {"inputs": pts.tolist(), "d_rel_m": res.d_rel_m.tolist()},
    }
    return st
