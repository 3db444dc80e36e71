"""The wake between any leading and trailing pair of bodies (`[[wakes]]`), and a
weld's covered face (`covered_body`, `covered_ca_factor`), on the vehicle engine.

Closed forms: a follower on the leader's wake axis feels its free-stream drag
times Schlichting's centreline ratio (`sepmj.physics.wake`'s module docstring),
and not while a weld holds the two; a covered face's axial force is the factor
times the table's while welded, the table's once released. The packaged `wake`
and `wake-spring` cases written as vehicles (`wake-vehicle`,
`wake-spring-vehicle`) are the paper format's to the bit in their two-stage form
and, on the general engine, its answers as the step goes to zero.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sepmj.core import scenario
from sepmj.core.errors import ScenarioError
from sepmj.core.schema import Scenario
from sepmj.core.vschema import VehicleScenario
from sepmj.physics import wake
from sepmj.sim import engine
from sepmj.sim.nbody import forces, kernel
from sepmj.sim.nbody.engine import VehicleEngine
from sepmj.sim.nbody.proximity import Proximity
from tests.test_paper_vehicle import _d_rel_stage

# Two bodies in a constant atmosphere, flying level along their common axis: the
# leader's base 1.5 m (3 of its 0.5 m diameters) ahead of the follower's nose.
PAIR = """
name = "pair"
description = "a follower on its leader's wake axis"
[[bodies]]
name = "lead"
mass_kg = 100.0
x_cg_m = 0.5
ixx_kg_m2 = 5.0
iyy_kg_m2 = 10.0
izz_kg_m2 = 10.0
[bodies.geometry]
length_m = 1.0
diameter_m = 0.5
[bodies.aero]
cd = 1.0
[[bodies]]
name = "tail"
mass_kg = 50.0
x_cg_m = 0.5
ixx_kg_m2 = 2.0
iyy_kg_m2 = 5.0
izz_kg_m2 = 5.0
[bodies.geometry]
length_m = 1.0
diameter_m = 0.5
[bodies.placement]
x_m = -2.5
[bodies.aero]
cd = 0.8
[[wakes]]
leader = "lead"
follower = "tail"
beta = 0.18
virtual_origin_diameters = 1.0
min_q_ratio = 0.1
[separation]
mach = 0.8
altitude_m = 1000.0
flight_path_angle_deg = 0.0
heading_deg = 0.0
[environment]
atmosphere_model = "constant"
gravity = false
earth_rotation = false
wind = false
[analysis]
times_after_release_s = [0.01]
end_after_release_s = 0.01
"""
GAP_DIAMETERS = 3.0  # the leader's base to the follower's nose, in the leader's diameters
WELD = '\n[[welds]]\nname = "w"\nbody_a = "lead"\nbody_b = "tail"\nrelease_time_s = 1.0\n'

# The force pass and the closed form are the same formula evaluated in another
# order of operations (the ratio's cube roots, the drag's q S C_D): round-off only.
CLOSED_FORM_RTOL = 1e-12


def _loads(sc, t_s: float = 0.0, eq_on: bool | None = None):
    """(xfrc (N, nbody, 6), q_wake / q_inf (N, B), engine) of the force pass at the start."""
    e = VehicleEngine(sc, 1)
    sim = e._sim()
    e.initial_state(sim.qpos, sim.qvel, e.compiled.model)
    if eq_on is not None:
        sim.eq_active[:] = eq_on
    sim.forward()
    bodies, thr, hin = e._bodies(), e._thrusters(), e._hinges()
    env = e._env()
    pk = e._pack(bodies, thr, hin, env)
    chutes = e._chutes()
    prox = Proximity.build(e.sc, e.compiled, 1, e.value)
    n, nb = 1, len(bodies)
    mach, q, ratio = np.zeros((n, nb)), np.zeros((n, nb)), np.ones((n, nb))
    t_ls = np.full((n, len(e.sc.parachutes)), np.inf)
    kernel.force_pass(
        t_s, sc.integration.timestep_s, sim.qvel, sim.xpos, sim.xipos, sim.xmat,
        sim.site_xpos, *pk["bodies"], *pk["thrusters"], pk["h_int"], pk["h_axis"],
        pk["h_torque"], np.ones((n, len(hin)), bool), *pk["env"], sim.xfrc_applied, mach, q,
        np.zeros((n, nb, 2)), prox.args(t_s, sim.eq_active, t_ls, chutes["c_prm"], ratio),
    )  # fmt: skip
    return np.array(sim.xfrc_applied), ratio, q, e


def _pair(tmp_path, extra: str = ""):
    f = tmp_path / "pair.toml"
    f.write_text(PAIR + extra)
    return scenario.load(f)


def test_a_follower_on_the_axis_feels_its_drag_at_the_wake_s_q(tmp_path):
    sc = _pair(tmp_path)
    xfrc, ratio, q, e = _loads(sc)
    # Schlichting's centreline defect u1/U = C (C_D A / x^2)^(1/3), x counted from the
    # virtual origin, A = pi D^2 / 4: in diameters (pi / 4 C_D / xi^2)^(1/3)
    xi = GAP_DIAMETERS + 1.0
    defect = wake.defect_constant(0.18) * (math.pi / 4 * 1.0 / xi**2) ** (1 / 3)
    expected = (1.0 - defect) ** 2
    assert 0.1 < expected < 0.9  # in the wake, above its floor
    assert ratio[0, 1] == pytest.approx(expected, rel=CLOSED_FORM_RTOL)
    assert ratio[0, 0] == 1.0  # the leader flies in free stream
    area = math.pi * 0.5**2 / 4
    lead, tail = (e.compiled.body[b] for b in ("lead", "tail"))
    # both fly at the same speed: the same free-stream q
    assert q[0, 0] == pytest.approx(q[0, 1], rel=1e-12)
    assert np.linalg.norm(xfrc[0, lead, :3]) == pytest.approx(q[0, 0] * area * 1.0, rel=1e-12)
    assert np.linalg.norm(xfrc[0, tail, :3]) == pytest.approx(
        expected * q[0, 1] * area * 0.8, rel=CLOSED_FORM_RTOL
    )


def test_no_wake_while_a_weld_holds_the_pair(tmp_path):
    sc = _pair(tmp_path, WELD)
    xfrc, ratio, q, e = _loads(sc, eq_on=True)
    tail = e.compiled.body["tail"]
    area = math.pi * 0.5**2 / 4
    assert ratio[0, 1] == 1.0
    assert np.linalg.norm(xfrc[0, tail, :3]) == pytest.approx(q[0, 1] * area * 0.8, rel=1e-12)
    _, released, _, _ = _loads(sc, eq_on=False)
    assert released[0, 1] < 1.0


def test_the_leader_may_come_after_its_follower(tmp_path):
    """The force pass loads every leader first, whatever the bodies' order."""
    sc = _pair(tmp_path)
    swapped = dataclasses.replace(sc, bodies=sc.bodies[::-1])
    _, a, _, _ = _loads(sc)
    _, b, _, _ = _loads(swapped)
    assert b[0, 0] == a[0, 1] and b[0, 1] == 1.0


# --------------------------------------------------------------- covered face

COVERED = ["environment.gravity=false", "environment.earth_rotation=false",
           "thrusters.residual.scale=0", "integration.engine=general"]  # fmt: skip


def test_a_covered_face_changes_c_a_only_while_welded():
    sc = scenario.load("paper-vehicle", COVERED)
    w = sc.welds[0]
    assert (w.covered_body, w.covered_ca_factor) == ("booster", 0.4)
    on, _, _, e = _loads(sc, eq_on=True)
    off, _, _, _ = _loads(sc, eq_on=False)
    b, p = e.compiled.body["booster"], e.compiled.body["payload"]
    # at zero incidence the booster's aero is its axial force alone: factor x the table's
    assert np.linalg.norm(off[0, b, :3]) > 0
    np.testing.assert_allclose(on[0, b, :3], 0.4 * off[0, b, :3], rtol=1e-12, atol=0)
    # the payload's C_A is its own, welded or not
    np.testing.assert_array_equal(on[0, p, :3], off[0, p, :3])


def test_the_factor_acts_in_each_world_until_its_weld_lets_go():
    ends = ["analysis.end_after_release_s=0.3", "analysis.times_after_release_s=[0.3]"]
    sc = scenario.load("paper-vehicle", [*COVERED, *ends])
    rel = {"welds.clamp.release_time_s": np.array([0.0, 0.1, 0.1])}
    fac = {"welds.clamp.covered_ca_factor": np.array([0.4, 0.4, 1.0])}
    r = VehicleEngine(sc, 3, {**rel, **fac}).run(trace=False).pairs[0].d_rel_m[:, 0]
    # released at t = 0, before the first load: the factor never acts
    one = scenario.load("paper-vehicle", [*COVERED, *ends, "welds.clamp.covered_ca_factor=1"])
    r0 = VehicleEngine(one, 1).run(trace=False).pairs[0].d_rel_m[0, 0]
    assert r[0] == r0
    # clamped for 0.1 s, the covered booster (less drag) falls behind less
    assert r[1] != r[2] and abs(r[1] - r[2]) > 1e-4


# ---------------------------------------------------------- the packaged cases


@pytest.mark.parametrize("name", ["wake", "wake-spring"])
def test_the_vehicle_files_are_the_paper_format_s_cases(name):
    v = scenario.load(f"{name}-vehicle")
    assert isinstance(v, VehicleScenario) and v.integration.engine == "general"
    assert [w.name for w in v.wakes] == ["payload-booster", "chute-booster", "payload-chute"]
    low = scenario.load(f"{name}-vehicle", ["integration.engine=auto"])
    paper = scenario.load(name)
    assert isinstance(low, Scenario) and low.aero.wake.enabled
    # what the formats write differently, and why it cannot change a run: the
    # parachute's clock (test_twostage.py) and the engine key
    same = dataclasses.replace(
        low, name=paper.name, description=paper.description, parachute=paper.parachute,
        integration=paper.integration,
    )  # fmt: skip
    assert same == paper


def test_a_wake_the_two_stage_engine_lacks_is_the_general_engine_s():
    v = scenario.load("wake-vehicle")
    from sepmj.core import twostage

    odd = dataclasses.replace(v.wakes[0], min_q_ratio=0.3)
    reason = twostage.lower(dataclasses.replace(v, wakes=(odd, *v.wakes[1:])))
    assert isinstance(reason, str) and "one set of parameters" in reason
    behind = dataclasses.replace(v.wakes[0], leader="booster", follower="payload")
    reason = twostage.lower(dataclasses.replace(v, wakes=(behind,)))
    assert isinstance(reason, str) and "booster-payload" in reason


# The `wake` stack closes up and recontacts in both engines: the stages ride
# together, and d_rel between the same points (the stage CG) is the contact's,
# the same to micrometres at the packaged step.
CLOSED_UP_ABS_M = 1e-4
# wake-spring separates. The general engine reads its loads at mid-step velocities
# (second order, `sepmj.sim.nbody.midstep`), and the pair's d_rel is the paper's,
# from the stage's CG with its parachute stowed: at 4 ms and 2 ms its d_rel(+0.6 s)
# and d_rel(+3 s) are within 1 cm of the two-stage engine's 0.5 ms answers, 18.446
# and 47.388 m (measured 2.7/2.2 mm and 2.2/-3.3 mm, 2026-12-25), as #31 asks of
# the paper case. Without the wake the same case is 36 and 72 m apart: a wrong
# wake is metres off.
AGREE_ABS_M = 0.01


def test_the_general_engine_flies_wake_as_the_two_stage_engine():
    two = engine.Engine(scenario.load("wake"), 1, nthread=1).run(trace=False)
    res = VehicleEngine(scenario.load("wake-vehicle"), 1).run(trace=True)
    assert res.pairs[0].recontact[0] and two.recontact[0]
    np.testing.assert_allclose(_d_rel_stage(res), two.d_rel_m[0], atol=CLOSED_UP_ABS_M)


def test_the_general_engine_flies_wake_spring_as_the_two_stage_engine():
    fine = ["integration.timestep_s=0.0005"]
    two = engine.Engine(scenario.load("wake-spring", fine), 1, nthread=1).run(trace=False)
    vals = {}
    for dt in (0.004, 0.002):
        sets = [f"integration.timestep_s={dt}"]
        p = VehicleEngine(scenario.load("wake-spring-vehicle", sets), 1).run(trace=False).pairs[0]
        vals[dt] = p.d_rel_m[0]
        assert not p.recontact[0] and not two.recontact[0]
        # the clearance window's minimum (after the stroke): the same pass
        assert p.min_clearance_window_m[0, 0] == pytest.approx(
            two.min_clearance_window_m[0, 0], abs=AGREE_ABS_M
        )
        np.testing.assert_allclose(vals[dt], two.d_rel_m[0], atol=AGREE_ABS_M)
    np.testing.assert_allclose(vals[0.004], vals[0.002], atol=AGREE_ABS_M)  # halving the step


def test_batch_equals_loop_with_wakes_varied_per_world():
    ends = ["analysis.end_after_release_s=0.9", "analysis.times_after_release_s=[0.9]",
            "analysis.clearance_windows_s=[[0.1, 0.9]]"]  # fmt: skip
    sc = scenario.load("wake-spring-vehicle", ends)
    ov = {
        "wakes.payload-booster.min_q_ratio": np.array([0.1, 0.3, 0.1]),
        "wakes.chute-booster.virtual_origin_diameters": np.array([2.0, 2.0, 4.0]),
        "wakes.payload-chute.beta": np.array([0.18, 0.25, 0.1]),
    }
    a = VehicleEngine(sc, 3, ov).run()
    b = VehicleEngine(sc, 3, ov, loop=True).run()
    for key in a.trace:
        assert np.array_equal(a.trace[key], b.trace[key]), key
    d = a.pairs[0].d_rel_m[:, 0]
    assert len(set(d)) == 3  # each world's wake acts
    one = VehicleEngine(sc, 1, {k: v[1:2] for k, v in ov.items()}).run()
    for key in a.trace:
        assert np.array_equal(a.trace[key][:, 1:2], one.trace[key]), key


def test_the_compiled_pass_equals_its_numpy_reference_with_every_wake_acting():
    """wake-spring-vehicle at a perturbed start, three worlds of different wake
    parameters, the canopy past line stretch and out of its stowage, the clamp
    held in one world (its covered face, no payload-booster wake there)."""
    ov = {
        "wakes.payload-booster.min_q_ratio": np.array([0.1, 0.3, 0.1]),
        "wakes.chute-booster.virtual_origin_diameters": np.array([2.0, 0.5, 4.0]),
        "wakes.payload-chute.beta": np.array([0.18, 0.25, 0.1]),
    }
    sc = scenario.load("wake-spring-vehicle")
    e = VehicleEngine(sc, 3, ov)
    sim = e._sim()
    e.initial_state(sim.qpos, sim.qvel, e.compiled.model)
    sim.qvel[:] += np.random.default_rng(2).normal(0, 0.3, sim.qvel.shape)
    sim.eq_active[:] = False
    sim.eq_active[0, e.compiled.eq["clamp"][0]] = True
    sim.forward()
    bodies, thr, hin = e._bodies(), e._thrusters(), e._hinges()
    env = e._env()
    pk, chutes = e._pack(bodies, thr, hin, env), e._chutes()
    prox = Proximity.build(e.sc, e.compiled, 3, e.value)
    t_s, t_ls = 0.8, np.full((3, 1), 0.75)
    n, nb, dt = 3, len(bodies), sc.integration.timestep_s
    on = np.ones((n, len(hin)), bool)
    ratio = np.ones((n, nb))
    args = prox.args(t_s, sim.eq_active, t_ls, chutes["c_prm"], ratio)
    assert args[5].all(axis=0)[1:].all() and not args[5][0, 0]  # w_on
    x_np, x_nb = np.zeros_like(sim.xfrc_applied), np.zeros_like(sim.xfrc_applied)
    out = forces.loads(
        t_s, dt, sim.qvel, sim.xpos, sim.xipos, sim.xmat, sim.site_xpos, bodies, thr, hin, on,
        env, x_np, args,
    )  # fmt: skip
    mach, q = np.zeros((n, nb)), np.zeros((n, nb))
    kernel.force_pass(
        t_s, dt, sim.qvel, sim.xpos, sim.xipos, sim.xmat, sim.site_xpos, *pk["bodies"],
        *pk["thrusters"], pk["h_int"], pk["h_axis"], pk["h_torque"], on, *pk["env"], x_nb,
        mach, q, np.zeros((n, nb, 2)), args,
    )  # fmt: skip
    booster, chute = e.sc.body_names.index("booster"), e.sc.body_names.index("chute")
    assert np.all(ratio[:, booster] < 1.0) and np.all(ratio[:, chute] < 1.0)
    assert len(set(ratio[:, booster])) == 3  # each world's own parameters
    np.testing.assert_allclose(ratio, out["q_ratio"], rtol=1e-12)
    assert np.max(np.abs(x_np - x_nb)) <= 1e-12 * np.max(np.abs(x_np))


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    ("extra", "key", "reason"),
    [
        ('[[wakes]]\nleader = "lead"\nfollower = "tial"\n', "wakes.lead-tial.follower", "tail"),
        ('[[wakes]]\nleader = "tail"\nfollower = "lead"\n', "wakes", "cycle"),
        ('[[wakes]]\nleader = "lead"\nfollower = "lead"\n', "wakes.lead-lead.follower", "own"),
        ('[[wakes]]\nleader = "lead"\nfollower = "tail"\n', "wakes.lead-tail", "twice"),
        (
            '[[wakes]]\nleader = "tail"\nfollower = "lead"\nleader_site = "lead_base"\n',
            "wakes.tail-lead.leader_site",
            "not on 'tail'",
        ),
        (
            WELD + 'covered_body = "nose"\ncovered_ca_factor = 0.5\n',
            "welds.w.covered_body",
            "not one of the weld's bodies",
        ),
        (WELD + "covered_ca_factor = 0.5\n", "welds.w.covered_ca_factor", "covered_body"),
        (WELD + 'covered_body = "tail"\n', "welds.w.covered_body", "no C_A table"),
    ],
)
def test_bad_wakes_and_covered_faces_name_the_key(tmp_path, extra, key, reason):
    f = tmp_path / "bad.toml"
    # the extra tables go after the bodies (a [[wakes]] or [[welds]] after [analysis])
    f.write_text(PAIR + extra)
    with pytest.raises(ScenarioError) as e:
        scenario.load(f)
    assert e.value.key == key and reason in e.value.reason, (e.value.key, e.value.reason)
