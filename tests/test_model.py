"""Model tests: every MJCF compiles with nv = 15 and steps the paper case with
zero MuJoCo warnings; names resolve; the payload split keeps Table 2."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sepmj.core.paths import mjcf_dir
from sepmj.sim import engine
from sepmj.sim.model import build, split_payload


@pytest.mark.parametrize("xml", sorted(p.name for p in mjcf_dir().glob("*.xml")))
def test_every_mjcf_compiles_and_steps_without_warnings(xml):
    m = mujoco.MjModel.from_xml_path(str(mjcf_dir() / xml))
    assert m.nv == 15
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, 500)
    assert sum(w.number for w in d.warning) == 0
    assert np.isfinite(d.qpos).all()


def test_paper_case_full_run_zero_warnings(paper):
    eng = engine.Engine(paper, 1)
    res = eng.run()
    assert eng.vehicle.model.nv == 15
    assert not res.failed[0], res.fail_reason[0]


def test_everything_named(paper):
    m = build(paper).model
    for objtype, count in (
        (mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        (mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
        (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
        (mujoco.mjtObj.mjOBJ_TENDON, m.ntendon),
        (mujoco.mjtObj.mjOBJ_EQUALITY, m.neq),
        (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
    ):
        for i in range(1 if objtype == mujoco.mjtObj.mjOBJ_BODY else 0, count):
            assert mujoco.mj_id2name(m, objtype, i), f"unnamed {objtype.name} {i}"


def test_fluid_model_off_and_gravity_injected(paper):
    m = build(paper).model
    assert m.opt.density == 0 and m.opt.viscosity == 0
    assert np.all(m.opt.gravity == 0)


def test_payload_split_keeps_stage_mass_properties(paper):
    v = build(paper)
    m = v.model
    ip, ic = v.body["payload"], v.body["chute"]
    assert m.body_mass[ip] + m.body_mass[ic] == pytest.approx(paper.payload.mass_kg, rel=1e-12)
    # the stage CG (payload frame origin) is the mass centre of structure + chute
    stow = v.stowage_x_m
    assert stow == m.site_pos[v.site["payload_chute_stowage"], 0]
    cg = m.body_mass[ip] * m.body_ipos[ip, 0] + m.body_mass[ic] * stow
    assert abs(cg) < 1e-12
    s = split_payload(220.0, (10.0, 700.0, 703.0), 5.0, stow)
    iyy = s.struct_inertia_kg_m2[1] + s.struct_mass_kg * s.struct_com_x_m**2 + 5.0 * stow**2
    assert iyy == pytest.approx(700.0, rel=1e-12)


def test_spring_and_riser_from_scenario(paper):
    v = build(paper)
    m = v.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    ts, tr = v.tendon["spring"], v.tendon["riser"]
    assert m.tendon_stiffness[ts] == paper.spring.stiffness_n_m
    # clamped length + 0.10 m compression = free length: 2 kN preload
    assert m.tendon_lengthspring[ts, 0] - d.ten_length[ts] == pytest.approx(0.10, abs=1e-12)
    assert m.tendon_lengthspring[tr, 1] == paper.parachute.riser_length_m
    assert d.sensordata[v.clearance_adr] == pytest.approx(0.002, abs=1e-9)  # the clamped gap


def test_geometry_follows_scenario_cg():
    from tests.conftest import variant

    sc = variant("booster.x_cg_m=0.9")
    v = build(sc)
    m = v.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    # the booster's forward face (nose site) is x_cg ahead of its CG
    nose = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "booster_nose")
    assert m.site_pos[nose, 0] == pytest.approx(0.9)
    assert d.sensordata[v.clearance_adr] == pytest.approx(0.002, abs=1e-9)


def test_closed_form_kinematics_match_mujoco(paper):
    """sepmj.sim.kinematics (used between steps) against MuJoCo's own position stage."""
    from sepmj.sim import kinematics

    v = build(paper)
    m = v.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    lay = kinematics.Layout.of(m)
    qs = []
    for _ in range(5):
        d.qpos[:] = rng.normal(size=m.nq) * 3
        mujoco.mj_forward(m, d)  # normalises nothing in qpos; kinematics must
        qs.append(
            (
                d.qpos.copy(),
                d.xpos.copy(),
                d.xipos.copy(),
                d.xmat.copy(),
                d.site_xpos.copy(),
                d.ten_length.copy(),
            )
        )
    kin = kinematics.kinematics(lay, np.array([q[0] for q in qs]), m.body_ipos)
    for i, (_q, xpos, xipos, xmat, site, ten) in enumerate(qs):
        assert kin.xpos[i] == pytest.approx(xpos, abs=1e-12)
        assert kin.xmat[i] == pytest.approx(xmat, abs=1e-12)
        assert kin.xipos[i] == pytest.approx(xipos, abs=1e-12)
        assert kin.site_xpos[i] == pytest.approx(site, abs=1e-12)
        assert kin.ten_length[i] == pytest.approx(ten, abs=1e-12)
