"""The readable samples table, samples.csv (the exact one is samples.npz)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from sepmj.core.schema import Scenario
from sepmj.uq.mc import TABLE_OUTSIDE, TABLE_QUERIED
from sepmj.uq.quantities import review_quantities


def write_csv(path: Path, table: dict, params, sc: Scenario) -> None:
    times = sc.analysis.times_after_release_s
    cols: list[tuple[str, np.ndarray, str]] = [("index", table["index"], "d")]
    for k, q in enumerate(params):
        cols.append((f"in:{q.path}", table["inputs"][:, k], ".17g"))
    for j, t in enumerate(times):
        cols.append((f"d_rel_m@{t:g}", table["d_rel_m"][:, j], ".17g"))
        for c, name in enumerate("xyz"):
            cols.append((f"rel_{name}_m@{t:g}", table["rel_pos_m"][:, j, c], ".17g"))
    for q in review_quantities(sc):
        if q.column in table:
            cols.append((q.text, q.values(table), ".17g"))
    for k in (
        "min_clearance_m",
        "min_clearance_after_stroke_m",
        "stroke_end_s",
        "line_stretch_s",
        "mach_at_sep",
        "payload_axial_n_at_sep",
    ):
        cols.append((k, table[k], ".17g"))
    for k in (k for k in table if k.startswith(TABLE_OUTSIDE)):
        key = k[len(TABLE_OUTSIDE) :]
        cols.append((k, table[k], ".17g"))
        for c, end in enumerate(("min", "max")):
            cols.append((f"{TABLE_QUERIED}{key}:{end}", table[TABLE_QUERIED + key][:, c], ".17g"))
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
