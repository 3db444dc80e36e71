"""The samples-table columns of the tables a campaign's runs queried outside
their grids (`sepmj.sim.tablerange`), and their statistics in stats.json: one
module for both formats (the paper case's `RunResult` and a vehicle's
`VehicleResult` carry the same counts)."""

from __future__ import annotations

import numpy as np

from sepmj.sim import tablerange

# Samples-table columns of the tables queried outside their grids, per axis key
# (`sepmj.sim.tablerange`): the (n,) fraction of steps, the (n, 2) range queried.
TABLE_OUTSIDE, TABLE_QUERIED = "table_outside:", "table_queried:"


def table_columns(res) -> dict[str, np.ndarray]:
    """The run's use of its tables outside their grids as named sample columns."""
    out = {}
    for k, f in res.table_outside_fraction.items():
        out[TABLE_OUTSIDE + k] = f
        out[TABLE_QUERIED + k] = res.table_queried_range[k]
    return out


def tables_outside_grid(table: dict, sc) -> dict:
    """Per table axis (`sepmj.sim.tablerange.axes`) the samples table measured:
    the share of the good samples that queried it outside its grid (with the
    count), and the worst of them (the largest fraction of steps: its index,
    fraction and queried range); grid and ranges in the key's units.

    A campaign older than the columns has none: {}.
    """
    ok = ~table["failed"].astype(bool)
    n = int(ok.sum())
    out = {}
    for ax in tablerange.axes(sc):
        if TABLE_OUTSIDE + ax.key not in table:
            continue
        f = np.where(ok, np.nan_to_num(table[TABLE_OUTSIDE + ax.key]), 0.0)
        q = table[TABLE_QUERIED + ax.key]
        hit = f > 0
        k = int(hit.sum())
        worst = None
        if k:
            i = int(np.argmax(f))
            worst = {
                "index": int(table["index"][i]),
                "fraction_of_steps": float(f[i]),
                "queried": [float(q[i, 0]), float(q[i, 1])],
            }
        qs = q[ok]
        out[ax.key] = {
            "samples_affected": k,
            "n": n,
            "share_of_samples": k / n if n else None,
            "grid": list(ax.grid),
            "unit": ax.unit,
            "queried": [float(np.nanmin(qs[:, 0])), float(np.nanmax(qs[:, 1]))] if n else None,
            "worst_sample": worst,
        }
    return out
