"""Design trade studies: FOSM or Monte Carlo at every point of a design grid.

A grid is a few scenario keys, each with a list of values (`--grid
spring.stiffness_n_m=15000,25000`); its points are their Cartesian product,
first key slowest. Each point is the scenario with those values set, as
`--set` would, so a point run alone (`sepmj fosm --set ...`) gives the same
numbers. A dispersed key moves its dispersion's nominal (and a percentage
spread with it).

A sweep directory holds `sweep_config.json` (what to run), `scenario.toml`
(the scenario copy), `points/NNN/` (per point: FOSM `stats.json`, or a whole
Monte Carlo campaign directory, resumable), and once complete `sweep.json`,
`sweep.csv` and `p_unsafe.png`. Monte Carlo points share the campaign seed,
so they see the same input draws (common random numbers): differences between
points are not blurred by sampling noise.

Per point and critical time the table gives E and E +- 3 sigma of d_rel,
P(d_rel < safe distance) and P(recontact):

* Monte Carlo: the sample proportions (failed samples excluded) with their
  Clopper-Pearson 95% intervals;
* FOSM: the normal law of the FOSM mean and sigma (d_rel against the safe
  distance; the minimum clearance against the recontact threshold). FOSM has
  no sampling interval.
"""

from __future__ import annotations

import dataclasses
import difflib
import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from sepmj.core import scenario as scn
from sepmj.core.errors import SepmjError
from sepmj.core.files import (
    SCENARIO_COPY,
    atomic_write_text,
    create_run_dir,
    read_config,
    write_config,
)
from sepmj.exec.base import make_executor
from sepmj.exec.progress import Progress
from sepmj.uq import store
from sepmj.uq.sweepmethods import METHODS

if TYPE_CHECKING:  # the engine, and so MuJoCo, loads only when a sweep runs
    from sepmj.uq.runner import OnComplete

CONFIG = "sweep_config.json"
POINTS = "points"
RESULT_JSON = "sweep.json"
RESULT_CSV = "sweep.csv"
FIGURE = "p_unsafe.png"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class Axis:
    """One grid dimension: a numeric scenario key and its values (the key's units)."""

    key: str
    values: tuple[float, ...]


@dataclass(frozen=True)
class SweepConfig:
    """What a sweep runs; enough to resume it.

    Attributes:
        method: "fosm" or "mc".
        axes: the grid, first axis slowest.
        overrides: --set overrides common to every point.
        runs, seed, chunk_size: Monte Carlo settings per point (None for FOSM).
        events: EVENTs whose probability each point reports (`sepmj.uq.sweepevents`).
    """

    method: str
    axes: tuple[Axis, ...]
    overrides: tuple[str, ...]
    runs: int | None = None
    seed: int | None = None
    chunk_size: int | None = None
    format_version: int = FORMAT_VERSION
    events: tuple[str, ...] = ()

    def points(self) -> list[tuple[float, ...]]:
        """Grid values of every point, (npoints,) tuples of len(axes)."""
        return list(itertools.product(*(a.values for a in self.axes)))

    def point_overrides(self, values: Sequence[float]) -> list[str]:
        """The --set overrides of one point (repr keeps every bit of the value)."""
        return [
            *self.overrides,
            *(f"{a.key}={v!r}" for a, v in zip(self.axes, values, strict=True)),
        ]

    def save(self, out: Path) -> None:
        write_config(out / CONFIG, asdict(self))

    @classmethod
    def load(cls, out: Path) -> SweepConfig:
        raw = read_config(out, CONFIG, "sweep", FORMAT_VERSION)
        raw["axes"] = tuple(Axis(a["key"], tuple(a["values"])) for a in raw["axes"])
        raw["overrides"] = tuple(raw["overrides"])
        raw["events"] = tuple(raw.get("events", ()))
        return cls(**raw)


# ---------------------------------------------------------------------------
# The grid


def parse_grid(items: Sequence[str], sc=None) -> tuple[Axis, ...]:
    """Parse --grid KEY=V1,V2,... items into axes.

    Args:
        items: the --grid texts.
        sc: the scenario swept; a vehicle's keys are its named paths
            (`sepmj.core.vpaths`, e.g. bodies.fairing_left.mass_kg). None or a
            paper scenario: the paper format's numeric keys.

    Raises:
        SepmjError: no grid, an unknown or non-numeric key (with a did-you-mean),
            a repeated key, or a value list that is empty, non-numeric,
            non-finite or repeats a value.
    """
    if not items:
        raise SepmjError("a sweep needs at least one --grid KEY=V1,V2,...")
    from sepmj.uq.vehicle import is_vehicle

    if is_vehicle(sc) or _vehicle_file(sc):
        from sepmj.core import vpaths

        numeric = vpaths.scalar_paths(scn.vehicle_form(sc))
    else:
        numeric = scn.scalar_paths()
    axes: list[Axis] = []
    for item in items:
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise SepmjError(f"--grid {item}: expected KEY=V1,V2,... e.g. spring.stiffness_n_m=1,2")
        if key not in numeric:
            near = difflib.get_close_matches(key, numeric, n=1)
            hint = f" (did you mean {near[0]}?)" if near else ""
            what = "a numeric scenario key"
            if is_vehicle(sc):
                what = f"a numeric key of vehicle '{sc.name}'"
            raise SepmjError(f"--grid {item}: '{key}' is not {what}{hint}")
        if any(a.key == key for a in axes):
            raise SepmjError(f"--grid {item}: '{key}' is given twice")
        words = [w.strip() for w in text.split(",")]
        if not text.strip() or any(not w for w in words):
            raise SepmjError(f"--grid {item}: needs a comma-separated list of values")
        try:
            values = tuple(float(w) for w in words)
        except ValueError:
            raise SepmjError(f"--grid {item}: values must be numbers") from None
        if not all(math.isfinite(v) for v in values):
            raise SepmjError(f"--grid {item}: values must be finite")
        if len(set(values)) != len(values):
            raise SepmjError(f"--grid {item}: a value is repeated")
        axes.append(Axis(key, values))
    return tuple(axes)


def _vehicle_file(sc) -> bool:
    """Whether sc is a vehicle in its two-stage form (`sepmj.core.twostage`):
    its keys, and a sweep's grid, are the vehicle file's."""
    return sc is not None and getattr(sc.origin, "vehicle_format", False)


def point_dir(out: Path, k: int) -> Path:
    return out / POINTS / f"{k:03d}"


def point_scenario(out: Path, cfg: SweepConfig, k: int) -> scn.Scenario:
    """The scenario of grid point k, from the sweep's copy."""
    return scn.load(out / SCENARIO_COPY, cfg.point_overrides(cfg.points()[k]))


def check_new(
    out: Path,
    scenario_path: str | None,
    cfg: SweepConfig,
) -> scn.Scenario:
    """Validate a new sweep before anything is written: every point's scenario loads.

    Returns:
        the scenario with the common overrides (no grid values).
    """
    if cfg.method not in METHODS:
        raise SepmjError(f"--method must be one of {', '.join(METHODS)}")
    if (out / CONFIG).exists():
        raise SepmjError(f"{out} already holds a sweep: use --resume {out}, or another --out")
    base = scn.load(scenario_path, cfg.overrides)
    from sepmj.uq.vehicle import is_vehicle

    if is_vehicle(base):  # each dispersion must be one the engine can vary per world
        from sepmj.sim.nbody.build import build
        from sepmj.sim.nbody.engine import check_per_world

        check_per_world([d.path for d in base.dispersions])
    else:
        from sepmj.sim.model import build
    if not base.dispersions:
        raise SepmjError("the scenario has no [[dispersions]]: nothing to disperse")
    from sepmj.uq import sweepevents

    evs = sweepevents.parse_events(cfg.events, base)
    if cfg.method == "fosm":
        for ev in evs:
            if ev.quantity.name == "min_clearance_after_stroke":
                raise SepmjError(f"--event {ev.text}: FOSM gives no moments of it; use --method mc")
    if cfg.method == "mc" and (cfg.runs < 1 or cfg.chunk_size < 1):
        raise SepmjError("--runs and --chunk-size must be >= 1")
    fixed = {d.path for d in base.dispersions if d.nominal is not None}
    if _vehicle_file(base):  # the grid is in the vehicle's paths
        from sepmj.core import twostage

        fixed = {twostage.vehicle_path(p, scn.vehicle_form(base)) for p in fixed}
    for a in cfg.axes:
        if a.key in fixed:
            raise SepmjError(
                f"--grid {a.key}: that key is dispersed with an explicit nominal, which "
                "overrides the grid value in every run; remove the nominal to sweep it"
            )
    for values in cfg.points():
        ov = cfg.point_overrides(values)
        try:
            # the model has every element the engine needs, each CG lies in its body
            point = scn.load(scenario_path, ov)
            if type(point) is not type(base):  # one engine flies every point
                from sepmj.core import twostage

                def engine(sc) -> str:
                    return "general" if is_vehicle(sc) else "two-stage"

                why = twostage.lower(point if is_vehicle(point) else base)
                raise SepmjError(
                    f"this point is flown by the {engine(point)} engine and the base scenario "
                    f"by the {engine(base)} one ({why}); sweep on one engine: "
                    "--set integration.engine=general"
                )
            build(point)
        except SepmjError as e:
            where = ", ".join(f"{a.key}={v:g}" for a, v in zip(cfg.axes, values, strict=True))
            raise SepmjError(f"grid point {where}: {e}") from None
    return base


def prepare(out: Path, scenario_path: str | None, cfg: SweepConfig) -> SweepConfig:
    """Validate, then create the sweep directory (and each MC point's campaign)."""
    base = check_new(out, scenario_path, cfg)
    src, ov = scn.copy_inputs(scenario_path, base, cfg.overrides)
    cfg = dataclasses.replace(cfg, overrides=ov)
    create_run_dir(out, "sweep", POINTS, src, cfg.save)
    if cfg.method == "mc":
        for k, values in enumerate(cfg.points()):
            store.prepare(
                point_dir(out, k),
                str(out / SCENARIO_COPY),
                cfg.point_overrides(values),
                "mc",
                cfg.runs,
                cfg.seed,
                cfg.chunk_size,
            )
    return cfg


# ---------------------------------------------------------------------------
# Running


def run(
    out: Path,
    *,
    client=None,
    threads: int = 0,
    progress: bool = True,
    on_complete: OnComplete | None = None,
) -> list[dict]:
    """Run (or resume) every point of the sweep in `out`, on one executor.

    Args:
        out: a directory made by `prepare`.
        client: a `distributed.Client`: FOSM points run as one task each, Monte
            Carlo chunks of all points are spread over the cluster together.
        threads: in-process parallelism, as `sepmj fosm` / `sepmj mc --threads`.
        progress: draw progress on stderr.
        on_complete: for Monte Carlo points, called as each point's campaign
            completes (its figures).

    Returns:
        each point's stats.json content, or {"error": reason} for a FOSM point
        that diverged, in grid order.
    """
    from sepmj.uq import runner

    cfg = SweepConfig.load(out)
    n = len(cfg.points())
    if cfg.method == "fosm":
        _run_fosm_points(out, cfg, client, threads, progress)
    else:
        dirs = [point_dir(out, k) for k in range(n)]
        dirs = [d for d in dirs if not (d / store.STATS).exists()]
        todo = sum(len(store.plan(d).todo) for d in dirs)
        with make_executor(client=client, threads=threads, tasks=todo) as ex:
            runner.run_campaigns(dirs, ex, progress=progress, on_complete=on_complete)
    return [_point_stats(point_dir(out, k)) for k in range(n)]


def _point_stats(d: Path) -> dict:
    for name in ("stats.json", "failed.json"):
        if (d / name).exists():
            return json.loads((d / name).read_text())
    raise SepmjError(f"sweep point {d} has no result (use --resume)")


def _save_fosm_point(d: Path, st: dict | None, error: str | None) -> None:
    d.mkdir(parents=True, exist_ok=True)
    if st is not None:
        atomic_write_text(d / "stats.json", json.dumps(st, indent=2) + "\n")
    else:
        atomic_write_text(d / "failed.json", json.dumps({"error": error}, indent=2) + "\n")


def _run_fosm_points(out: Path, cfg: SweepConfig, client, threads: int, progress: bool) -> None:
    """One task per FOSM point: in process on a batch of `threads` threads, or
    one single-threaded task per point on the cluster."""
    n = len(cfg.points())
    todo = [
        k
        for k in range(n)
        if not any((point_dir(out, k) / f).exists() for f in ("stats.json", "failed.json"))
    ]
    nthread = threads if client is None else 1
    bar = Progress(n, n - len(todo), enabled=progress, label="sweep")

    def on_done(k: int, f) -> None:
        try:
            st, err = f.result(), None
        except TablesOutsideGrid:  # --strict-tables: an error, not a result
            raise
        except SepmjError as e:  # a diverged FOSM point is a result of the study
            st, err = None, str(e)
        _save_fosm_point(point_dir(out, k), st, err)
        bar.add(1)

    from sepmj.sim.tablerange import TablesOutsideGrid
    from sepmj.uq import runner
    from sepmj.uq.fosm import fosm_task

    tasks = ((k, fosm_task, (point_scenario(out, cfg, k), nthread)) for k in todo)
    try:
        with make_executor(client=client, threads=1) as ex:
            runner.run_tasks(ex, tasks, on_done)
    finally:
        bar.close()
