"""Aerodynamic tables from long-format CSV files: the paper case read back from CSV
runs bit for bit the same, and a bad file names its file, line and reason."""

from __future__ import annotations

import numpy as np
import pytest
import tomlkit

from sepmj.cli.main import main
from sepmj.core import aerocsv, scenario
from sepmj.uq import store

TABLE_KEYS = ("mach", "alpha_deg", "ca", "cn", "cm", "cmq", "clp", "cl0")


def _csv_scenario(d, paper):
    """The packaged paper case with both stages' tables moved to CSV files in d."""
    doc = tomlkit.parse(scenario.packaged_scenario_path().read_text())
    for stage in ("booster", "payload"):
        aerocsv.write_table(d / f"{stage}_aero.csv", getattr(paper.aero, stage))
        t = doc["aero"][stage]
        for k in TABLE_KEYS:
            del t[k]
        t["table_csv"] = f"{stage}_aero.csv"
    path = d / "paper_csv.toml"
    path.write_text(tomlkit.dumps(doc))
    return path


def test_tables_read_back_exactly(tmp_path, paper):
    sc = scenario.load(_csv_scenario(tmp_path, paper))
    for stage in ("booster", "payload"):
        a, b = getattr(sc.aero, stage), getattr(paper.aero, stage)
        for k in TABLE_KEYS:
            assert getattr(a, k) == getattr(b, k), (stage, k)
        assert a.table_csv == str((tmp_path / f"{stage}_aero.csv").resolve())


@pytest.mark.slow
def test_paper_case_from_csv_gives_identical_samples(tmp_path, paper):
    path = _csv_scenario(tmp_path, paper)
    outs = {}
    for name, scen in (("inline", "paper"), ("csv", str(path))):
        outs[name] = tmp_path / name
        argv = ["mc", scen, "--runs", "24", "--threads", "1", "--out", str(outs[name]), "--quiet"]
        assert main(argv) == 0
    a, b = (store.load_samples(outs[k]) for k in ("inline", "csv"))
    assert sorted(a) == sorted(b)
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"), k
    # the campaign keeps the CSV by its absolute path: its copy reloads elsewhere
    sc = store.campaign_scenario(outs["csv"], store.CampaignConfig.load(outs["csv"]))
    assert sc.aero.payload.ca == paper.aero.payload.ca


GOOD = ["mach,alpha_deg,ca,cn,cm", "0.5,0,1,0,0", "0.5,10,1,1,-1", "2,0,1.2,0,0", "2,10,1.2,1,-1"]


def test_inline_tables_and_a_csv_together_are_bad_input(tmp_path, capsys, paper):
    aerocsv.write_table(tmp_path / "b.csv", paper.aero.booster)
    out = tmp_path / "out"
    rc = main(["simulate", "--out", str(out), "--quiet", "--set",
               f'aero.booster.table_csv="{tmp_path / "b.csv"}"'])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and "aero.booster.table_csv" in err and "remove the inline" in err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize(
    ("edit", "line", "msg"),
    [
        (
            lambda r: ["mach,alpha_deg,ca,cm", *(x.rsplit(",", 2)[0] + ",0" for x in r[1:])],
            1,
            "missing column 'cn'",
        ),
        (lambda r: [*r[:3], "2,0,abc,0,0", r[4]], 4, "column 'ca': 'abc' is not a finite number"),
        (lambda r: [r[0], r[3], r[4], r[1], r[2]], 4, "strictly increasing Mach"),
        (lambda r: [r[0], r[2], r[1], r[3], r[4]], 3, "increase strictly within each Mach"),
        (lambda r: [*r[:3], "2,0,1.2,0,0", "2,20,1.2,1,-1"], 4, "ragged grid"),
        (lambda r: [*r[:4]], 4, "ragged grid"),
        (lambda r: [*r[:2], "0.5,10,1,1", *r[3:]], 3, "4 fields, the header has 5"),
        (lambda r: [r[0] + ",cx", *(x + ",0" for x in r[1:])], 1, "unknown column 'cx'"),
        (
            lambda r: [r[0], "0.5,0,1,0,0", "0.5,1e9,1,1,-1", *r[3:]],
            3,
            "column 'alpha_deg': 1e9 is out of range, it must lie in [0, 180] deg",
        ),
        (
            lambda r: [r[0], "-0.5,0,1,0,0", "-0.5,10,1,1,-1", *r[3:]],
            2,
            "column 'mach': -0.5 is out of range, it must be >= 0",
        ),
    ],
)
def test_bad_csv_names_file_line_and_reason(tmp_path, capsys, paper, edit, line, msg):
    path = _csv_scenario(tmp_path, paper)
    f = tmp_path / "booster_aero.csv"
    f.write_text("\n".join(edit(GOOD)) + "\n")
    out = tmp_path / "out"
    rc = main(["simulate", str(path), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err and not out.exists()
    assert str(f.resolve()) in err and "aero.booster.table_csv" in err
    assert f"line {line}: " in err and msg in err, err
