"""The studies of the Python API: `fosm` and `monte_carlo` (`reliability` and
`sensitivity` are in `sepmj.api.risk`).

Each runs what its command runs (`sepmj fosm`, `mc`, `reliability`,
`sensitivity`; the commands call these functions) and returns a frozen result
whose JSON document (stats.json, reliability.json, sensitivity.json: the file
the command writes) is one attribute, and whose tables and statistics are
others, as numpy arrays and plain dicts.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sepmj.api.defaults import DEFAULT_REPLICATES
from sepmj.api.scenarios import AnyScenario, resolve_scenario, source
from sepmj.core.errors import SepmjError

if TYPE_CHECKING:
    from matplotlib.figure import Figure


ScenarioArg = AnyScenario | str | Path | None


def quiet_mujoco() -> None:
    """MuJoCo's warnings are counted per world and reported in the results, as
    on the command line: off the console, and no MUJOCO_LOG.TXT in the cwd."""
    from sepmj.sim.mjlog import quiet_mujoco as quiet

    quiet()


def stats_table(stats: dict) -> dict[str, np.ndarray]:
    """The "outputs" of a stats.json (FOSM or Monte Carlo) as columns, one row
    per output and analysis time: output (str), t_s (s), mean, std,
    minus3sigma, plus3sigma (in the output's unit: its name's suffix, e.g. m)."""
    rows = [
        (name, float(t), o) for name, per_t in stats["outputs"].items() for t, o in per_t.items()
    ]
    cols: dict[str, np.ndarray] = {
        "output": np.array([r[0] for r in rows], dtype=str),
        "t_s": np.array([r[1] for r in rows], dtype=float),
    }
    for k in ("mean", "std", "minus3sigma", "plus3sigma"):
        cols[k] = np.array([np.nan if r[2][k] is None else r[2][k] for r in rows], dtype=float)
    return cols


def _p_unsafe(stats: dict) -> dict[float, float | None]:
    return {float(t): p.get("p") for t, p in stats.get("p_unsafe", {}).items()}


@dataclass(frozen=True)
class FosmResult:
    """First-order second-moment statistics (`sepmj fosm`, paper Eq. 7.1).

    Attributes:
        stats: the stats.json document.
        parameters: (P,) the dispersed parameters' dotted paths.
        table: columns of E, sigma and E +- 3 sigma per output and analysis
            time (`stats_table`): output, t_s, mean, std, minus3sigma, plus3sigma.
        importance: output -> analysis time (s) -> parameter path -> alpha^2,
            the share of the output's first-order variance.
        p_unsafe: analysis time, s -> P(d_rel < safe distance), normal approximation.
    """

    stats: dict[str, Any]
    parameters: tuple[str, ...]
    table: dict[str, np.ndarray]
    importance: dict[str, dict[float, dict[str, float]]]
    p_unsafe: dict[float, float | None]

    def plot(self, path: str | Path | None = None) -> Figure:
        """E and E +- 3 sigma of each output at the analysis times; the Figure."""
        from sepmj.views import notebook

        return notebook.stats_figure(
            self.table, title=f"FOSM of {self.stats['scenario']}", path=path
        )


def fosm(scenario: ScenarioArg = None, *, threads: int = 0) -> FosmResult:
    """FOSM of the scenario's [[dispersions]] in 2P + 1 runs (`sepmj fosm`).

    Args:
        scenario: a scenario object (validated as `--set` would be: `check`),
            or a packaged name or file (None: "paper").
        threads: batch threads (0: all CPUs); results do not depend on it.

    Returns:
        A `FosmResult`.

    Raises:
        SepmjError: bad input, e.g. a scenario without [[dispersions]].
    """
    from sepmj.uq import fosm as fosm_method

    sc = resolve_scenario(scenario)
    quiet_mujoco()
    st = fosm_method.run_fosm(sc, nthread=threads)
    importance = {
        name: {float(t): dict(o.get("importance") or {}) for t, o in per_t.items()}
        for name, per_t in st["outputs"].items()
    }
    return FosmResult(
        stats=st,
        parameters=tuple(p["path"] for p in st["parameters"]),
        table=stats_table(st),
        importance=importance,
        p_unsafe=_p_unsafe(st),
    )


@dataclass(frozen=True)
class MonteCarloResult:
    """A Monte Carlo campaign (`sepmj mc`).

    Attributes:
        stats: the stats.json document.
        parameters: (P,) the dispersed parameters' dotted paths.
        inputs: (N, P) each sample's parameter values, in their paths' units.
        samples: the samples table (samples.npz): column -> (N, ...) array, e.g.
            "d_rel_m" (N, A) at the analysis times, m; "failed" (N,).
        table: E, sigma and E +- 3 sigma per output and analysis time
            (`stats_table`).
        p_unsafe: analysis time, s -> P(d_rel < safe distance).
        out: the campaign directory, or None when it was a temporary one.
    """

    stats: dict[str, Any]
    parameters: tuple[str, ...]
    inputs: np.ndarray
    samples: dict[str, np.ndarray] = field(repr=False)
    table: dict[str, np.ndarray]
    p_unsafe: dict[float, float | None]
    out: Path | None

    def plot(self, path: str | Path | None = None) -> Figure:
        """E and E +- 3 sigma of each output at the analysis times; the Figure."""
        from sepmj.views import notebook

        return notebook.stats_figure(
            self.table, title=f"Monte Carlo of {self.stats['scenario']}", path=path
        )


def monte_carlo(
    scenario: ScenarioArg = None,
    runs: int | None = None,
    *,
    seed: int | None = None,
    chunk_size: int | None = None,
    sampler: str = "random",
    replicates: int | None = None,
    until: Sequence[str] = (),
    min_runs: int | None = None,
    out: str | Path | None = None,
    threads: int = 0,
    progress: bool = False,
    client: Any = None,
    on_complete: Callable | None = None,
) -> MonteCarloResult:
    """A Monte Carlo campaign of the scenario's [[dispersions]] (`sepmj mc`).

    Sample i is seeded by (seed, i): the results do not depend on threads,
    chunk size or cluster.

    Args:
        scenario: a scenario object (validated as `--set` would be: `check`),
            or a packaged name or file (None: "paper"). A scenario object must
            come from a file (`load`), which the campaign keeps a copy of.
        runs: samples, or with `until` the most to run (default: the
            scenario's uncertainty.mc_runs).
        seed: the campaign seed (default: the scenario's uncertainty.seed).
        chunk_size: samples per chunk (default: the scenario's
            uncertainty.chunk_size).
        sampler: "random", "sobol" or "lhs".
        replicates: the independent scramblings of sobol and lhs (default 16).
        until: sequential-stopping targets, e.g. ["mean:d_rel@3=1%"].
        min_runs: with `until`, the first look (default 1000).
        out: the campaign directory (resumable with `sepmj mc --resume`); None:
            a temporary directory, removed once the result is read.
        threads: local worker processes (0: one per CPU, 1: in this process).
        progress: draw a progress bar on stderr.
        client: a `distributed.Client` to run the chunks on instead.
        on_complete: called once the campaign completes (the command's figures).

    Returns:
        A `MonteCarloResult`.

    Raises:
        SepmjError: bad input (the message `sepmj mc` prints for it).
    """
    from sepmj.uq import store

    sc = resolve_scenario(scenario)
    temporary = out is None
    d = Path(tempfile.mkdtemp(prefix="sepmj-mc-")) if temporary else Path(out)
    try:
        run_campaign(
            sc, d, runs=runs, seed=seed, chunk_size=chunk_size, sampler=sampler,
            replicates=replicates, until=until, min_runs=min_runs, threads=threads,
            progress=progress, client=client, on_complete=on_complete,
        )  # fmt: skip
        st = json.loads((d / store.STATS).read_text())
        with np.load(d / store.SAMPLES_NPZ) as z:
            samples = {k: z[k] for k in z.files}
    except SepmjError as e:
        bare = without_resume_hint(str(e), d) if temporary else str(e)
        if bare == str(e):
            raise
        raise SepmjError(bare) from e.__cause__
    finally:
        if temporary:
            shutil.rmtree(d, ignore_errors=True)
    params = tuple(str(p) for p in samples.pop("input_paths"))
    return MonteCarloResult(
        stats=st,
        parameters=params,
        inputs=samples["inputs"],
        samples=samples,
        table=stats_table(st),
        p_unsafe=_p_unsafe(st),
        out=None if temporary else d,
    )


def without_resume_hint(message: str, out: Path) -> str:
    """message without its advice to resume `out` (`sepmj mc --resume OUT`), for a
    campaign in a temporary directory, which is removed: it says how to keep one
    instead (message itself when it gives no such advice)."""
    import re

    advice = r"[;,:]?\s*(finished chunks are kept|resume it):\s*sepmj mc --resume "
    bare = re.sub(advice + re.escape(str(out)), "", message)
    if bare == message:  # no such advice
        return message
    return (
        f"{bare}; the campaign ran in a temporary directory, now removed (pass out=DIR "
        "to keep its finished chunks and resume it with `sepmj mc --resume DIR`)"
    )


def run_campaign(
    sc: AnyScenario,
    out: Path,
    *,
    runs: int | None = None,
    seed: int | None = None,
    chunk_size: int | None = None,
    sampler: str = "random",
    replicates: int | None = None,
    until: Sequence[str] = (),
    min_runs: int | None = None,
    threads: int = 0,
    progress: bool = False,
    client: Any = None,
    on_complete: Callable | None = None,
) -> None:
    """`monte_carlo` of a validated scenario into the campaign directory out,
    without reading its results back (what `sepmj mc` runs); the arguments
    are `monte_carlo`'s."""
    from sepmj.uq import runner, store

    quiet_mujoco()
    path, sets = source(sc)
    u = sc.uncertainty
    runs = u.mc_runs if runs is None else runs
    seed = u.seed if seed is None else seed
    chunk = u.chunk_size if chunk_size is None else chunk_size
    if sampler != "random" and replicates is None:
        replicates = DEFAULT_REPLICATES
    store.prepare(
        out, path, list(sets), "mc", runs, seed, chunk,
        until=tuple(until), min_runs=min_runs, sampler=sampler, replicates=replicates,
    )  # fmt: skip
    complete = runner.run_mc(
        out, threads=threads, progress=progress, client=client, on_complete=on_complete
    )
    if not complete:  # every chunk was handed out, so this is a defect, said plainly
        raise SepmjError(f"campaign {out} ended incomplete; resume it: sepmj mc --resume {out}")
