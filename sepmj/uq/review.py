"""What a review needs beside the statistics: the declared inputs and the reference.

`dispersion_table` is each dispersed parameter with its law, nominal, sigma or
bounds and the `source` its scenario gives; `reference_of` is the scenario's
`[reference]` (published values to set the results beside), or None. Both go
into stats.json, so that `sepmj compare` reports them from the campaign
directories alone.
"""

from __future__ import annotations

import math
from dataclasses import asdict

from sepmj.core.schema import Scenario
from sepmj.uq.uncertainty import resolve


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def dispersion_table(sc: Scenario) -> list[dict]:
    """One row per [[dispersions]] entry, in file order.

    Each row: path, label, law; nominal and sigma (the law's standard deviation),
    in the path's units; lo and hi, the support's bounds (None where unbounded);
    spread, the spread as declared, in words; source, where it comes from ("" if
    the scenario does not say).
    """
    rows = []
    for d, q in zip(sc.dispersions, resolve(sc), strict=True):
        if d.law == "uniform":
            v, pct = d.half_width, d.half_width_pct
            spread = f"±{v:g} (half-width)" if v is not None else f"±{pct:g}% (half-width)"
        else:
            v, pct = d.three_sigma, d.three_sigma_pct
            spread = f"±{v:g} (3σ)" if v is not None else f"±{pct:g}% (3σ)"
            if d.law == "truncnormal":
                spread += f", cut at ±{d.truncate_sigma:g}σ"
        rows.append(
            {
                "path": q.path,
                "label": q.label,
                "law": q.law,
                "nominal": q.nominal,
                "sigma": q.sigma,
                "lo": _finite(q.lo),
                "hi": _finite(q.hi),
                "spread": spread,
                "source": d.source,
            }
        )
    return rows


def reference_of(sc: Scenario) -> dict | None:
    """The scenario's [reference] as plain data, or None if it declares none."""
    return None if sc.reference is None else asdict(sc.reference)
