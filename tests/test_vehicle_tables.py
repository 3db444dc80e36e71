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


# Tables outside their grids on a vehicle (issue #30 §2): counted per body in the
# force pass, reported as the paper case reports them, an error with --strict-tables.

DART = """
name = "dart"
description = "one body on a table that ends at Mach 2.5 and 10 deg"

[[bodies]]
name = "dart"
mass_kg = 20.0
x_cg_m = 0.5
ixx_kg_m2 = 0.05
iyy_kg_m2 = 1.0
izz_kg_m2 = 1.0
[bodies.geometry]
length_m = 1.0
diameter_m = 0.1
[bodies.aero]
mach = [0.5, 2.5]
alpha_deg = [0.0, 10.0]
ca = [[0.3, 0.3], [0.4, 0.4]]
cn = [[0.0, 0.0], [0.0, 0.0]]
cm = [[0.0, 0.0], [0.0, 0.0]]
cmq = [0.0, 0.0]
clp = [0.0, 0.0]
cl0 = [0.0, 0.0]

[separation]
mach = 3.0
altitude_m = 3000.0
flight_path_angle_deg = 0.0
heading_deg = 0.0

[environment]
atmosphere = true
gravity = true
earth_rotation = false
wind = false

[integration]
timestep_s = 0.002

[analysis]
times_after_release_s = [0.1]
end_after_release_s = 0.2
trace_interval_s = 0.002
"""
MACH_KEY, ALPHA_KEY = "bodies.dart.aero.mach", "bodies.dart.aero.alpha_deg"


def _dart(tmp_path, extra: str = "") -> Path:
    path = tmp_path / "dart.toml"
    path.write_text(DART + extra)
    return path


def _simulate(path, capsys, *more):
    out = path.parent / "out"
    rc = main(["simulate", str(path), "--out", str(out), "--quiet", *more])
    cap = capsys.readouterr()
    return rc, out, cap.err


def test_a_body_beyond_its_table_is_counted_and_warned(tmp_path, capsys):
    import json

    rc, out, err = _simulate(_dart(tmp_path), capsys)
    assert rc == 0, err
    t = json.loads((out / "summary.json").read_text())["tables_outside_grid"]
    assert sorted(t) == [ALPHA_KEY, MACH_KEY]
    m = t[MACH_KEY]
    assert m["fraction_of_steps"] == 1.0 and m["grid"] == [0.5, 2.5] and m["unit"] == ""
    assert m["queried"][1] == 3.0 and 2.9 < m["queried"][0] < 3.0
    assert t[ALPHA_KEY]["fraction_of_steps"] == 0.0 and t[ALPHA_KEY]["unit"] == "deg"
    assert (
        "warning: bodies.dart.aero.mach queried up to 3 outside its grid [0.5, 2.5] in 100% "
        "of steps (held at the end value); --strict-tables makes this an error"
    ) in err, err
    assert ALPHA_KEY not in err


def test_strict_tables_on_a_vehicle_exits_2_and_writes_nothing(tmp_path, capsys):
    path = _dart(tmp_path)
    for more in (["--strict-tables"], ["--set", "analysis.strict_tables=true"]):
        rc, out, err = _simulate(path, capsys, *more)
        assert rc == 2 and not out.exists() and "Traceback" not in err, err
        assert err.startswith(f"sepmj: error: scenario {path}: analysis.strict_tables: "), err
        assert "bodies.dart.aero.mach queried up to 3 outside its grid [0.5, 2.5]" in err


def test_an_in_range_vehicle_run_counts_nothing(tmp_path, capsys):
    import json

    path = _dart(tmp_path)
    rc, out, err = _simulate(path, capsys, "--strict-tables", "--set", "separation.mach=1.5")
    assert rc == 0 and "warning" not in err, err
    t = json.loads((out / "summary.json").read_text())["tables_outside_grid"]
    assert [t[k]["fraction_of_steps"] for k in (MACH_KEY, ALPHA_KEY)] == [0.0, 0.0]
    assert t[MACH_KEY]["queried"][1] == 1.5


def test_incidence_beyond_the_grid_is_counted(tmp_path):
    sc = scenario.load(
        str(_dart(tmp_path)), ["separation.mach=1.5", "separation.angle_of_attack_deg=20"]
    )
    res = sepmj.simulate(sc).run
    assert res.table_outside_fraction[ALPHA_KEY][0] == 1.0
    assert res.table_outside_fraction[MACH_KEY][0] == 0.0
    lo, hi = res.table_queried_range[ALPHA_KEY][0]
    assert abs(lo - 20.0) < 1e-9 and 20.0 < hi < 21.0  # deg, as the key gives them


def test_the_fraction_is_the_traced_share_beyond_the_grid_end(tmp_path):
    """Decelerating through Mach 2.5 partway: the share of steps counted is the
    share of the traced steps (every step: trace interval = step) above 2.5."""
    sc = scenario.load(str(_dart(tmp_path)), ["separation.mach=2.52"])
    res = sepmj.simulate(sc).run
    mach = res.trace["mach"][:, 0, 0]
    share = float(np.mean(mach > 2.5))
    assert 0.2 < share < 0.9  # it crosses the grid end within the run
    assert res.table_outside_fraction[MACH_KEY][0] == share
    assert res.table_queried_range[MACH_KEY][0, 1] == mach.max()
    # per world in a batch, and the plain loop the same
    from sepmj.sim.nbody.engine import VehicleEngine

    ov = {"separation.mach": np.array([2.52, 1.5, 3.0])}
    batch = VehicleEngine(sc, 3, ov).run(trace=False)
    loop = VehicleEngine(sc, 3, ov, loop=True).run(trace=False)
    f = batch.table_outside_fraction[MACH_KEY]
    assert f[0] == share and f[1] == 0.0 and f[2] == 1.0
    for k in (MACH_KEY, ALPHA_KEY):
        assert np.array_equal(batch.table_outside_fraction[k], loop.table_outside_fraction[k])
        assert np.array_equal(batch.table_queried_range[k], loop.table_queried_range[k])


DISPERSED = """
[uncertainty]
mc_runs = 6
seed = 3

[[dispersions]]
path = "separation.mach"
law = "uniform"
half_width = 1.0
"""


def test_a_vehicle_campaign_counts_and_strict_tables_names_the_sample(tmp_path, capsys):
    import json

    path = _dart(tmp_path, DISPERSED)
    out = tmp_path / "mc"
    args = ["mc", str(path), "--set", "separation.mach=2.0", "--threads", "1", "--quiet"]
    assert main([*args, "--out", str(out)]) == 0
    err = capsys.readouterr().err
    st = json.loads((out / "stats.json").read_text())["tables_outside_grid"][MACH_KEY]
    hit = int(st["samples_affected"])
    assert 0 < hit < 6 and st["n"] == 6 and st["grid"] == [0.5, 2.5]
    assert f"warning: {hit} of 6 samples" in err and "--strict-tables" in err, err
    strict = tmp_path / "strict"
    assert main([*args, "--strict-tables", "--out", str(strict)]) == 2
    err = capsys.readouterr().err
    assert "analysis.strict_tables: bodies.dart.aero.mach" in err and "(sample " in err, err
    assert "Traceback" not in err


def test_the_wind_profile_altitude_is_counted_on_a_vehicle(tmp_path):
    wind = ["environment.wind=true", "environment.wind_profile.altitude_m=[0.0, 2000.0]",
            "environment.wind_profile.speed_m_s=[0.0, 5.0]",
            "environment.wind_profile.direction_from_deg=[270.0, 270.0]"]  # fmt: skip
    key = "environment.wind_profile.altitude_m"
    res = sepmj.simulate(scenario.load(str(_dart(tmp_path)), wind)).run
    assert res.table_outside_fraction[key][0] == 1.0  # the dart flies at 3,000 m
    assert 2999.0 < res.table_queried_range[key][0, 0] <= res.table_queried_range[key][0, 1]
    high = [*wind[:1], "environment.wind_profile.altitude_m=[0.0, 9000.0]", *wind[2:]]
    res = sepmj.simulate(scenario.load(str(_dart(tmp_path)), high)).run
    assert res.table_outside_fraction[key][0] == 0.0
