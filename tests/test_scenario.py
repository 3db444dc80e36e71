"""Scenario loading: the paper case loads, bad input gets a clear error."""

from __future__ import annotations

import math

import pytest

from sepmj.core import scenario
from sepmj.core.errors import ScenarioError

PAPER_TEXT = scenario.packaged_scenario_path().read_text()


def write(tmp_path, text: str):
    p = tmp_path / "case.toml"
    p.write_text(text)
    return p


def test_paper_case_carries_the_papers_numbers(paper):
    assert paper.booster.mass_kg == 90.0 and paper.payload.mass_kg == 220.0
    assert (paper.booster.x_cg_m, paper.payload.x_cg_m) == (0.70, 1.60)
    assert (paper.booster.ixx_kg_m2, paper.booster.iyy_kg_m2, paper.booster.izz_kg_m2) == (
        2.8,
        20.0,
        21.0,
    )
    assert (paper.payload.ixx_kg_m2, paper.payload.iyy_kg_m2, paper.payload.izz_kg_m2) == (
        10.0,
        700.0,
        703.0,
    )
    assert paper.spring.stiffness_n_m == 20000.0 and paper.spring.compression_m == 0.10
    assert paper.separation.mach == 1.5
    assert (paper.parachute.reefed_cd_s_m2, paper.parachute.full_cd_s_m2) == (0.35, 0.65)
    assert paper.parachute.riser_length_m == 7.5
    assert paper.analysis.safe_distance_m == 15.0
    assert paper.analysis.times_after_release_s == (0.6, 3.0)
    assert math.isclose(paper.ejection_after_release_s, 0.6)
    assert math.isclose(paper.disreef_after_release_s, 3.1)


def test_every_unknown_number_is_sourced():
    """Each key line of the paper case says where its number comes from."""
    import re

    header = ""
    for line in PAPER_TEXT.splitlines():
        if line.startswith("["):
            header = line
        m = re.match(r"^(\w+)\s*=\s*[-\d.]", line)
        if m:
            sourced = "#" in line or "[paper" in header
            assert sourced, f"no source comment: {line} (section {header})"
    for tag in ("[paper", "[ours]", "[tuned]"):
        assert tag in PAPER_TEXT


@pytest.mark.parametrize(
    "edit, key, reason",
    [
        (("mass_kg = 90.0", "mass_kg = -90.0"), "booster.mass_kg", "must be > 0"),
        (("mass_kg = 90.0", "mass_kg = 0.0"), "booster.mass_kg", "must be > 0"),
        (("mass_kg = 90.0", "mass_kg = nan"), "booster.mass_kg", "finite"),
        (("mass_kg = 90.0", 'mass_kg = "heavy"'), "booster.mass_kg", "expected a number"),
        (("compression_m = 0.10", "compression_m = 0.0"), "spring.compression_m", "> 0"),
        (("compression_m = 0.10", "compression_m = -0.1"), "spring.compression_m", "> 0"),
        (("mass_kg = 90.0", "mass_kg = 90.0\ncolour = 1"), "booster.colour", "unknown key"),
        (("mass_kg = 90.0", "mas_kg = 90.0"), "booster.mas_kg", "did you mean 'mass_kg'"),
        (("ixx_kg_m2 = 2.8", "ixx_kg_m2 = 50.0"), "booster.ixx_kg_m2", "triangle inequality"),
        (("mach = [0.2, 0.6,", "mach = [0.6, 0.2,"), "aero.booster.mach", "increasing"),
        (
            ("altitude_m = [0.0, 20000.0]", "altitude_m = [20000.0, 0.0]"),
            "environment.wind_profile.altitude_m",
            "increasing",
        ),
        (('integrator = "euler"', 'integrator = "leapfrog"'), "integration.integrator", "one of"),
        (("atmosphere = true", "atmosphere = 1"), "environment.atmosphere", "true or false"),
    ],
)
def test_bad_values_name_file_key_and_reason(tmp_path, edit, key, reason):
    old, new = edit
    assert old in PAPER_TEXT
    p = write(tmp_path, PAPER_TEXT.replace(old, new, 1))
    with pytest.raises(ScenarioError) as e:
        scenario.load(p)
    assert e.value.key == key
    assert reason in e.value.reason
    assert str(p) in str(e.value) and key in str(e.value)


def test_non_monotonic_table_rejected(tmp_path):
    text = PAPER_TEXT.replace("alpha_deg = [0, 2, 5,", "alpha_deg = [0, 5, 2,", 1)
    with pytest.raises(ScenarioError, match="alpha_deg"):
        scenario.load(write(tmp_path, text))


def test_malformed_and_missing_files(tmp_path):
    with pytest.raises(ScenarioError, match="malformed TOML"):
        scenario.load(write(tmp_path, "[booster\nmass_kg = 1"))
    with pytest.raises(ScenarioError, match="file not found"):
        scenario.load(tmp_path / "nope.toml")
    with pytest.raises(ScenarioError, match="required key is missing") as e:
        scenario.load(write(tmp_path, PAPER_TEXT.replace("mass_kg = 90.0\n", "", 1)))
    assert e.value.key == "booster.mass_kg"


def test_overrides():
    sc = scenario.load(None, ["spring.stiffness_n_m=25000", "environment.wind=false"])
    assert sc.spring.stiffness_n_m == 25000.0 and sc.environment.wind is False
    with pytest.raises(ScenarioError) as e:
        scenario.load(None, ["spring.stifness_n_m=1"])
    assert e.value.file == "--set" or "stifness" in e.value.key
    with pytest.raises(ScenarioError, match="must be > 0"):
        scenario.load(None, ["booster.mass_kg=-1"])
    with pytest.raises(ScenarioError, match="section.key=value"):
        scenario.load(None, ["booster.mass_kg"])


def test_paths_roundtrip(paper):
    paths = scenario.scalar_paths()
    assert "aero.payload.ca_scale" in paths and "spring.stiffness_n_m" in paths
    sc = scenario.replace_path(paper, "spring.stiffness_n_m", 1.0)
    assert scenario.get_path(sc, "spring.stiffness_n_m") == 1.0
    assert paper.spring.stiffness_n_m == 20000.0
