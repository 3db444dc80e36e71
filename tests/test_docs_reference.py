"""The documentation site's generated reference
(docs/reference/cli.md, scenario.md, outputs.md: tools/gen_reference.py) matches
the code.

- The committed pages equal a fresh generation (rerun `python tools/gen_reference.py`
  after changing an option, a scenario key or an output).
- Every command option has a help text, every scenario key a meaning (its class
  docstring's `Attributes:`), and the pages name each of them.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import load_tool

ROOT = Path(__file__).resolve().parents[1]
REF = ROOT / "docs" / "reference"


@pytest.fixture(scope="module")
def gen():
    return load_tool("gen_reference")


def test_committed_reference_pages_are_up_to_date(gen, tmp_path):
    for p in gen.generate(tmp_path):
        committed = REF / p.name
        assert committed.exists(), f"{committed} is missing: run python tools/gen_reference.py"
        assert committed.read_text() == p.read_text(), (
            f"{committed} is out of date: run python tools/gen_reference.py"
        )


def test_every_option_has_help_and_is_on_the_page(gen):
    page = (REF / "cli.md").read_text()
    options = gen.cli_options()
    assert {"simulate", "fosm", "mc", "sweep", "reliability", "render", "init"} <= set(options)
    for cmd, actions in options.items():
        assert f"## `sepmj {cmd}`" in page, cmd
        section = page.split(f"## `sepmj {cmd}`")[1].split("\n## ")[0]
        for a in actions:
            assert gen._help(a).strip(), f"sepmj {cmd} {a.option_strings or a.dest}: no help"
            assert gen._arg(a) in section, f"sepmj {cmd} {a.option_strings or a.dest}"


def test_every_scenario_key_has_a_meaning_and_is_on_the_page(gen):
    page = (REF / "scenario.md").read_text()
    keys = gen.scenario_keys()
    assert len(keys) > 200
    undocumented = sorted(
        {
            f"{cls.__name__}.{f.name}"
            for _, _, cls, f, _ in keys
            if not gen.attributes(cls).get(f.name)
        }
    )
    assert not undocumented, f"scenario keys with no meaning in their Attributes: {undocumented}"
    for _, header, _, f, _ in keys:
        assert f"`{header}`" in page or not header, header
        assert f"| `{f.name}` |" in page, f.name


def test_attribute_parser_reads_shared_and_inherited_entries(gen):
    from sepmj.core.reference import RefAgreement
    from sepmj.core.vschema import BodyAero

    ra = gen.attributes(RefAgreement)
    assert ra["mean_pct"] == ra["std_pct"] and "FOSM" in ra["mean_pct"]
    ba = gen.attributes(BodyAero)
    assert "long-format CSV" in ba["table_csv"]  # inherited from schema.Aero
    assert "0: the body's section" in ba["ref_area_m2"]  # its own, over the base's


def test_units_bounds_and_defaults_come_from_the_schema(gen):
    import dataclasses

    from sepmj.core.schema import Clamp, Parachute

    f = {x.name: x for x in dataclasses.fields(Clamp)}
    assert gen.bounds(f["booster_ca_factor_clamped"]) == "[0, 1]"
    assert gen._fmt_default(f["booster_ca_factor_clamped"]) == "`0.4`"
    p = {x.name: x for x in dataclasses.fields(Parachute)}
    assert gen.bounds(p["mass_kg"]) == "> 0" and gen._fmt_default(p["mass_kg"]) == "required"
    assert gen.unit("riser_stiffness_n_m") == "N/m" and gen.unit("torque_n_m") == "N·m"
    assert gen.unit("ixx_kg_m2") == "kg·m²" and gen.unit("pitch_rate_deg_s") == "deg/s"
    assert gen.unit("reefed_cd_s_m2") == "m²" and gen.unit("mortar_speed_m_s") == "m/s"
