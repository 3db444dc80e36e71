"""The paper case written in the vehicle format (`paper-vehicle`), flown by the
vehicle engine beside the paper engine: the same physics, so the same answer as
the step goes to zero.

Both engines evaluate the velocity-dependent loads at the mid-step (leapfrog)
velocities, second order (the vehicle engine's `sepmj.sim.nbody.midstep`), and
both measure d_rel from the payload's CG with its parachute stowed
(`d_rel_reference = "with_stowed"`): at the packaged 4 ms step the vehicle
engine's d_rel is within 1 cm of the paper engine's 0.5 ms answers
(tests/test_vehicle_midstep.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sepmj.core import scenario
from sepmj.sim import engine
from sepmj.sim.nbody.engine import VehicleEngine
from tests.conftest import load_tool

# The paper engine's payload frame is the stage's CG with the parachute inside
# (station 1.60 m); the vehicle's payload body is the structure alone, its CG
# 0.0605 m forward of that (`sim.model.split_payload`). d_rel is compared
# between the same points: the stage CG station, fixed in the payload body.
STAGE_CG_STATION_M = 1.60


def general(sets=()):
    """paper-vehicle on the general engine (`auto` gives it to the two-stage one)."""
    sc = scenario.load("paper-vehicle", [*sets, "integration.engine=general"])
    assert type(sc).__name__ == "VehicleScenario"
    return sc


def _d_rel_stage(res) -> np.ndarray:
    """(A,) the vehicle run's booster-CG to stage-CG distance at the analysis times."""
    sc = res.scenario  # as flown: the payload body is the structure, less the parachute
    tr = res.trace
    t = tr["t_s"][:, 0]
    idx = [int(np.argmin(np.abs(t - ta))) for ta in sc.analysis.times_after_release_s]
    payload = sc.body("payload")
    back = STAGE_CG_STATION_M - payload.x_cg_m  # aft of the structure's CG, m
    q = Rotation.from_quat(tr["quat_wxyz"][idx, 0, 1], scalar_first=True)
    stage = tr["pos_m"][idx, 0, 1] - q.apply([back, 0.0, 0.0])
    return np.linalg.norm(stage - tr["pos_m"][idx, 0, 0], axis=1)


def test_the_packaged_file_is_the_tools_output():
    tool = load_tool("make_paper_vehicle")
    assert tool.main(["--check"]) == 0


# Both second order: at 1 and 0.5 ms the two engines agree to 1 cm (what is
# left, 4 mm at +0.6 s, does not move with the step: not the step's error),
# against d_rel of 33 and 64 m; both the pair's d_rel and the stage-CG
# distance computed from the trace.
SAME_STEP_ABS_M = 0.01


@pytest.mark.slow
def test_vehicle_engine_converges_to_the_paper_engine():
    for dt in (0.001, 0.0005):
        sets = [f"integration.timestep_s={dt}"]
        paper = engine.Engine(scenario.load("paper", sets), 1).run(trace=False).d_rel_m[0]
        res = VehicleEngine(general(sets), 1).run(trace=True)
        np.testing.assert_allclose(res.pairs[0].d_rel_m[0], paper, atol=SAME_STEP_ABS_M)
        np.testing.assert_allclose(_d_rel_stage(res), paper, atol=SAME_STEP_ABS_M)


def test_the_parachute_ejects_and_stretches_its_lines():
    sets = ["analysis.end_after_release_s=1.0", "analysis.times_after_release_s=[0.6, 1.0]"]
    res = VehicleEngine(general(sets), 1).run()
    sc = res.scenario
    assert res.release_time_s["parachute"][0] == pytest.approx(0.6, abs=1e-9)
    # the paper engine's line stretch is +0.740 s: the same mortar and riser
    assert res.line_stretch_s["parachute"][0] == pytest.approx(0.740, abs=0.005)
    tr = res.trace
    # at ejection the canopy leaves its stowage point aft at the mortar speed and
    # the payload recoils by m_c / m_payload of it (as the paper engine's mortar)
    k = int(np.argmin(np.abs(tr["t_s"][:, 0] - 0.6)))
    v_rel = tr["vel_m_s"][k, 0, 2] - tr["vel_m_s"][k, 0, 1]
    x_p = Rotation.from_quat(tr["quat_wxyz"][k, 0, 1], scalar_first=True).apply([1, 0, 0])
    m_c, m_p = sc.body("chute").mass_kg, sc.body("payload").mass_kg
    assert -v_rel @ x_p == pytest.approx(31.1216 * (1 + m_c / m_p), rel=1e-6)


# Momentum at the mortar: the canopy's impulse is the carrier's recoil, so a
# run in vacuum keeps the total momentum through the ejection (to 1e-9, as the
# mechanisms' test).
def test_the_mortar_keeps_momentum():
    sets = ["environment.atmosphere=false", "environment.gravity=false",
            "environment.earth_rotation=false", "thrusters.residual.scale=0",
            "analysis.end_after_release_s=1.0", "analysis.times_after_release_s=[1.0]"]  # fmt: skip
    res = VehicleEngine(general(sets), 1).run(trace=True)
    m = np.array([b.mass_kg for b in res.scenario.bodies])  # as flown: structure and canopy
    p = np.einsum("b,tbi->ti", m, res.trace["vel_m_s"][:, 0])
    assert np.max(np.linalg.norm(p - p[0], axis=1)) <= 1e-9 * np.linalg.norm(p[0])
