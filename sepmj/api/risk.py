"""The studies of the Python API that ask how likely and why: `reliability`
(FORM, SORM, importance sampling, subset simulation, NAIS) and `sensitivity`
(Sobol' indices).

Each runs what its command runs (`sepmj reliability`, `sepmj sensitivity`; the
commands call these functions) and returns a frozen result whose JSON document
(reliability.json, sensitivity.json) is one attribute, and whose tables and
statistics are others.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sepmj.api.defaults import DEFAULT_IS_RUNS, RARE
from sepmj.api.scenarios import resolve_scenario
from sepmj.api.studies import ScenarioArg, quiet_mujoco
from sepmj.core.errors import SepmjError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from sepmj.uq.reliability.rare import RareOptions


@dataclass(frozen=True)
class ReliabilityResult:
    """P(event) by FORM, SORM, importance sampling, subset simulation or NAIS
    (`sepmj reliability`).

    Attributes:
        data: the reliability.json document (without "overrides", which the
            command adds beside its scenario copy).
        event: the event, as given.
        method: the method, as given.
        p: the probability estimate (IS, subset, NAIS; FORM's Phi(-beta) for
            form and sorm).
        ci95: (lo, hi) its 95% interval, or None (form, sorm).
        cov: the estimate's coefficient of variation, or None.
        beta: FORM's reliability index, or None (subset, nais).
        design_point: parameter path -> value at the most probable failure, in
            the path's units; empty for subset and nais.
        importance: parameter path -> alpha^2 at the design point; empty for
            subset and nais.
        runs: worlds run.
        failed: the worlds that diverged.
    """

    data: dict[str, Any]
    event: str
    method: str
    p: float | None
    ci95: tuple[float, float] | None
    cov: float | None
    beta: float | None
    design_point: dict[str, float]
    importance: dict[str, float]
    runs: int
    failed: int


def rare_options(
    method: str,
    *,
    runs: int | None,
    level_probability: float | None,
    runs_per_level: int | None,
    seed: int,
    distributed: bool,
) -> RareOptions | None:
    """The subset/NAIS options (a `rare.RareOptions`), or None for FORM, SORM and IS.

    Raises:
        SepmjError: an option the method does not use, or values that estimate
            nothing (the messages name the command's options, which are the
            keyword arguments of `reliability` with "--" and "-" for "_").
    """
    from sepmj.uq.reliability import rare

    if seed < 0:
        raise SepmjError(f"--seed must be >= 0, got {seed}")
    if method in RARE:
        if runs is not None:
            raise SepmjError(
                f"--runs is the importance-sampling world count of FORM + IS (a design-point "
                f"method for smooth events); --method {method} takes its budget from "
                "--runs-per-level (worlds per level) and stops when it reaches the event"
            )
        opts = rare.RareOptions(
            level_probability=rare.DEFAULT_LEVEL_PROBABILITY
            if level_probability is None
            else level_probability,
            runs_per_level=runs_per_level,
        )
        rare.check_options(method, opts)
        return opts
    if method in ("form", "sorm") and runs is not None:
        raise SepmjError(
            f"--runs: --method {method} samples nothing (its batches are fixed by the "
            "design-point search); it sets the importance sampling of --method is"
        )
    given = [
        f for f, v in (("--level-probability", level_probability),
                       ("--runs-per-level", runs_per_level)) if v is not None
    ]  # fmt: skip
    if given:
        raise SepmjError(
            f"{' and '.join(given)} set the levels of --method subset or nais; --method "
            f"{method} searches a design point and uses none"
        )
    if distributed:
        raise SepmjError(
            f"--method {method} runs its FORM batches in process; --scheduler and "
            "--workers run the batches of --method subset or nais"
        )
    return None


def reliability(
    scenario: ScenarioArg,
    event: str,
    *,
    method: str = "is",
    runs: int | None = None,
    seed: int = 0,
    level_probability: float | None = None,
    runs_per_level: int | None = None,
    threads: int = 0,
    client: Any = None,
) -> ReliabilityResult:
    """The probability of a failure event over the [[dispersions]] (`sepmj reliability`).

    Args:
        scenario: a scenario object (validated as `--set` would be: `check`),
            or a packaged name or file (None: "paper").
        event: EVENT, e.g. "d_rel@3<safe", "clearance@0.6<0.5",
            "min_clearance@0.1..3<0.05", "recontact"; on a vehicle, a pair's:
            "payload-fairing_left:recontact", "any:recontact".
        method: "form", "sorm", "is" (FORM then importance sampling), "subset"
            (subset simulation) or "nais" (the last two through OpenTURNS).
        runs: importance-sampling worlds ("is" only; default 2000).
        seed: importance-sampling seed, or the OpenTURNS seed (>= 0).
        level_probability: the conditional probability of each level of
            subset and NAIS (default 0.1).
        runs_per_level: worlds per level of subset and NAIS (default 2000
            for subset, 1000 for nais).
        threads: batch threads (0: all CPUs).
        client: a `distributed.Client` for subset and nais batches.

    Returns:
        A `ReliabilityResult`.

    Raises:
        SepmjError: bad input (the message `sepmj reliability` prints).
    """
    from sepmj.uq.reliability import study

    opts = rare_options(
        method, runs=runs, level_probability=level_probability,
        runs_per_level=runs_per_level, seed=seed, distributed=client is not None,
    )  # fmt: skip
    sc = resolve_scenario(scenario)
    quiet_mujoco()
    res = study.run_reliability(
        sc,
        event,
        method=method,
        runs=DEFAULT_IS_RUNS if runs is None else runs,
        seed=seed,
        nthread=threads,
        rare_options=opts,
        client=client,
    )
    ci = res.get("ci95")
    return ReliabilityResult(
        data=res,
        event=event,
        method=method,
        p=res.get("p"),
        ci95=None if ci is None else (float(ci[0]), float(ci[1])),
        cov=res.get("cov"),
        beta=res.get("beta"),
        design_point=dict(res.get("design_point") or {}),
        importance=dict(res.get("importance") or {}),
        runs=int(res["runs"]),
        failed=int(res["failed"]),
    )


@dataclass(frozen=True)
class SensitivityResult:
    """Sobol' indices beside FOSM importance (`sepmj sensitivity`).

    Attributes:
        data: the sensitivity.json document.
        parameters: (P,) the dispersed parameters' dotted paths.
        outputs: the quantities analysed, e.g. "d_rel@0.6".
        first_order: output -> parameter -> S1, the first-order index (a share
            of the output's variance, about 0..1).
        total_order: output -> parameter -> ST, the total index.
        first_order_ci95: output -> parameter -> (lo, hi), S1's bootstrap 95%
            interval.
        total_order_ci95: output -> parameter -> (lo, hi), ST's bootstrap 95%
            interval.
        fosm_importance: output -> parameter -> FOSM's alpha^2, where FOSM has
            the output (else the output is absent).
        runs: worlds run.
        n_base: the base size n of the n (P + 2) design.
    """

    data: dict[str, Any]
    parameters: tuple[str, ...]
    outputs: tuple[str, ...]
    first_order: dict[str, dict[str, float]]
    total_order: dict[str, dict[str, float]]
    first_order_ci95: dict[str, dict[str, tuple[float, float]]]
    total_order_ci95: dict[str, dict[str, tuple[float, float]]]
    fosm_importance: dict[str, dict[str, float]]
    runs: int
    n_base: int

    def plot(self, path: str | Path | None = None) -> Figure:
        """S1 and ST of each parameter, one panel per output; the Figure."""
        from sepmj.views import notebook

        return notebook.sobol_bars(
            list(self.parameters), self.first_order, self.total_order,
            title=f"Sobol' indices of {self.data['scenario']}", path=path,
        )  # fmt: skip


def sensitivity(
    scenario: ScenarioArg = None,
    runs: int = 2048,
    *,
    seed: int = 0,
    outputs: Sequence[str] = (),
    threads: int = 0,
) -> SensitivityResult:
    """First-order and total Sobol' indices with bootstrap 95% intervals, beside
    FOSM's importance factors (`sepmj sensitivity`).

    Args:
        scenario: a scenario object (validated as `--set` would be: `check`),
            or a packaged name or file (None: "paper").
        runs: world budget: the base size is the largest power of 2 n with
            n (P + 2) <= runs (FOSM's 2P + 1 worlds come on top).
        seed: design and bootstrap seed.
        outputs: quantities, e.g. ["d_rel@3", "clearance@0.6"] (default: d_rel
            at every analysis time and the minimum clearance after the stroke;
            on a vehicle each pair's min_clearance).
        threads: batch threads (0: all CPUs).

    Returns:
        A `SensitivityResult`.
    """
    from sepmj.uq import sensitivity as sobol

    sc = resolve_scenario(scenario)
    quiet_mujoco()
    res = sobol.run_sensitivity(sc, runs=runs, seed=seed, nthread=threads, outputs=tuple(outputs))
    outs = res["outputs"]

    def ci(key: str) -> dict[str, dict[str, tuple[float, float]]]:
        return {
            o: {p: (float(v[0]), float(v[1])) for p, v in e[key].items()} for o, e in outs.items()
        }

    return SensitivityResult(
        data=res,
        parameters=tuple(res["parameters"]),
        outputs=tuple(outs),
        first_order={o: dict(e["first_order"]) for o, e in outs.items()},
        total_order={o: dict(e["total_order"]) for o, e in outs.items()},
        first_order_ci95=ci("first_order_ci95"),
        total_order_ci95=ci("total_order_ci95"),
        fosm_importance={
            o: dict(e["fosm_importance"]) for o, e in outs.items() if e["fosm_importance"]
        },
        runs=int(res["runs"]),
        n_base=int(res["n_base"]),
    )
