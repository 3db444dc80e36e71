"""Reference rows and captions belong to a scenario that declares them; the
compare report lists the dispersed inputs.

* the paper case declares the paper's Tables 3-5 and figure numbers in its
  `[reference]`: `sepmj compare` sets them beside ours, figure titles name the
  paper's figures;
* a copy of it with its own name and no `[reference]` gets the same report
  under its own name, with no paper rows or captions;
* report.md and comparison.json list every dispersed parameter with its law,
  nominal, sigma and source;
* a scenario in the format before `[reference]` and `source` still loads.
"""

from __future__ import annotations

import json
import re

import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.views import uqplots

PAPER_TEXT = scenario.packaged_scenario_path().read_text()
MARK = "# ---- reference:"
MINE_TEXT = PAPER_TEXT[: PAPER_TEXT.index(MARK)].replace('name = "paper"', 'name = "mine"', 1)
# short runs: the paper's first critical time, and an earlier one
SHORT = ["analysis.end_after_release_s=0.6", "analysis.times_after_release_s=[0.3, 0.6]"]


def _titles(fig) -> list[str]:
    sup = [fig._suptitle.get_text()] if fig._suptitle is not None else []
    return sup + [ax.get_title() for ax in fig.axes if ax.get_title()]


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """fosm, mc (50 runs) and compare of the paper case and of `mine`."""
    root = tmp_path_factory.mktemp("ref")
    (root / "mine.toml").write_text(MINE_TEXT)
    sets = [a for s in SHORT for a in ("--set", s)]
    out, titles = {}, {}
    save = uqplots._save
    with pytest.MonkeyPatch.context() as mp:
        for name, src in (("paper", []), ("mine", [str(root / "mine.toml")])):
            seen = titles.setdefault(name, [])
            mp.setattr(uqplots, "_save", lambda fig, p, seen=seen: (seen.extend(_titles(fig)),
                                                                    save(fig, p))[1])  # fmt: skip
            f, m, c = root / f"{name}-f", root / f"{name}-m", root / f"{name}-c"
            assert main(["fosm", *src, *sets, "--out", str(f), "--quiet"]) == 0
            assert main(["mc", *src, *sets, "--runs", "50", "--out", str(m), "--quiet",
                         "--no-progress"]) == 0  # fmt: skip
            assert main(["compare", str(f), str(m), "--out", str(c), "--quiet"]) == 0
            out[name] = (
                (c / "report.md").read_text(),
                json.loads((c / "comparison.json").read_text()),
                titles[name],
            )
    return out


def _outside_dispersions(md: str) -> str:
    """report.md without its dispersion table (whose sources may cite the paper)."""
    return re.sub(r"## Dispersed inputs\n.*?\n\n(?=## )", "", md, flags=re.S)


def test_paper_case_declares_the_papers_reference():
    ref = scenario.load().reference
    assert ref is not None and ref.label == "paper" and "Samani" in ref.source
    d4 = {(v.time_after_release_s, v.method): v.values for v in ref.values if v.output == "d_rel_m"}
    assert d4[(0.6, "fosm")] == (22.2, 32.64, 43.40) and d4[(3.0, "mc")] == (43.50, 64.40, 85.30)
    t3 = {v.output: v.values for v in ref.values if v.table == "Table 3"}
    assert t3 == {"rel_x_m": (17.4, 26.2, 35.0), "rel_y_m": (-1.2, 2.5, 6.3),
                  "rel_z_m": (13.7, 19.3, 24.9)}  # fmt: skip
    assert scenario.load("wake").reference is None  # not the paper's physics


def test_paper_report_has_the_paper_rows_and_captions(reports):
    md, c, titles = reports["paper"]
    assert c["reference"]["label"] == "paper"
    assert "Table 4" in md and "Table 5" in md and "Table 3" in md
    assert "| +0.6 s |" in md and "22.20 / 32.64 / 43.40" in md and "22.10 / 33.89 / 45.50" in md
    assert "parachute inflation (paper Table 3)" in md and "17.40 / 26.20 / 35.00" in md
    assert c["times"]["0.6"]["reference_fosm"]["values"] == [22.2, 32.64, 43.40]
    assert c["times"]["0.3"]["reference_fosm"] is None  # the paper gives no value there
    assert c["relative_position"]["rows"]["rel_z_m"]["reference"]["values"] == [13.7, 19.3, 24.9]
    for fig in ("Fig. 3", "Fig. 4", "Fig. 5"):
        assert any(f"(paper {fig})" in t for t in titles), titles


def test_other_vehicle_report_has_no_paper_rows_or_captions(reports):
    md, c, titles = reports["mine"]
    assert c["reference"] is None and "`mine`" in md
    rest = _outside_dispersions(md)
    assert "## Dispersed inputs" not in rest
    assert "paper" not in rest.lower() and "Table" not in rest and "inflation" not in rest
    assert "paper" not in json.dumps({k: v for k, v in c.items() if k != "dispersions"}).lower()
    assert all(v["reference_fosm"] is None and v["reference_mc"] is None
               for v in c["times"].values())  # fmt: skip
    assert titles and not any("paper" in t.lower() or "Fig." in t for t in titles), titles
    assert any(t.endswith(": mine") for t in titles)
    # the same report otherwise: the same sections, the same numbers for the same inputs
    paper_md = reports["paper"][0]
    for head in ("## Agreement between the methods", "## Relative position at +",
                 "## Probabilities a design review needs", "## Importance factors"):  # fmt: skip
        assert head in md and head in paper_md
    assert c["times"]["0.6"]["fosm"] == reports["paper"][1]["times"]["0.6"]["fosm"]
    assert c["relative_position"]["time"] == "0.3"  # no reference: the first analysis time


@pytest.mark.parametrize("case", ["paper", "mine"])
def test_report_lists_every_dispersion(reports, case):
    md, c, _ = reports[case]
    sc = scenario.load()
    rows = c["dispersions"]
    assert [r["path"] for r in rows] == [d.path for d in sc.dispersions]
    for r, d in zip(rows, sc.dispersions, strict=True):
        assert r["law"] == d.law and r["source"] == d.source != ""
        assert r["nominal"] > 0 and r["sigma"] > 0 and r["spread"]
        line = next(x for x in md.splitlines() if f"`{d.path}`" in x)
        assert d.label in line and d.law in line and d.source in line
    thrust = next(r for r in rows if r["path"] == "thrust.level_n")
    assert thrust["sigma"] == pytest.approx(thrust["nominal"] * 0.01 / 3)
    assert "±1% (3σ)" in md


def test_todays_format_still_loads(tmp_path):
    old = "".join(x for x in MINE_TEXT.splitlines(keepends=True) if not x.startswith("source ="))
    f = tmp_path / "old.toml"
    f.write_text(old)
    sc = scenario.load(f)
    assert sc.reference is None and all(d.source == "" for d in sc.dispersions)
    assert len(sc.dispersions) == len(scenario.load().dispersions)


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        ("values = [22.2, 32.64, 43.40]", "reference.values[0].values"),
        ('output = "d_rel_m"', "reference.values[0].output"),
        ('method = "fosm"', "reference.values[0].method"),
    ],
)
def test_bad_reference_is_bad_input(tmp_path, capsys, edit, key):
    bad = {"values": "values = [43.40, 32.64]", "output": 'output = "speed"',
           "method": 'method = "form"'}[key.rsplit(".", 1)[1]]  # fmt: skip
    text = PAPER_TEXT.replace(edit, bad, 1)
    assert text != PAPER_TEXT
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["simulate", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert key in err and str(f) in err and "Traceback" not in err and err.count("\n") == 1
    assert not out.exists()


def test_caption_names_the_papers_figure_only_when_declared():
    paper = scenario.load()
    assert uqplots.caption("Monte Carlo convergence", paper, "convergence") == (
        "Monte Carlo convergence (paper Fig. 3)"
    )
    mine = scenario.from_dict({**_raw(MINE_TEXT)}, "mine.toml")
    assert uqplots.caption("Monte Carlo convergence", mine, "convergence") == (
        "Monte Carlo convergence: mine"
    )


def _raw(text: str) -> dict:
    import tomllib

    return tomllib.loads(text)
