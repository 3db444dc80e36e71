"""Aerodynamic tables from CSV files, in the long format DATCOM or CFD output comes in.

A stage's `[aero.NAME]` may say `table_csv = "booster_aero.csv"` (relative to
the scenario file) instead of giving its arrays inline. The file has a header
line and one row per (Mach, incidence) point:

    mach,alpha_deg,ca,cn,cm,cmq,clp,cl0
    0.2,0,1.24737,0,0,-120.5,-8.2,0
    0.2,2,1.24586,0.21545,-0.94615,-120.5,-8.2,0
    ...

* rows are grouped by Mach, in strictly increasing Mach; within each Mach the
  incidences (deg) increase strictly, and every Mach has the same incidences;
* ca, cn, cm are required; cmq, clp and cl0 (per Mach, so equal on every row of
  one Mach) may be left out, and are then zero;
* Mach is >= 0 and the total incidence lies in [0, 180] deg;
* blank lines and lines starting with # are skipped; extra columns are an error
  (a misspelt column would otherwise be silently dropped).

Every problem is a ScenarioError naming the CSV file, the line, the column and
the reason. Numbers are read with Python's float, so a table written by
`write_table` (shortest round-trip repr) reads back bit for bit.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from sepmj.core.errors import ScenarioError

REQUIRED = ("mach", "alpha_deg", "ca", "cn", "cm")
PER_MACH = ("cmq", "clp", "cl0")
COLUMNS = REQUIRED + PER_MACH
# The grid columns' physical ranges (lo, hi, unit), checked row by row.
RANGES = {"mach": (0.0, math.inf, ""), "alpha_deg": (0.0, 180.0, " deg")}


def read_table(path: Path, key: str) -> dict:
    """The inline-table keys of `[aero.NAME]` (mach, alpha_deg, ca, cn, cm, cmq,
    clp, cl0) from a long-format CSV file.

    Args:
        path: the CSV file; key: the scenario key naming it (for messages).
    """
    fname = str(path)

    def bad(line: int | None, reason: str) -> ScenarioError:
        return ScenarioError(fname, key, reason if line is None else f"line {line}: {reason}")

    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise bad(None, "file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise bad(None, f"cannot be read ({e})") from None
    rows = [(i + 1, r) for i, r in enumerate(csv.reader(text.splitlines()))]
    rows = [(n, r) for n, r in rows if r and any(c.strip() for c in r)]
    rows = [(n, r) for n, r in rows if not r[0].lstrip().startswith("#")]
    if not rows:
        raise bad(None, "is empty: expected a header line " + ",".join(COLUMNS))
    head_line, head = rows[0]
    names = [h.strip() for h in head]
    for c in REQUIRED:
        if c not in names:
            raise bad(head_line, f"missing column '{c}' (the header needs {', '.join(REQUIRED)})")
    extra = [c for c in names if c not in COLUMNS]
    if extra or len(set(names)) < len(names):
        what = f"unknown column '{extra[0]}'" if extra else "a column is named twice"
        raise bad(head_line, f"{what}; columns are {', '.join(COLUMNS)}")
    col = {c: names.index(c) for c in names}
    data: list[tuple[int, dict]] = []
    for n, r in rows[1:]:
        if len(r) != len(names):
            raise bad(n, f"{len(r)} fields, the header has {len(names)}")
        vals = {}
        for c, j in col.items():
            try:
                v = float(r[j])
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise bad(n, f"column '{c}': {r[j].strip()!r} is not a finite number")
            lo, hi, unit = RANGES.get(c, (-math.inf, math.inf, ""))
            if not lo <= v <= hi:
                span = f"lie in [{lo:g}, {hi:g}]{unit}" if math.isfinite(hi) else f"be >= {lo:g}"
                raise bad(n, f"column '{c}': {r[j].strip()} is out of range, it must {span}")
            vals[c] = v
        data.append((n, vals))
    if not data:
        raise bad(None, "has a header but no rows")
    return _grid(data, bad)


def _grid(data: list[tuple[int, dict]], bad) -> dict:
    machs: list[float] = []
    blocks: list[list[tuple[int, dict]]] = []
    for n, v in data:
        if not machs or v["mach"] != machs[-1]:
            if machs and v["mach"] < machs[-1]:
                raise bad(n, f"column 'mach': {v['mach']:g} after {machs[-1]:g}; rows must be "
                          "grouped by strictly increasing Mach")  # fmt: skip
            if v["mach"] in machs:
                raise bad(n, f"column 'mach': Mach {v['mach']:g} appears in two groups")
            machs.append(v["mach"])
            blocks.append([])
        blocks[-1].append((n, v))
    alphas = [v["alpha_deg"] for _, v in blocks[0]]
    for block in blocks:
        a = [v["alpha_deg"] for _, v in block]
        for (n, v), prev in zip(block[1:], a, strict=False):
            if v["alpha_deg"] <= prev:
                raise bad(n, f"column 'alpha_deg': {v['alpha_deg']:g} after {prev:g}; "
                          "incidences must increase strictly within each Mach")  # fmt: skip
        if a != alphas:
            n = block[0][0]
            raise bad(n, f"ragged grid: Mach {block[0][1]['mach']:g} has incidences "
                      f"{_list(a)}, Mach {machs[0]:g} has {_list(alphas)}")  # fmt: skip
        for c in PER_MACH:
            for n, v in block[1:]:
                if v.get(c, 0.0) != block[0][1].get(c, 0.0):
                    raise bad(n, f"column '{c}': a per-Mach coefficient, it must be the same "
                              f"on every row of Mach {v['mach']:g}")  # fmt: skip
    if len(machs) < 2 or len(alphas) < 2:
        raise bad(None, f"needs at least 2 Mach numbers and 2 incidences, has "
                  f"{len(machs)} and {len(alphas)}")  # fmt: skip
    return {
        "mach": machs,
        "alpha_deg": alphas,
        **{c: [[v[c] for _, v in b] for b in blocks] for c in ("ca", "cn", "cm")},
        **{c: [b[0][1].get(c, 0.0) for b in blocks] for c in PER_MACH},
    }


def _list(a: list[float]) -> str:
    return "[" + ", ".join(f"{x:g}" for x in a) + "]"


def write_table(path: Path, aero) -> None:
    """Write a stage's tables (`schema.Aero`) as a long-format CSV file that
    `read_table` reads back bit for bit."""
    lines = [",".join(COLUMNS)]
    for i, m in enumerate(aero.mach):
        for j, a in enumerate(aero.alpha_deg):
            vals = [m, a, aero.ca[i][j], aero.cn[i][j], aero.cm[i][j],
                    aero.cmq[i], aero.clp[i], aero.cl0[i]]  # fmt: skip
            lines.append(",".join(repr(float(x)) for x in vals))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
