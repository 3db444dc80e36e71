"""Mechanisms that end inside a step (issue 30 point 8): a thrust law's end
and start, and a hinge's release angle, act for exactly as long as they say,
wherever they fall in the vehicle engine's step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sepmj.core import scenario
from sepmj.sim.nbody.engine import VehicleEngine

DT_S = 0.001  # the packaged scenarios' step (fairing, staging, strapon)

FREE_BODY = """
name = "free"
description = "one body in vacuum, pushed along its axis"
[[bodies]]
name = "body"
mass_kg = 100.0
x_cg_m = 1.0
ixx_kg_m2 = 2.0
iyy_kg_m2 = 30.0
izz_kg_m2 = 30.0
[bodies.geometry]
length_m = 2.0
diameter_m = 0.4
[[sites]]
name = "nozzle"
body = "body"
x_m = 0.0
[[thrusters]]
name = "motor"
body = "body"
site = "nozzle"
direction = [1.0, 0.0, 0.0]
{law}
[separation]
mach = 0.0
altitude_m = 1000.0
flight_path_angle_deg = 0.0
heading_deg = 0.0
[environment]
atmosphere = false
gravity = false
earth_rotation = false
wind = false
[integration]
timestep_s = {dt}
[analysis]
times_after_release_s = [{end}]
end_after_release_s = {end}
trace_interval_s = 0.1
"""

# The step's force is the law's mean over the step, so the momentum after the
# burn is the law's integral: what is left is round-off in the sum of a few
# thousand steps' velocity increments and the impulse's differences, ~1e-12.
IMPULSE_RTOL = 1e-9


def _final_momentum(tmp_path, law: str, end_s: float) -> float:
    f = tmp_path / "free.toml"
    f.write_text(FREE_BODY.format(law=law, dt=DT_S, end=round(end_s + 0.15, 1)))
    res = VehicleEngine(scenario.load(f), 1).run()
    vel = res.trace["vel_m_s"][:, 0, 0]
    assert np.all(vel[0] == 0.0)
    assert np.all(res.trace["rates_rad_s"][-1] == 0.0)  # pushed through its axis
    return 100.0 * float(np.linalg.norm(vel[-1]))


# A table that starts and ends at non-zero thrust: 0.5 s long, its exact
# (trapezoid) integral 0.2 x 900 + 0.3 x 1100 = 510 N s.
TABLE_LAW = "time_s = [0.0, 0.2, 0.5]\nthrust_n = [800.0, 1000.0, 1200.0]\nstart_time_s = {start}"
TABLE_IMPULSE_NS = 0.2 * 0.5 * (800.0 + 1000.0) + 0.3 * 0.5 * (1000.0 + 1200.0)


@pytest.mark.parametrize(
    "end_s", [4.5, 2.3, 1.0 + 0.5 * DT_S, 1.7 + 0.25 * DT_S, 0.6 + 0.999 * DT_S]
)
def test_a_thrust_table_gives_its_impulse_wherever_it_ends(tmp_path, end_s):
    """The burn ends at end_s (on a step boundary, or a fraction into a step): the
    body's momentum is the table's integral. (At 4.5 s the old step-start test
    `tau <= time_s[-1]` gave a whole extra step of 1200 N: +0.2%.)"""
    law = TABLE_LAW.format(start=repr(end_s - 0.5))
    p = _final_momentum(tmp_path, law, end_s)
    assert p == pytest.approx(TABLE_IMPULSE_NS, rel=IMPULSE_RTOL)


EXP_LEVEL_N, EXP_TAIL_S, EXP_TAU_S, EXP_CUT_S = 1000.0, 0.1, 0.2, 0.5
EXP_LAW = (
    f"level_n = {EXP_LEVEL_N}\ntail_off_start_s = {EXP_TAIL_S}\n"
    f"tail_off_time_constant_s = {EXP_TAU_S}\ncutoff_time_s = {EXP_CUT_S}\n"
    "start_time_s = {start}"
)
# level for the 0.1 s before the tail-off, then level exp(-t'/0.2) to the cutoff
EXP_IMPULSE_NS = EXP_LEVEL_N * (
    EXP_TAIL_S + EXP_TAU_S * (1.0 - math.exp(-(EXP_CUT_S - EXP_TAIL_S) / EXP_TAU_S))
)


@pytest.mark.parametrize("start_s", [0.1, 0.3 + 0.5 * DT_S, 1.2 + 0.7 * DT_S])
def test_the_exponential_law_gives_its_impulse_wherever_it_starts_and_cuts_off(tmp_path, start_s):
    p = _final_momentum(tmp_path, EXP_LAW.format(start=repr(start_s)), start_s + EXP_CUT_S)
    assert p == pytest.approx(EXP_IMPULSE_NS, rel=IMPULSE_RTOL)


PANEL = """
name = "panel"
description = "a panel on a hinge of a massive base, released at an angle"
[[bodies]]
name = "base"
mass_kg = 1.0e6
x_cg_m = 1.0
ixx_kg_m2 = 1.0e8
iyy_kg_m2 = 1.0e8
izz_kg_m2 = 1.0e8
[bodies.geometry]
length_m = 2.0
diameter_m = 1.0
[[bodies]]
name = "panel"
mass_kg = 20.0
x_cg_m = 1.0
ixx_kg_m2 = 1.0
iyy_kg_m2 = 7.0
izz_kg_m2 = 7.0
[bodies.geometry]
shape = "box"
length_m = 2.0
diameter_m = 0.1
[bodies.placement]
x_m = 2.2
y_m = 1.0
[[sites]]
name = "pivot"
body = "panel"
x_m = 2.0
[[joints]]
name = "hinge"
body = "panel"
parent = "base"
site = "pivot"
axis = [0.0, 0.0, 1.0]
torque_n_m = 10.0
release_angle_deg = 30.0
[separation]
mach = 0.0
altitude_m = 1000.0
flight_path_angle_deg = 0.0
heading_deg = 0.0
[environment]
atmosphere = false
gravity = false
earth_rotation = false
wind = false
[integration]
timestep_s = 0.001
[analysis]
times_after_release_s = [2.0]
end_after_release_s = 2.0
trace_interval_s = 0.001
"""
PANEL_I_PIN = 7.0 + 20.0 * 1.0**2  # kg m^2 about the pin: Izz + m d^2, d = 1 m
PANEL_TORQUE, PANEL_ANGLE = 10.0, math.radians(30.0)
# Semi-implicit Euler under the torque gives the rate a t_k exactly at step k
# (a = torque / I_pin): left is the pins' compliance (soft constraints) and the
# base's recoil, a constant 1.2-1.4e-4 measured all along the turn: 3e-4.
PIN_RATE_RTOL = 3e-4


def test_a_hinge_releases_in_the_step_its_angle_crosses(tmp_path):
    f = tmp_path / "panel.toml"
    f.write_text(PANEL)
    res = VehicleEngine(scenario.load(f), 1).run()
    tr = res.trace
    t = tr["t_s"][:, 0]
    theta = np.abs(
        np.array([2 * math.atan2(q[3], q[0]) for q in tr["quat_wxyz"][:, 0, 1]])
    )  # the panel's turn about z (the base is 1e6 times heavier: fixed to 1e-6)
    t_rel = res.release_time_s["hinge"][0]
    k = int(np.argmin(np.abs(t - t_rel)))
    # off in the step whose start first finds the angle past 30 deg, not one after
    assert theta[k - 1] < PANEL_ANGLE <= theta[k], (theta[k - 1], theta[k])
    rate = np.abs(tr["rates_rad_s"][:, 0, 1, 2])
    a = PANEL_TORQUE / PANEL_I_PIN
    after = rate[k + 1 :]
    assert np.ptp(after) < 1e-3 * after.mean()  # no torque after it: a constant rate
    assert after[0] == pytest.approx(a * t_rel, rel=PIN_RATE_RTOL)
    # against the energy of the closed form, torque x angle = I_pin omega^2 / 2: the
    # release is found at a step's start, up to one step's turn (omega dt) past the
    # angle, and semi-implicit Euler's rate lags its angle by a dt / 2: the rate is
    # within (omega dt / theta + a dt / omega) / 2 = 0.75 omega dt / theta of it
    omega = math.sqrt(2 * PANEL_TORQUE * PANEL_ANGLE / PANEL_I_PIN)
    tol = 0.75 * omega * DT_S / PANEL_ANGLE
    assert after[0] == pytest.approx(omega, rel=tol)


def test_batch_equals_the_plain_loop_through_releases_and_burn_ends():
    """The batch, the one-world loop and one world alone, bit for bit, while the
    fairing's hinges release at their angle in different steps per world and its
    engine's burn ends inside a step."""
    sets = [
        "analysis.end_after_release_s=0.8",
        "analysis.times_after_release_s=[0.8]",
        "thrusters.engine.start_time_s=0.7004",
        "thrusters.engine.time_s=[0.0, 0.0503]",
        "thrusters.engine.thrust_n=[60000.0, 50000.0]",
    ]
    sc = scenario.load("fairing", sets)
    ov = {"joints.hinge_left.torque_n_m": np.array([1200.0, 1500.0, 1900.0])}
    a = VehicleEngine(sc, 3, ov).run()
    b = VehicleEngine(sc, 3, ov, loop=True).run()
    one = VehicleEngine(sc, 1, {k: v[2:] for k, v in ov.items()}).run()
    for key in a.trace:
        assert np.array_equal(a.trace[key], b.trace[key]), key
        assert np.array_equal(a.trace[key][:, 2:], one.trace[key]), key
    t_rel = a.release_time_s["hinge_left"]
    assert np.array_equal(t_rel, b.release_time_s["hinge_left"])
    assert len(set(t_rel)) == 3 and np.all(np.isfinite(t_rel))  # three release steps
