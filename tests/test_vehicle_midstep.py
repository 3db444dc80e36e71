"""The vehicle engine's loads at mid-step velocities (`sepmj.sim.nbody.midstep`):
second order in the step on the closed forms and on the paper case, the half
kick across its events, batch = loop; and a pair's d_rel reference point
(`Pair.d_rel_reference`, `sepmj.sim.nbody.dref`)."""

from __future__ import annotations

import numpy as np
import pytest

from sepmj.core import scenario, twostage
from sepmj.core.errors import ScenarioError
from sepmj.core.vschema import VehicleScenario
from sepmj.sim import engine
from sepmj.sim.nbody.engine import VehicleEngine
from sepmj.views import vsummary
from tests.test_paper_vehicle import _d_rel_stage, general

# A free sphere in still air of constant density, no gravity: drag alone,
# dv/dt = -k v^2, k = rho C_D A / (2 m), so v = v0 / (1 + k v0 t) and
# x = ln(1 + k v0 t) / k.
DRAG = """
name = "drag"
description = "a sphere slowed by drag alone"
[[bodies]]
name = "sphere"
mass_kg = 10.0
x_cg_m = 0.1
ixx_kg_m2 = 0.1
iyy_kg_m2 = 0.1
izz_kg_m2 = 0.1
[bodies.geometry]
shape = "sphere"
length_m = 0.2
diameter_m = 0.2
[bodies.aero]
ref_area_m2 = 0.05
cd = 0.5
[separation]
mach = 0.9
altitude_m = 1000.0
flight_path_angle_deg = 0.0
heading_deg = 0.0
[environment]
atmosphere = true
atmosphere_model = "constant"
gravity = false
earth_rotation = false
wind = false
[integration]
timestep_s = 0.004
[analysis]
times_after_release_s = [2.0]
end_after_release_s = 2.0
trace_interval_s = 0.04
"""
RHO_KG_M3, CD, AREA_M2, MASS_KG = 1.225, 0.5, 0.05, 10.0
SOUND_M_S = float(np.sqrt(1.4 * 287.05287 * 288.15))  # the constant atmosphere's

# Second order: halving the step quarters the error, so the observed order
# log2(e(h) / e(h/2)) is 2; 0.2 leaves room for the next term (measured 2.00).
ORDER_TOL = 0.2


def _drag_errors(tmp_path, integrator: str) -> tuple[list[float], list[float]]:
    """|x - x_exact| and |v - v_exact| at 2 s for steps 4, 2 and 1 ms."""
    f = tmp_path / "drag.toml"
    f.write_text(DRAG.replace("[integration]", f'[integration]\nintegrator = "{integrator}"'))
    ex, ev = [], []
    for dt in (0.004, 0.002, 0.001):
        sc = scenario.load(f, [f"integration.timestep_s={dt}"])
        tr = VehicleEngine(sc, 1).run().trace
        t = tr["t_s"][:, 0]
        x = tr["pos_m"][:, 0, 0, 0] - tr["pos_m"][0, 0, 0, 0]
        v = tr["vel_m_s"][:, 0, 0, 0]
        k, v0 = RHO_KG_M3 * CD * AREA_M2 / (2 * MASS_KG), v[0]  # Mach 0.9 in the air's sound
        assert v0 == pytest.approx(0.9 * SOUND_M_S, rel=1e-5)
        ex.append(float(np.max(np.abs(x - np.log1p(k * v0 * t) / k))))
        ev.append(float(np.max(np.abs(v - v0 / (1 + k * v0 * t)))))
    return ex, ev


def _order(e: list[float]) -> np.ndarray:
    return np.log2(np.array(e[:-1]) / np.array(e[1:]))


def test_drag_deceleration_is_second_order(tmp_path):
    ex, ev = _drag_errors(tmp_path, "euler")
    assert np.all(np.abs(_order(ex) - 2.0) < ORDER_TOL), (ex, _order(ex))
    assert np.all(np.abs(_order(ev) - 2.0) < ORDER_TOL), (ev, _order(ev))


# RK4 holds the loads read at the step's start over its four stages: first
# order in the loads, as documented (`midstep`); the same band about 1.
def test_rk4_keeps_its_loads_at_the_step_start(tmp_path):
    ex, _ = _drag_errors(tmp_path, "rk4")
    assert np.all(np.abs(_order(ex) - 1.0) < ORDER_TOL), (ex, _order(ex))


# A hinge engaged at a time after the start: the half kick at the engagement
# makes a constant torque's angle the closed form theta = a (t - t0)^2 / 2 at
# every step; left is the pins' compliance and the base's recoil (the hinge
# test of tests/test_vehicle.py: 1e-4 relative, 1e-7 rad).
HINGE_RTOL, HINGE_ATOL = 1e-4, 1e-7


def test_a_hinge_engaged_late_follows_the_closed_form(tmp_path):
    from tests.test_vehicle import HINGE

    f = tmp_path / "hinge.toml"
    f.write_text(HINGE.replace("torque_n_m = 10.0", "torque_n_m = 10.0\nengage_time_s = 0.1"))
    sc = scenario.load(f)
    tr = VehicleEngine(sc, 1).run().trace
    from scipy.spatial.transform import Rotation

    t = tr["t_s"][:, 0]
    theta = Rotation.from_quat(tr["quat_wxyz"][:, 0, 1], scalar_first=True).as_rotvec()[:, 2]
    on = (t > 0.15) & (t <= 0.4)
    i_axis = 7.0 + 20.0 * 1.0**2  # about the pivot
    expect = 0.5 * 10.0 / i_axis * (t[on] - 0.1) ** 2
    np.testing.assert_allclose(theta[on], expect, rtol=HINGE_RTOL, atol=HINGE_ATOL)


# --- the paper case on the general engine ------------------------------------

# #31's acceptance: within 1 cm of the two-stage engine's 0.5 ms answers
# (32.639 m and 63.517 m), and halving the step moves d_rel by less than 1 cm.
PAPER_ABS_M = 0.01
HALVING_ABS_M = 0.01


def test_paper_vehicle_meets_the_two_stage_engines_fine_step_answer():
    ref = (
        engine.Engine(scenario.load("paper", ["integration.timestep_s=0.0005"]), 1)
        .run(trace=False)
        .d_rel_m[0]
    )
    assert ref == pytest.approx([32.639, 63.517], abs=1e-3)  # the figures #31 quotes
    d = {}
    for dt in (0.004, 0.002):
        res = VehicleEngine(general([f"integration.timestep_s={dt}"]), 1).run(trace=False)
        d[dt] = res.pairs[0].d_rel_m[0]
    np.testing.assert_allclose(d[0.004], ref, atol=PAPER_ABS_M)
    np.testing.assert_allclose(d[0.002], d[0.004], atol=HALVING_ABS_M)


# The batch and the plain loop agree bit for bit through every event: the
# clamp's release, the mortar (the half kick with its impulse), line stretch,
# and per-world values of the events' times and the mortar's speed.
@pytest.mark.parametrize(
    ("name", "sets", "ov"),
    [
        (
            "paper-vehicle",
            ["integration.engine=general", "analysis.end_after_release_s=1.0",
             "analysis.times_after_release_s=[1.0]"],
            {"parachutes.parachute.mortar_speed_m_s": [25.0, 31.0, 37.0],
             "parachutes.parachute.eject_time_s": [0.5, 0.6, 0.604]},
        ),
        (
            "fairing",
            ["analysis.end_after_release_s=0.3", "analysis.times_after_release_s=[0.3]"],
            {},
        ),
    ],
)  # fmt: skip
def test_batch_equals_the_loop_through_the_events(name, sets, ov):
    sc = scenario.load(name, sets)
    ov = {k: np.array(v) for k, v in ov.items()}
    a = VehicleEngine(sc, 3, ov).run()
    b = VehicleEngine(sc, 3, ov, loop=True).run()
    for key in a.trace:
        assert np.array_equal(a.trace[key], b.trace[key], equal_nan=True), key
    for pa, pb in zip(a.pairs, b.pairs, strict=True):
        assert np.array_equal(pa.d_rel_m, pb.d_rel_m)


# --- d_rel's reference point ------------------------------------------------------


def test_with_stowed_measures_from_the_stages_cg_with_its_parachute():
    sets = ["analysis.end_after_release_s=3.0"]
    res = VehicleEngine(general(sets), 1).run(trace=True)
    assert res.scenario.pairs[0].d_rel_reference == "with_stowed"  # paper-vehicle's
    # the stage CG station, fixed in the payload body (the paper engine's frame)
    np.testing.assert_allclose(res.pairs[0].d_rel_m[0], _d_rel_stage(res), atol=1e-9)
    assert vsummary.summarize(res)["pairs"][0]["d_rel_reference"] == "with_stowed"
    ref = ['pairs.booster-payload.d_rel_reference="structure"']
    res_s = VehicleEngine(general(sets + ref), 1).run(trace=True)
    tr = res_s.trace
    cg = np.linalg.norm(tr["pos_m"][:, 0, 0] - tr["pos_m"][:, 0, 1], axis=1)
    np.testing.assert_array_equal(tr["d_rel_m"][:, 0, 0], cg)  # CG to CG, as flown
    # the structure's CG is 0.0605 m forward of the stage's: d_rel longer by about it
    assert res_s.pairs[0].d_rel_m[0, 0] - res.pairs[0].d_rel_m[0, 0] == pytest.approx(
        0.0605, abs=0.002
    )


def test_the_two_stage_engine_measures_with_stowed_only():
    sc = scenario.load("paper-vehicle", ['pairs.booster-payload.d_rel_reference="structure"'])
    assert isinstance(sc, VehicleScenario)
    reason = twostage.lower(sc)
    assert isinstance(reason, str) and "d_rel_reference" in reason, reason


@pytest.mark.parametrize(
    ("name", "value", "words"),
    [
        ("paper-vehicle", '"stage"', 'must be "structure" or "with_stowed"'),
        ("staging", '"with_stowed"', "carries a parachute"),
    ],
)
def test_a_bad_reference_is_refused(name, value, words):
    pair = scenario.load(name).pairs[0].name if name != "paper-vehicle" else "booster-payload"
    key = f"pairs.{pair}.d_rel_reference"
    with pytest.raises(ScenarioError) as e:
        scenario.load(name, [f"{key}={value}", "integration.engine=general"])
    assert key in str(e.value) and words in str(e.value)
