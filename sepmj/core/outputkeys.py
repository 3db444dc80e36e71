# ruff: noqa: E501  (a table of descriptions: one entry a line reads best)
"""The pieces of the output reference (`sepmj.core.outputdoc`): an output file's
entry, and the blocks of keys several files share.

A key is a dotted path into a JSON file (`[]`: each element of a list of
objects) or a CSV column. `<name>` stands for one or more path segments whose
names vary: an analysis time, a table axis, a dispersed parameter's path, a
quantity. tests/test_docs_commands.py runs the tutorial and the how-to guides and
fails when a file they write, or a key in it, matches no entry here.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class OutputFile:
    """One output file.

    Attributes:
        file: its name, or its path's tail with `<name>` parts (chunks/<range>.npz).
        by: the commands that write it.
        what: what it holds.
        keys: each key (or column) pattern and its meaning.
    """

    file: str
    by: str
    what: str
    keys: dict[str, str] = field(default_factory=dict)


def _stat_block(prefix: str, what: str) -> dict[str, str]:
    """The keys of one Monte Carlo statistics block (`sepmj.uq.stats`)."""
    return {
        f"{prefix}.mean": f"{what}: the sample mean",
        f"{prefix}.std": "the sample standard deviation σ",
        f"{prefix}.min": "the smallest sample",
        f"{prefix}.max": "the largest sample",
        f"{prefix}.n": "good samples it is taken over (failed samples excluded)",
        f"{prefix}.minus3sigma": "mean − 3σ",
        f"{prefix}.plus3sigma": "mean + 3σ",
        f"{prefix}.ci95_mean": "the 95% confidence interval of the mean [lo, hi]",
        f"{prefix}.ci95_std": "the 95% confidence interval of σ [lo, hi]",
        f"{prefix}.percentiles.<p>": "the 0.135, 2.5, 50, 97.5 and 99.865 percentiles (keys p0.135 ...)",
        f"{prefix}.order_statistic_bounds.<bound>.<field>": (
            "Hanson & Beard distribution-free bounds: the 99.865th-percentile upper and "
            "0.135th-percentile lower bound at 90% confidence (`side`, `p`, `confidence`, "
            "`n`, the order statistic's `rank` and its `value`; null where n is too small)"
        ),
    }


def _proportion(prefix: str, what: str) -> dict[str, str]:
    """A Monte Carlo proportion with its Clopper-Pearson interval."""
    return {
        f"{prefix}.p": f"{what}: the sample proportion",
        f"{prefix}.count": "samples in which it happened",
        f"{prefix}.n": "good samples",
        f"{prefix}.ci95": "its 95% interval [lo, hi]",
        f"{prefix}.ci_method": "how the interval is computed (Clopper–Pearson, or across QMC replicates)",
        f"{prefix}.failed_counted_as_event.p": "the proportion with every failed sample counted in",
        f"{prefix}.failed_counted_as_event.ci95": "its 95% interval",
    }


_DISPERSION_TABLE = {
    "dispersions[].path": "the dispersed key",
    "dispersions[].label": "its label",
    "dispersions[].law": "normal, truncnormal or uniform",
    "dispersions[].nominal": "the law's centre",
    "dispersions[].sigma": "its standard deviation (of the truncated law for truncnormal)",
    "dispersions[].lo": "the lower bound of a bounded law (null: none)",
    "dispersions[].hi": "the upper bound of a bounded law (null: none)",
    "dispersions[].spread": "the spread as declared (e.g. ±30% at 3σ)",
    "dispersions[].source": "where the law and spread come from",
}

_PARAMETERS = {
    "parameters[].path": "a dispersed parameter's key",
    "parameters[].label": "its label",
    "parameters[].law": "its law",
    "parameters[].nominal": "its nominal",
    "parameters[].sigma": "its σ",
    "parameters[].scale": "the scale of its law (σ, or the half-width of a uniform)",
    "parameters[].lo": "its lower bound (null: none)",
    "parameters[].hi": "its upper bound (null: none)",
}

_REFERENCE = {
    "reference.label": "the scenario's `[reference]`: its label (null: no reference)",
    "reference.source": "the citation",
    "reference.values[].<field>": "each published value, as in the scenario's `[[reference.values]]`",
    "reference.agreement[].<field>": "the source's FOSM-MC agreement (`[[reference.agreement]]`)",
    "reference.figures.<figure>": "the source's figures ours are analogues of",
}

_TABLES_SUMMARY = {
    "tables_outside_grid.<axis>.fraction_of_steps": (
        "per table axis (e.g. aero.booster.mach; a vehicle's bodies.NAME.aero.mach and "
        "alpha_deg): the fraction of the run's steps it was queried outside its grid "
        "(held at the end value there)"
    ),
    "tables_outside_grid.<axis>.grid": "the grid's ends",
    "tables_outside_grid.<axis>.queried": "the range queried [min, max]",
    "tables_outside_grid.<axis>.unit": "the axis' unit",
}

_TABLES_BATCH = {
    "tables_outside_grid.<axis>.share_of_samples": (
        "per table axis: the share of the good samples (or FOSM points) that queried it "
        "outside its grid"
    ),
    "tables_outside_grid.<axis>.samples_affected": "how many of them",
    "tables_outside_grid.<axis>.n": "of how many",
    "tables_outside_grid.<axis>.grid": "the grid's ends",
    "tables_outside_grid.<axis>.queried": "the range queried over them",
    "tables_outside_grid.<axis>.unit": "the axis' unit",
    "tables_outside_grid.<axis>.worst_sample": (
        "the sample that went furthest: its index, fraction of steps and queried range"
    ),
}

_RELIABILITY = {
    "event": "the event, as given to --event",
    "method": "form, sorm, is, subset or nais",
    "p": "the probability of the event (null where the method gives none)",
    "ci95": "its 95% interval (null for FORM and SORM)",
    "cov": "its coefficient of variation",
    "beta": "the reliability index β = −Φ⁻¹(P)",
    "beta_is_generalized": "true where β is the generalized index −Φ⁻¹(P) of a sampled P (subset, nais)",
    "seed": "the importance-sampling or OpenTURNS seed",
    "design_point": "null for subset and nais (no design point)",
    "design_point.<param>": "the design point in physical units, by parameter",
    "design_point_u.<param>": "the design point in standard normal space",
    "alpha.<param>": "the unit vector α towards the design point, by parameter",
    "importance.<param>": "importance factors α², by parameter",
    "runs": "every world run",
    "runs_by_stage.<stage>": "worlds run by each stage (form, sorm, is, ...)",
    "failed": "failed worlds",
    "form.<field>": "the FORM search: β, P, iterations, the design points' β found by probes, a message",
    "sorm.<field>": "SORM: Breitung, Hohenbichler and Tvedt's P and the curvatures",
    "is.<field>": "importance sampling: its runs, seed, estimate and failed-world counts",
    "subset.<field>": (
        "subset simulation: levels, runs_per_level, level_probability, thresholds, "
        "conditional_p, gamma, cov_correlated_levels"
    ),
    "nais.<field>": "NAIS: levels, runs_per_level, level_probability, thresholds",
    "failed_counted_as_safe": "P from the same worlds with failed worlds counted safe",
    "parameters": "the dispersed parameters' labels, in order",
    "scenario": "the scenario's name",
    "overrides": "the --set overrides applied",
    "warnings": "anything the method warns about (e.g. a FORM search that did not converge)",
    "wall_s": "wall-clock time, s",
}
