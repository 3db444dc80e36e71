"""The engine's parts on their own: events, outputs, the failure screen.

Each part is driven with made-up states whose answer is known in closed form,
without stepping MuJoCo.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

from sepmj.sim import screen, setup
from sepmj.sim.events import Events
from sepmj.sim.model import build
from sepmj.sim.outputs import Outputs

DT = 0.002
# Interpolations and momentum sums below are a few float operations on
# O(1) numbers: a few ulps.
EXACT = 1e-12


@pytest.fixture(scope="module")
def parts(paper):
    n = 3
    v = build(paper)
    p = setup.batched_scenario(
        paper, {"parachute.mortar_speed_m_s": np.array([20.0, 25.0, 30.0])}, n
    )
    mv = {
        "parachute.mass_kg": np.full(n, 8.0),
        "payload.mass_kg": np.full(n, 220.0),
        "parachute.riser_length_m": np.full(n, 7.5),
        "spring.compression_m": np.full(n, paper.spring.compression_m),
        "spring.stiffness_n_m": np.full(n, 2e4),
        "parachute.riser_stiffness_n_m": np.full(n, 1e5),
    }
    return types.SimpleNamespace(sc=paper, v=v, p=p, mv=mv, n=n)


def _events(parts, riser0=0.0):
    return Events.start(parts.v, parts.p, parts.mv, DT, np.full(parts.n, riser0))


def test_clamp_release_and_bag_ejection_fire_at_their_steps(parts):
    v, n = parts.v, parts.n
    ev = _events(parts)
    eq = np.ones((n, v.model.neq))
    none = np.zeros(n, bool)
    k_rel, k_ej = int(ev.k_release[0]), int(ev.k_eject[0])
    assert k_rel < k_ej
    ev.release(k_rel - 1, eq)
    assert not ev.released.any() and (eq[:, v.eq["clamp"]] == 1).all()
    ev.release(k_rel, eq)
    assert ev.released.all() and (eq[:, v.eq["clamp"]] == 0).all()
    assert ev.ejecting(k_ej - 1, none).size == 0 and not ev.ejected.any()
    failed = np.array([False, True, False])  # a failed world is not ejected
    e = ev.ejecting(k_ej, failed)
    assert e.tolist() == [0, 2] and ev.ejected.tolist() == [True, False, True]


def test_bag_ejection_conserves_momentum_and_hands_the_chute_the_stowage_velocity(parts):
    """A payload moving at u and spinning at w about its CG: the chute leaves with
    the stowage point's velocity u + w x r less the mortar speed along the axis,
    the payload recoils, and the total momentum is unchanged."""
    v, n = parts.v, parts.n
    ev = _events(parts)
    c, pp = v.qvel_adr["chute"], v.qvel_adr["payload"]
    s = v.site["payload_chute_stowage"]
    qvel = np.zeros((n, v.model.nv))
    qvel[:, pp : pp + 3] = (400.0, 0.0, 300.0)
    qvel[:, pp + 3 : pp + 6] = (0.0, 0.5, 0.0)  # body frame = world frame here
    xmat = np.tile(np.eye(3).ravel(), (n, v.model.nbody, 1))
    xpos = np.zeros((n, v.model.nbody, 3))
    site = np.zeros((n, v.model.nsite, 3))
    site[:, s] = (v.stowage_x_m, 0.0, 0.0)
    e = np.array([0, 2])
    before = qvel.copy()
    ev.eject(e, qvel, qvel.copy(), xmat, xpos, site)
    m_c, m_s = 8.0, 220.0 - 8.0
    v_stow = np.array([400.0, 0.0, 300.0]) + np.cross([0.0, 0.5, 0.0], [v.stowage_x_m, 0, 0])
    vm = np.array([20.0, 30.0])
    want_c = v_stow[None, :] - vm[:, None] * np.array([1.0, 0.0, 0.0])
    assert np.allclose(qvel[e, c : c + 3], want_c, rtol=EXACT, atol=EXACT)
    # the kick's momentum balances: structure recoil against the chute's change
    # from the stowage point's velocity (the hand-off keeps the stage's own)
    kick = m_s * (qvel[e, pp : pp + 3] - before[e, pp : pp + 3]) + m_c * (
        qvel[e, c : c + 3] - v_stow[None, :]
    )
    assert np.allclose(kick, 0.0, atol=1e-9)
    assert (qvel[1] == before[1]).all()  # not ejected: untouched


def test_line_stretch_is_interpolated_within_the_step(parts):
    n = parts.n
    ev = _events(parts, riser0=7.0)
    ev.ejected[:] = True
    k = 10_000
    ev.line_stretch(k * DT, DT, np.full(n, 7.4))
    assert np.isinf(ev.t_ls).all()
    # 7.4 -> 7.6 m across the 7.5 m riser length: halfway through the step
    ev.line_stretch((k + 1) * DT, DT, np.array([7.6, 7.5, 7.45]))
    assert ev.t_ls[0] == pytest.approx((k + 0.5) * DT, rel=EXACT)
    assert ev.t_ls[1] == pytest.approx((k + 1) * DT, rel=EXACT)
    assert np.isinf(ev.t_ls[2])
    first = ev.t_ls.copy()
    ev.line_stretch((k + 2) * DT, DT, np.full(n, 7.9))
    assert ev.t_ls[:2].tolist() == first[:2].tolist()  # fires once


def _kin(v, n, rel_x, spring_len):
    xpos = np.zeros((n, v.model.nbody, 3))
    xpos[:, v.body["payload"], 0] = rel_x
    ten = np.zeros((n, v.model.ntendon))
    ten[:, v.tendon["spring"]] = spring_len
    return types.SimpleNamespace(xpos=xpos, ten_length=ten)


def test_outputs_interpolate_the_analysis_times_and_the_stroke_end(parts):
    sc, v, n = parts.sc, parts.v, parts.n
    t_rel0 = sc.clamp.release_time_s
    L_free = parts.mv["spring.compression_m"][0] + (
        v.spring_free_length_m - sc.spring.compression_m
    )
    nsteps = int(np.ceil((t_rel0 + sc.analysis.end_after_release_s) / DT - 1e-9))
    out = Outputs(sc, v, parts.mv, DT, np.full(n, L_free - 0.1), nsteps, trace=False,
                  grid_interval_s=0.05)  # fmt: skip
    ev = _events(parts)
    diag = np.zeros((n, 64))
    speed = 10.0  # m/s of separation, a straight line: d_rel(t) = speed * (t - t_rel0)
    for k in range(nsteps + 1):
        t = k * DT
        ev.released[:] = k >= ev.k_release
        tr = max(t - t_rel0, 0.0)
        # the spring extends at 1 m/s from release until it reaches its free length
        kin = _kin(v, n, speed * tr, L_free - 0.1 + 1.0 * tr)
        clear = np.full(n, 0.05 + tr)
        out.record(k, t, kin, clear, ev, diag)
    want = speed * np.asarray(sc.analysis.times_after_release_s)
    assert np.allclose(out.d_at, want[None, :], rtol=1e-9)  # step-position rounding
    assert np.allclose(out.stroke_end, 0.1, atol=1e-9)
    # the minimum clearance is the gap at release, once it has opened beyond the
    # threshold (it has: 0.05 m > 0), and after the stroke the clearance at its end,
    # interpolated between the steps (README "Recontact")
    assert np.allclose(out.min_clear, 0.05, atol=1e-12)
    assert np.allclose(out.min_clear_t, 0.0, atol=1e-12) and out.opened.all()
    assert np.allclose(out.min_clear_after, 0.05 + 0.1, atol=1e-9)
    assert np.allclose(out.min_clear_after_t, 0.1, atol=1e-9)
    assert not (out.min_clear <= sc.analysis.recontact_threshold_m).any()


def test_sensor_runs_only_where_it_can_matter(parts):
    sc, v, n = parts.sc, parts.v, parts.n
    out = Outputs(sc, v, parts.mv, DT, np.zeros(n), 10, trace=False, grid_interval_s=0.05)
    released = np.array([False, True, True])
    failed = np.zeros(n, bool)
    out.done_stroke[:] = True
    out.min_clear_after[:] = 0.5
    # world 0 clamped: always; world 1 bound 1.0 - 0.6 <= 0.5: on; world 2 far: off
    on = out.sensor_mask(np.array([9.0, 1.0, 9.0]), 0.6, released, failed)
    assert on.tolist() == [True, True, False]
    failed[0] = True
    assert out.sensor_mask(np.array([9.0, 1.0, 9.0]), 0.6, released, failed).tolist() == [
        False,
        True,
        False,
    ]


def test_screen_marks_diverged_and_non_finite_worlds():
    n, nq, nv = 3, 4, 3
    qpos = np.zeros((n, nq))
    qvel = np.zeros((n, nv))
    before = np.zeros((n, nv))
    acc = np.zeros((n, nv))
    warn = np.zeros((n, 8, 2), dtype=np.int32)
    warn_count = np.zeros(n, np.int64)
    failed = np.zeros(n, bool)
    warned = np.zeros(n, bool)
    qvel[1, 0] = np.nan
    qpos[2, 1] = 2 * screen.MAX_STATE
    qvel[0] = (1.0, 2.0, 3.0)
    qv = np.zeros((n, nv))
    finite, new_warning = screen.after_step(
        qpos, qvel, before, DT, acc, warn, warn_count, failed, warned, qv
    )
    assert not finite and not new_warning
    # the step's acceleration, the next step's velocity at t, and the snapshot
    assert acc[0].tolist() == [1.0 / DT, 2.0 / DT, 3.0 / DT]
    assert qv[0].tolist() == [v + 0.5 * DT * (v / DT) for v in (1.0, 2.0, 3.0)]
    assert before[0].tolist() == [1.0, 2.0, 3.0]
    reason, when = [""] * n, np.full(n, np.nan)
    screen.mark_failures({}, finite, new_warning, qpos, qvel, acc, warn, failed, warned,
                         reason, when, 1.0, DT)  # fmt: skip
    assert failed.tolist() == [False, True, True]
    assert reason[1] == reason[2] == screen.FAIL_NONFINITE
    assert when[1] == 1.0 + DT
    # a MuJoCo error names itself and the step's start time
    screen.mark_failures({0: "boom"}, True, False, qpos * 0, qvel * 0, acc, warn, failed,
                         warned, reason, when, 2.0, DT)  # fmt: skip
    assert failed[0] and reason[0] == f"{screen.FAIL_ERROR}: boom" and when[0] == 2.0
