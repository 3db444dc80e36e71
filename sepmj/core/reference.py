"""A scenario's optional `[reference]`: published results to set its own beside.

Only a scenario that declares reference values gets reference rows in
`sepmj compare`'s report and reference captions on its figures; any other gets
the same report under its own name. The packaged paper case declares the seed
paper's Tables 3, 4 and 5 and its figure numbers (`sepmj/scenarios/paper.toml`).

Reference values are data for the report, never inputs to a run: they are not
numeric scenario parameters (`schema.scalar_paths` does not reach them), so they
cannot be dispersed or swept and cannot change a result.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

Table1 = tuple[float, ...]  # as in sepmj.core.schema


def positive(**kw: Any) -> Any:
    """A float field that must be > 0 (checked at load as the schema's are)."""
    return field(metadata={"check": "positive"}, **kw)


# Outputs a reference value may be given for (the keys of stats.json "outputs").
REFERENCE_OUTPUTS = ("d_rel_m", "rel_x_m", "rel_y_m", "rel_z_m")
REFERENCE_METHODS = ("fosm", "mc", "")


@dataclass(frozen=True, kw_only=True)
class RefValue:
    """One published E - 3 sigma / E / E + 3 sigma of an output at an analysis time.

    Attributes:
        output: "d_rel_m" or a relative-position component "rel_x_m" (y, z), m.
        time_after_release_s: the analysis time it is given at, s after clamp
            release (one of analysis.times_after_release_s).
        method: "fosm" or "mc" for a method's result, "" for a value the source
            gives without saying which (the paper's Table 3).
        values: (E - 3 sigma, E, E + 3 sigma), m.
        table: where in the source, e.g. "Table 4".
        event: what happens at that time, e.g. "parachute inflation".
    """

    output: str
    time_after_release_s: float = positive()
    method: str = ""
    values: Table1 = ()
    table: str = ""
    event: str = ""


@dataclass(frozen=True, kw_only=True)
class RefAgreement:
    """How far apart the source's two methods were at an analysis time.

    Attributes:
        time_after_release_s: s after clamp release.
        mean_pct, std_pct: |FOSM - MC| of the mean and of sigma, % of MC.
    """

    time_after_release_s: float = positive()
    mean_pct: float
    std_pct: float


@dataclass(frozen=True, kw_only=True)
class RefFigures:
    """The source's figure each of the Monte Carlo figures is the analogue of
    ("" where none): captions say "(<label> <figure>)".

    Attributes:
        convergence: the source's figure of Monte Carlo convergence (e.g. "Fig. 3").
        histograms: the source's figure of the d_rel histograms.
        payload_drag: the source's figure of the payload drag's distribution.
    """

    convergence: str = ""
    histograms: str = ""
    payload_drag: str = ""


@dataclass(frozen=True, kw_only=True)
class Reference:
    """Published results for this scenario.

    Attributes:
        label: the short name the report's columns use, e.g. "paper".
        source: the full citation.
        values, agreement, figures: see `RefValue`, `RefAgreement`, `RefFigures`.
    """

    label: str
    source: str
    values: tuple[RefValue, ...] = ()
    agreement: tuple[RefAgreement, ...] = ()
    figures: RefFigures = field(default_factory=RefFigures)
