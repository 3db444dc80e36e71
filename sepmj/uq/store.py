"""The campaign directory: what to run, the finished chunks, resume.

A campaign directory holds `campaign.json` (what to run), `scenario.toml` (a
copy of the scenario), `chunks/` (one .npz per finished chunk, written
atomically), and once complete `samples.npz` (every column, exact float64),
`samples.csv` (the same table, readable), `stats.json` and figures. An
interrupted campaign resumes from its finished chunks: none is redone or lost.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sepmj.core import scenario as scn
from sepmj.core.errors import SepmjError
from sepmj.core.files import SCENARIO_COPY, atomic_savez, create_run_dir, read_config, write_config
from sepmj.core.schema import Scenario
from sepmj.uq import stopping, uncertainty, vehicle

CONFIG = "campaign.json"
CHUNKS = "chunks"
SAMPLES_NPZ = "samples.npz"
SAMPLES_CSV = "samples.csv"
STATS = "stats.json"
STOP = "stop.json"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class CampaignConfig:
    """What a campaign runs; enough to resume it or replay any sample.

    Attributes:
        runs: the number of samples, or with `until` the cap.
        until: sequential-stopping targets (`sepmj.uq.stopping`), as given.
        min_runs: with `until`, the first check point.
        sampler: "random", "sobol" or "lhs" (`sepmj.uq.samplers`).
        replicates: R independent randomized-QMC replicates (sobol, lhs).
    """

    method: str
    runs: int
    seed: int
    chunk_size: int
    overrides: tuple[str, ...]
    format_version: int = FORMAT_VERSION
    until: tuple[str, ...] = ()
    min_runs: int | None = None
    sampler: str = "random"
    replicates: int | None = None

    def design(self):
        """The `mc.Design` its chunks draw their inputs with."""
        from sepmj.uq.mc import Design

        return Design(self.sampler, self.replicates, self.runs)

    def save(self, out: Path) -> None:
        write_config(out / CONFIG, asdict(self))

    @classmethod
    def load(cls, out: Path) -> CampaignConfig:
        raw = read_config(out, CONFIG, "campaign", FORMAT_VERSION)
        raw["overrides"] = tuple(raw["overrides"])
        raw["until"] = tuple(raw.get("until", ()))
        return cls(**raw)


def campaign_scenario(out: Path, cfg: CampaignConfig) -> Scenario:
    """The campaign's scenario, from its copy and recorded overrides."""
    return scn.load(out / SCENARIO_COPY, cfg.overrides)


def check_new(
    out: Path,
    sc: Scenario,
    runs: int,
    chunk_size: int,
    until: tuple[str, ...] = (),
    min_runs: int | None = None,
    sampler: str = "random",
    replicates: int | None = None,
) -> None:
    """The checks `prepare` makes before writing anything, for callers that
    must fail early (before connecting to a cluster)."""
    if vehicle.is_vehicle(sc):
        from sepmj.sim.nbody.build import build
        from sepmj.sim.nbody.engine import check_per_world

        check_per_world([d.path for d in sc.dispersions])  # before anything is written
    else:
        from sepmj.sim.model import build

    build(sc)  # the MJCF has every element the engine needs, each CG lies in its stage
    if not sc.dispersions:
        raise SepmjError("the scenario has no [[dispersions]]: nothing to disperse")
    if runs < 1 or chunk_size < 1:
        raise SepmjError("--runs and --chunk-size must be >= 1")
    if min_runs is not None and not until:
        raise SepmjError("--min-runs applies to --until only")
    if min_runs is not None and min_runs < 1:
        raise SepmjError("--min-runs must be >= 1")
    for text in until:
        stopping.parse_target(text, tuple(sc.analysis.times_after_release_s), sc)
    check_design(runs, sampler, replicates, bool(until))
    if (out / CONFIG).exists():
        raise SepmjError(f"{out} already holds a campaign: use --resume {out}, or another --out")


def check_design(runs: int, sampler: str, replicates: int | None, until: bool) -> None:
    """A sampler and replicate count a campaign of `runs` samples can use."""
    from sepmj.uq.samplers import SAMPLERS

    if sampler not in SAMPLERS:
        raise SepmjError(f"--sampler {sampler}: choose one of {', '.join(SAMPLERS)}")
    if sampler == "random":
        if replicates is not None:
            raise SepmjError("--replicates applies to --sampler sobol or lhs only")
        return
    if replicates is None or replicates < 2:
        raise SepmjError(
            f"--sampler {sampler} needs --replicates R >= 2: its confidence intervals come "
            "from R independent scramblings"
        )
    if runs % replicates:
        raise SepmjError(
            f"--runs {runs} must be a multiple of --replicates {replicates} (equal replicates)"
        )
    if sampler == "lhs" and until:
        raise SepmjError(
            "--until needs a design that can grow: a Latin hypercube has a fixed size; "
            "use --sampler sobol or random"
        )


def prepare(
    out: Path,
    scenario_path: str | None,
    overrides: list[str],
    method: str,
    runs: int,
    seed: int,
    chunk_size: int,
    *,
    until: tuple[str, ...] = (),
    min_runs: int | None = None,
    sampler: str = "random",
    replicates: int | None = None,
) -> tuple[Scenario, CampaignConfig]:
    """Validate inputs, then create the campaign directory. Nothing is written on error.

    Args:
        until: sequential-stopping targets (`sepmj.uq.stopping`); runs is then the cap.
        min_runs: the first check point (default `stopping.DEFAULT_MIN_RUNS`).
        sampler, replicates: the design of the inputs (`check_design`).
    """
    sc = scn.load(scenario_path, overrides)
    check_new(out, sc, runs, chunk_size, tuple(until), min_runs, sampler, replicates)
    src, ov = scn.copy_inputs(scenario_path, sc, overrides)
    if until and min_runs is None:
        min_runs = stopping.DEFAULT_MIN_RUNS
    cfg = CampaignConfig(
        method,
        runs,
        seed,
        chunk_size,
        ov,
        until=tuple(until),
        min_runs=min_runs,
        sampler=sampler,
        replicates=replicates,
    )
    create_run_dir(out, "campaign", CHUNKS, src, cfg.save)
    return sc, cfg


def chunk_path(out: Path, start: int, stop: int) -> Path:
    return out / CHUNKS / f"{start:08d}-{stop:08d}.npz"


def chunk_ranges(runs: int, chunk_size: int) -> list[tuple[int, int]]:
    return [(s, min(s + chunk_size, runs)) for s in range(0, runs, chunk_size)]


def save_chunk(out: Path, start: int, stop_: int, arrays: dict[str, np.ndarray]) -> Path:
    """Checkpoint a computed chunk atomically into the campaign directory."""
    idx = np.asarray(arrays.get("index"))
    if idx.shape != (stop_ - start,) or not np.array_equal(idx, np.arange(start, stop_)):
        raise SepmjError(f"chunk [{start}, {stop_}) came back with the wrong samples")
    path = chunk_path(out, start, stop_)
    atomic_savez(path, **arrays)
    return path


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
    todo = [r for r in chunk_ranges(cfg.runs, cfg.chunk_size) if not chunk_path(out, *r).exists()]
    if (out / STOP).exists():
        todo = []
    done_samples = cfg.runs - sum(b - a for a, b in todo)
    if vehicle.is_vehicle(sc):
        nsteps = vehicle.nsteps(sc)
    else:
        nsteps = int(
            np.ceil(
                (sc.clamp.release_time_s + sc.analysis.end_after_release_s)
                / sc.integration.timestep_s
                - 1e-9
            )
        )
    todo = todo[:max_chunks] if max_chunks is not None else todo
    return Plan(out, cfg, sc, uncertainty.resolve(sc), todo, done_samples, nsteps)


def runs_used(out: Path, cfg: CampaignConfig) -> int:
    """The campaign's sample count: where sequential stopping stopped, else runs."""
    if (out / STOP).exists():
        return int(json.loads((out / STOP).read_text())["runs_used"])
    return cfg.runs


def load_samples(out: Path, n: int | None = None) -> dict[str, np.ndarray]:
    """The samples table of the first n samples (default: the campaign's), from its chunks."""
    cfg = CampaignConfig.load(out)
    n = runs_used(out, cfg) if n is None else n
    parts = []
    for a, b in chunk_ranges(cfg.runs, cfg.chunk_size):
        if a >= n:
            break
        p = chunk_path(out, a, b)
        if not p.exists():
            raise SepmjError(f"campaign {out} is incomplete: chunk {(a, b)} missing (use --resume)")
        with np.load(p) as z:
            parts.append({k: z[k][: n - a] for k in z.files})
    # a campaign begun before a column existed has it in its newer chunks only:
    # the table keeps the columns every chunk has
    keys = [k for k in parts[0] if all(k in p for p in parts)]
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def is_complete(out: Path, cfg: CampaignConfig) -> bool:
    """Whether the campaign is done: stopped by its targets, or every chunk on disk."""
    if (out / STOP).exists():
        return True
    return all(chunk_path(out, *r).exists() for r in chunk_ranges(cfg.runs, cfg.chunk_size))
