"""A vehicle body's aerodynamic tables from a CSV file (issue #30 §1): the same
run as the same table inline, bit for bit, and a bad, missing or conflicting
file is bad input naming the file, the key, the line and the reason."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tomlkit

import sepmj
from sepmj.cli.main import main
from sepmj.core import aerocsv, scenario

TABLE_KEYS = ("mach", "alpha_deg", "ca", "cn", "cm", "cmq", "clp", "cl0")
CSV_KEY = "bodies.booster.aero.table_csv"


def _vehicle_files(d: Path, csv_too: bool) -> Path:
    """paper-vehicle on the vehicle engine, 1 s, written to d/case/; with
    csv_too, its booster's tables moved to d/case/tables/booster.csv (a path
    relative to the scenario file)."""
    doc = tomlkit.parse(scenario.packaged_scenario_path("paper-vehicle").read_text())
    doc["integration"]["engine"] = "general"
    doc["analysis"]["times_after_release_s"] = [0.6]
    doc["analysis"]["end_after_release_s"] = 1.0
    case = d / "case"
    (case / "tables").mkdir(parents=True, exist_ok=True)
    if csv_too:
        sc = scenario.load("paper-vehicle", ["integration.engine=general"])
        aerocsv.write_table(case / "tables" / "booster.csv", sc.body("booster").aero)
        body = next(b for b in doc["bodies"] if b["name"] == "booster")
        for k in TABLE_KEYS:
            del body["aero"][k]
        body["aero"]["table_csv"] = "tables/booster.csv"
    path = case / ("csv.toml" if csv_too else "inline.toml")
    path.write_text(tomlkit.dumps(doc))
    return path


def test_a_vehicle_body_from_csv_flies_as_the_same_table_inline(tmp_path):
    inline = sepmj.simulate(str(_vehicle_files(tmp_path, False)))
    from_csv = sepmj.simulate(str(_vehicle_files(tmp_path, True)))
    assert type(from_csv.scenario).__name__ == "VehicleScenario"  # the vehicle engine flew it
    a, b = from_csv.scenario.body("booster").aero, inline.scenario.body("booster").aero
    for k in TABLE_KEYS:
        assert getattr(a, k) == getattr(b, k), k
    assert a.table_csv == str((tmp_path / "case" / "tables" / "booster.csv").resolve())
    assert sorted(inline.series) == sorted(from_csv.series)
    for k, v in inline.series.items():
        assert np.array_equal(v, from_csv.series[k], equal_nan=True), k
    assert inline.summary["pairs"] == from_csv.summary["pairs"]


def _run(capsys, path, *more):
    out = path.parent / "out"
    rc = main(["simulate", str(path), "--out", str(out), "--quiet", *more])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err and not out.exists(), err
    return err


def test_a_corrupt_vehicle_csv_names_file_line_and_reason(tmp_path, capsys):
    path = _vehicle_files(tmp_path, True)
    f = tmp_path / "case" / "tables" / "booster.csv"
    rows = f.read_text().splitlines()
    rows[2] = "0.2,1e9," + rows[2].split(",", 2)[2]  # an incidence of 1e9 deg
    f.write_text("\n".join(rows) + "\n")
    err = _run(capsys, path)
    assert str(f.resolve()) in err and CSV_KEY in err, err
    assert "line 3: column 'alpha_deg': 1e9 is out of range, it must lie in [0, 180] deg" in err, (
        err
    )


def test_a_missing_vehicle_csv_is_bad_input(tmp_path, capsys):
    path = _vehicle_files(tmp_path, True)
    f = tmp_path / "case" / "tables" / "booster.csv"
    f.unlink()
    err = _run(capsys, path)
    assert str(f.resolve()) in err and CSV_KEY in err and "file not found" in err, err


@pytest.mark.parametrize("where", ["file", "set"])
def test_inline_tables_beside_a_vehicle_csv_conflict(tmp_path, capsys, where):
    path = _vehicle_files(tmp_path, True)
    csv = tmp_path / "case" / "tables" / "booster.csv"
    if where == "file":  # the inline tables left in the file beside table_csv
        doc = tomlkit.parse(_vehicle_files(tmp_path, False).read_text())
        body = next(b for b in doc["bodies"] if b["name"] == "booster")
        body["aero"]["table_csv"] = "tables/booster.csv"
        path.write_text(tomlkit.dumps(doc))
        err = _run(capsys, path)
    else:  # a --set table_csv on a file with inline tables
        err = _run(capsys, _vehicle_files(tmp_path, False), "--set", f'{CSV_KEY}="{csv}"')
    assert CSV_KEY in err and "conflicts with the inline table 'mach'" in err, err
