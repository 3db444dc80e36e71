"""Which engine flies a vehicle (`sepmj.core.twostage`): the paper case written in
the vehicle format is the paper case, and what falls outside the two-stage
engine says why.

The bit-for-bit check of the campaign itself is `test_regression.py`
(parametrized on paper-vehicle); here the scenario it is flown as.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.core import carried, scenario, twostage
from sepmj.core.errors import ScenarioError
from sepmj.core.schema import Scenario
from sepmj.core.vschema import VehicleScenario
from sepmj.sim.model import split_payload
from sepmj.sim.nbody.engine import VehicleEngine


def test_paper_vehicle_is_flown_as_the_paper_case():
    paper, low = scenario.load("paper"), scenario.load("paper-vehicle")
    assert isinstance(low, Scenario)
    # what the two formats write differently, and why it cannot change a run:
    # * the two-stage clock counts from the release: 5.5 - 4.9 on the paper's
    #   launch clock and 0.6 - 0 give the same ejection step, and disreef
    #   (3.1 s) is after the analysis ends (3.0 s);
    # * the wake is off: its other numbers are never read.
    # (the clamp's covered-face C_A factor is the weld's: the same 0.4)
    dt = paper.integration.timestep_s
    pp, lp = paper.parachute, low.parachute
    assert np.rint((pp.reefed_start_launch_s - pp.launch_clock_at_release_s) / dt) == np.rint(
        (lp.reefed_start_launch_s - lp.launch_clock_at_release_s) / dt
    )
    end = paper.analysis.end_after_release_s
    for s in (pp, lp):
        assert s.full_start_launch_s - s.launch_clock_at_release_s > end
    assert paper.clamp.release_time_s == low.clamp.release_time_s == 0.0
    assert not paper.aero.wake.enabled and not low.aero.wake.enabled
    same = dataclasses.replace(
        low,
        name=paper.name,
        description=paper.description,
        parachute=paper.parachute,
        aero=dataclasses.replace(low.aero, wake=paper.aero.wake),
    )
    # every other number, table, dispersion and reference value is equal
    assert same == paper
    assert same.dispersions == paper.dispersions and same.reference == paper.reference


def test_the_general_engine_flies_it_on_request():
    sc = scenario.load("paper-vehicle", ["integration.engine=general"])
    assert isinstance(sc, VehicleScenario)
    # the payload is given with its parachute inside; the general engine flies
    # the structure: the same split as the paper engine's, to the bit
    flown = carried.structures(sc).body("payload")
    p = scenario.load("paper").payload
    s = split_payload(p.mass_kg, (p.ixx_kg_m2, p.iyy_kg_m2, p.izz_kg_m2), 5.0, p.x_cg_m - 4.2)
    assert flown.mass_kg == s.struct_mass_kg
    assert flown.x_cg_m == p.x_cg_m - s.struct_com_x_m
    assert (flown.ixx_kg_m2, flown.iyy_kg_m2, flown.izz_kg_m2) == s.struct_inertia_kg_m2


# Recombining a structure and its parachute into one stage is exact to round-off:
# a few ulps of the 1.6 m station and of the 700 kg m^2 inertia.
COMBINE_REL = 1e-14


def test_a_payload_given_without_its_parachute_is_combined():
    sc = scenario.load("paper-vehicle", ["integration.engine=general"])
    flown = carried.structures(sc).body("payload")
    sets = [
        "parachutes.parachute.in_carrier_mass=false",
        f"bodies.payload.mass_kg={flown.mass_kg!r}",
        f"bodies.payload.x_cg_m={flown.x_cg_m!r}",
        f"bodies.payload.iyy_kg_m2={flown.iyy_kg_m2!r}",
        f"bodies.payload.izz_kg_m2={flown.izz_kg_m2!r}",
    ]
    low = scenario.load("paper-vehicle", sets)
    assert isinstance(low, Scenario)
    assert low.payload.mass_kg == 220.0
    assert low.payload.x_cg_m == pytest.approx(1.6, rel=COMBINE_REL)
    assert low.payload.iyy_kg_m2 == pytest.approx(700.0, rel=COMBINE_REL)
    assert low.payload.izz_kg_m2 == pytest.approx(703.0, rel=COMBINE_REL)


@pytest.mark.parametrize(
    ("sets", "why"),
    [
        (["bodies.payload.geometry.length_m=5.0"], "geometry.length_m"),
        (["sites.payload_chute_stowage.x_m=4.0"], "payload_chute_stowage"),
        (["welds.clamp.release_time_s=0.1"], "times count from the release"),
        (["thrusters.residual.start_time_s=0.2"], "exponential law from t = 0"),
        (["bodies.booster.aero.cd=0.1"], "without these terms"),
    ],
)
def test_outside_the_two_stage_engine_the_general_one_flies_it(sets, why):
    sc = scenario.load("paper-vehicle", sets)
    assert isinstance(sc, VehicleScenario)
    reason = twostage.lower(sc)
    assert isinstance(reason, str) and why in reason, reason


@pytest.mark.parametrize("name", ["single", "staging", "fairing", "strapon", "nesc-03"])
def test_other_vehicles_are_general(name):
    sc = scenario.load(name)
    assert isinstance(sc, VehicleScenario)
    assert isinstance(twostage.lower(sc), str)


def test_asking_the_two_stage_engine_for_a_vehicle_it_cannot_fly(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["simulate", "fairing", "--set", "integration.engine=two-stage", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert "integration.engine" in err and "two-stage engine cannot fly it" in err
    assert "fairing.toml" in err and "Traceback" not in err
    assert not out.exists()


def test_the_general_engine_is_for_the_vehicle_format(capsys):
    with pytest.raises(ScenarioError) as e:
        scenario.load("paper", ["integration.engine=general"])
    assert e.value.key == "integration.engine"
    assert "make_paper_vehicle" in e.value.reason


def test_the_airframe_is_the_mjcf_s():
    a = twostage.airframe()
    assert (a.booster_length_m, a.payload_length_m, a.diameter_m) == (2.0, 4.5, 0.35)
    assert (a.fins, a.nose_length_m, a.gap_m) == (4, 0.6, 0.002)
    assert math.isclose(a.sites["payload_chute_stowage"][1], 4.2)
    assert a.sites["booster_base"][:2] == ("booster", 2.0)


def test_a_carried_parachute_cannot_vary_the_carrier_s_mass_per_world():
    sc = scenario.load("paper-vehicle", ["integration.engine=general"])
    with pytest.raises(Exception, match="in_carrier_mass"):
        VehicleEngine(sc, 2, {"bodies.payload.mass_kg": np.array([220.0, 221.0])})


def test_a_carrier_too_light_for_its_parachute(tmp_path):
    with pytest.raises(ScenarioError) as e:
        scenario.load("paper-vehicle", ["bodies.chute.mass_kg=300"])
    assert e.value.key == "parachutes.parachute.in_carrier_mass"


def test_a_change_in_python_is_checked_in_the_vehicle_s_paths():
    import sepmj

    sc = sepmj.load("paper-vehicle")
    assert sc.origin.vehicle_format
    stiffer = dataclasses.replace(sc, spring=dataclasses.replace(sc.spring, stiffness_n_m=25e3))
    c = sepmj.check(stiffer)
    assert c.spring.stiffness_n_m == 25e3
    assert c.origin.overrides == ("springs.spring.stiffness_n_m=25000.0",)
    # the clamped C_A factor is the weld's covered face
    covered = dataclasses.replace(
        sc, clamp=dataclasses.replace(sc.clamp, booster_ca_factor_clamped=0.3)
    )
    c = sepmj.check(covered)
    assert c.clamp.booster_ca_factor_clamped == 0.3
    assert c.origin.overrides == ("welds.clamp.covered_ca_factor=0.3",)
    # what the vehicle format cannot say as a path is refused, naming the key: the
    # wake's numbers are its [[wakes]] entries'
    wake = dataclasses.replace(
        sc, aero=dataclasses.replace(sc.aero, wake=dataclasses.replace(sc.aero.wake, beta=0.2))
    )
    with pytest.raises(ScenarioError) as e:
        sepmj.check(wake)
    assert e.value.key == "aero.wake.beta" and "vehicle" in e.value.reason


def test_a_sweep_of_it_takes_the_vehicle_s_keys(tmp_path):
    from sepmj.core.errors import SepmjError
    from sepmj.uq import sweep

    base = scenario.load("paper-vehicle")
    (axis,) = sweep.parse_grid(["springs.spring.stiffness_n_m=18000,22000"], base)
    assert axis.key == "springs.spring.stiffness_n_m"
    with pytest.raises(SepmjError, match="did you mean springs.spring.stiffness_n_m"):
        sweep.parse_grid(["spring.stiffness_n_m=18000,22000"], base)
    # a point outside the two-stage engine would fly the other one: refused
    cfg = sweep.SweepConfig(
        "fosm", sweep.parse_grid(["thrusters.residual.start_time_s=0,0.1"], base), (), None,
        None, None,
    )  # fmt: skip
    with pytest.raises(SepmjError, match="integration.engine=general"):
        sweep.check_new(tmp_path / "sw", "paper-vehicle", cfg)
    assert not (tmp_path / "sw").exists()


def test_a_structure_s_dispersion_has_no_two_stage_counterpart(tmp_path):
    """A payload given without its parachute: its mass is the structure's, the
    two-stage form's the stage's; a dispersion of it (a percentage of its own
    nominal) would be another one there. The general engine flies it."""
    text = scenario.resolve("paper-vehicle").read_text()
    text = text.replace("in_carrier_mass = true", "in_carrier_mass = false")
    f = tmp_path / "v.toml"
    f.write_text(
        text + '\n[[dispersions]]\npath = "bodies.payload.mass_kg"\nthree_sigma_pct = 3.0\n'
    )
    sc = scenario.load(f)
    assert isinstance(sc, VehicleScenario)
    assert "bodies.payload.mass_kg" in twostage.lower(sc)
    # given with the parachute inside, the same dispersion is the stage's
    g = tmp_path / "w.toml"
    g.write_text(
        scenario.resolve("paper-vehicle").read_text()
        + '\n[[dispersions]]\npath = "bodies.payload.mass_kg"\nthree_sigma_pct = 3.0\n'
    )
    low = scenario.load(g)
    assert isinstance(low, Scenario) and low.dispersions[-1].path == "payload.mass_kg"


def test_a_parachute_stowed_at_a_default_site():
    """Stowed at the carrier's CG (its default site payload_cg): nothing to shift."""
    sets = ['parachutes.parachute.stowage_site="payload_cg"', "integration.engine=general"]
    sc = scenario.load("paper-vehicle", sets)
    flown = carried.structures(sc).body("payload")
    assert flown.mass_kg == 215.0 and flown.x_cg_m == sc.body("payload").x_cg_m
    assert flown.iyy_kg_m2 == sc.body("payload").iyy_kg_m2
