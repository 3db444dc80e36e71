"""The one place MJCF is loaded: MjSpec, scenario numbers applied, MjModel out.

The MJCF (mjcf/vehicle.xml, mjcf/scene.xml) holds what is physical and fixed:
bodies, geometry, clamp weld, spring and riser tendons, sites,
the clearance sensor and cameras. Here the scenario's masses, CG positions,
inertias, spring and riser numbers and integrator settings are applied.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sepmj.core import carried
from sepmj.core.errors import SepmjError
from sepmj.core.paths import mjcf_path
from sepmj.core.scenario import error_at
from sepmj.core.schema import Scenario
from sepmj.sim.mjcf_required import check, names

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
# The names the engine resolves: one list, checked when the MJCF is loaded.
BODIES = names("body")
SITES = names("site")


@dataclass(frozen=True)
class PayloadSplit:
    """The 220 kg payload stage as structure plus stowed parachute.

    The paper's mass properties are for the payload with its parachute. The
    payload body carries the rest: its CoM sits struct_com_x_m along the axis
    from the stage CG (the payload frame origin), and its inertia about its own
    CoM follows from the parallel-axis theorem.
    """

    struct_mass_kg: float
    struct_com_x_m: float
    struct_inertia_kg_m2: tuple[float, float, float]


def split_payload(
    mass_kg: float, inertia: tuple[float, float, float], chute_kg: float, stowage_x_m: float
) -> PayloadSplit:
    """Structure mass properties, given the stage's and the stowed chute's.

    Args:
        mass_kg: stage mass with the parachute.
        inertia: (Ixx, Iyy, Izz) of the stage about its CG, kg m^2.
        chute_kg: parachute and bag mass.
        stowage_x_m: stowage point on the axis, from the stage CG, m.
    """
    split = PayloadSplit(*carried.split(mass_kg, inertia, chute_kg, stowage_x_m))
    if min(split.struct_inertia_kg_m2) <= 0:
        transverse = inertia[1] - split.struct_inertia_kg_m2[1]
        raise SepmjError(
            "payload inertia is smaller than the stowed parachute's contribution "
            f"({transverse:.3g} kg m^2): check payload.iyy_kg_m2 and parachute.mass_kg"
        )
    return split


@dataclass(frozen=True)
class Vehicle:
    """A compiled model with everything the engine resolves by name, once.

    Attributes:
        model: the MjModel.
        body: body ids by name; site: site ids; tendon, eq: ids; qpos/qvel adr of
            each body's joints; clearance_adr: sensordata index of the clearance.
        qpos0_pos: (3 bodies, 3) body positions at qpos0 (the stack as built), m.
        spring_free_length_m: tendon length where the spring stops pushing.
        payload: the payload structure/parachute split (the engine carries the
            stowed parachute in the payload body until bag ejection).
        stowage_x_m: the stowage point on the payload axis from the stage CG, m.
    """

    model: mujoco.MjModel
    body: dict[str, int]
    site: dict[str, int]
    tendon: dict[str, int]
    eq: dict[str, int]
    qpos_adr: dict[str, int]
    qvel_adr: dict[str, int]
    clearance_adr: int
    qpos0_pos: np.ndarray
    spring_free_length_m: float
    payload: PayloadSplit
    stowage_x_m: float


def _numeric(spec: mujoco.MjSpec, name: str) -> float:
    n = spec.numeric(name)
    if n is None:
        raise SepmjError(f"MJCF lacks <numeric name='{name}'>")
    return float(n.data[0])


def _shift_body(body: mujoco.MjsBody, dx: float) -> None:
    for g in body.geoms:
        ft = np.asarray(g.fromto, dtype=float).copy()
        if np.all(np.isfinite(ft)):  # unset fromto is NaN
            ft[[0, 3]] += dx
            g.fromto = ft
        else:
            g.pos = g.pos + np.array([dx, 0, 0])
    for s in body.sites:
        s.pos = s.pos + np.array([dx, 0, 0])


def build_spec(sc: Scenario) -> mujoco.MjSpec:
    """The MjSpec with the scenario's numbers applied (not compiled)."""
    path = mjcf_path(sc.mjcf)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as e:
        raise SepmjError(f"cannot load MJCF {path}: {e}") from None
    check(spec, path)
    booster, payload, chute = (spec.body(n) for n in BODIES)

    # Move geometry so each body frame stays at the scenario's CG.
    xb0, xp0 = _numeric(spec, "booster_x_cg"), _numeric(spec, "payload_x_cg")
    lp, gap = _numeric(spec, "payload_length"), _numeric(spec, "stage_gap")
    _shift_body(booster, sc.booster.x_cg_m - xb0)
    _shift_body(payload, sc.payload.x_cg_m - xp0)
    payload.pos = np.array([sc.booster.x_cg_m + gap + (lp - sc.payload.x_cg_m), 0.0, 0.0])
    booster.pos = np.zeros(3)

    stow = spec.site("payload_chute_stowage")
    stow_x = float(stow.pos[0])
    chute.pos = payload.pos + np.asarray(stow.pos)

    b = sc.booster
    booster.mass = b.mass_kg
    booster.ipos = np.zeros(3)
    booster.inertia = np.array([b.ixx_kg_m2, b.iyy_kg_m2, b.izz_kg_m2])
    p = sc.payload
    split = split_payload(
        p.mass_kg, (p.ixx_kg_m2, p.iyy_kg_m2, p.izz_kg_m2), sc.parachute.mass_kg, stow_x
    )
    payload.mass = split.struct_mass_kg
    payload.ipos = np.array([split.struct_com_x_m, 0.0, 0.0])
    payload.inertia = np.array(split.struct_inertia_kg_m2)
    # The engine carries the stowed parachute's mass in this body until bag
    # ejection (its CoM then at the frame origin): not a "simple" body.
    payload.simple = False
    chute.mass = sc.parachute.mass_kg

    seat_b = booster.pos + np.asarray(spec.site("booster_spring_seat").pos)
    seat_p = payload.pos + np.asarray(spec.site("payload_spring_seat").pos)
    clamped_len = float(np.linalg.norm(seat_p - seat_b))
    spring = spec.tendon("spring")
    spring.stiffness = np.array([sc.spring.stiffness_n_m, 0.0, 0.0])
    spring.springlength = np.array([clamped_len + sc.spring.compression_m, 1.0e6])
    riser = spec.tendon("riser")
    riser.stiffness = np.array([sc.parachute.riser_stiffness_n_m, 0.0, 0.0])
    riser.springlength = np.array([0.0, sc.parachute.riser_length_m])

    spec.option.timestep = sc.integration.timestep_s
    spec.option.integrator = INTEGRATORS[sc.integration.integrator]
    return spec


def build(sc: Scenario) -> Vehicle:
    """Compile the scenario's model and resolve every id the engine uses."""
    spec = build_spec(sc)
    try:
        m = spec.compile()
    except ValueError as e:
        raise SepmjError(f"MJCF does not compile with this scenario: {e}") from None
    _check_cg_inside(sc, m)
    if m.nv != 15:
        raise SepmjError(f"the model must have 15 DOF, it has {m.nv}")

    def ids(objtype: mujoco.mjtObj, names: tuple[str, ...]) -> dict[str, int]:
        out = {}
        for n in names:
            i = mujoco.mj_name2id(m, objtype, n)
            if i < 0:
                raise SepmjError(f"MJCF lacks {objtype.name[6:].lower()} '{n}'")
            out[n] = i
        return out

    body = ids(mujoco.mjtObj.mjOBJ_BODY, BODIES)
    qpos_adr = {n: int(m.jnt_qposadr[m.body_jntadr[body[n]]]) for n in BODIES}
    qvel_adr = {n: int(m.jnt_dofadr[m.body_jntadr[body[n]]]) for n in BODIES}
    sens = ids(mujoco.mjtObj.mjOBJ_SENSOR, names("sensor"))["clearance"]
    tendon = ids(mujoco.mjtObj.mjOBJ_TENDON, names("tendon"))
    return Vehicle(
        model=m,
        body=body,
        site=ids(mujoco.mjtObj.mjOBJ_SITE, SITES),
        tendon=tendon,
        eq=ids(mujoco.mjtObj.mjOBJ_EQUALITY, names("equality")),
        qpos_adr=qpos_adr,
        qvel_adr=qvel_adr,
        clearance_adr=int(m.sensor_adr[sens]),
        qpos0_pos=np.array([m.body_pos[body[n]] for n in BODIES]),
        spring_free_length_m=float(m.tendon_lengthspring[tendon["spring"], 0]),
        payload=_split_of(sc, m),
        stowage_x_m=_stowage_x(m),
    )


def stage_extent(m: mujoco.MjModel, body: str) -> tuple[float, float]:
    """(aftmost, foremost) x of body's geoms in its frame (the CG), m.

    The geoms' bounding boxes, rotated into the body frame: exact for the
    axis-aligned shapes a stage is drawn with, a bound for any other.
    """
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
    lo, hi = np.inf, -np.inf
    for g in np.nonzero(m.geom_bodyid == b)[0]:
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, m.geom_quat[g])
        r = rot.reshape(3, 3)
        c = m.geom_pos[g] + r @ m.geom_aabb[g, :3]
        h = np.abs(r) @ m.geom_aabb[g, 3:]
        lo, hi = min(lo, c[0] - h[0]), max(hi, c[0] + h[0])
    return float(lo), float(hi)


def _check_cg_inside(sc: Scenario, m: mujoco.MjModel) -> None:
    """Each stage's CG (x_cg_m aft of its forward end) must lie inside its geometry.

    The geometry has been moved so that the body frame sits at the scenario's
    CG; a CG past either end is bad input in the scenario, named by its key.
    """
    for name in ("booster", "payload"):
        lo, hi = stage_extent(m, name)
        if lo < 0.0 < hi:
            continue
        x = getattr(sc, name).x_cg_m
        side = "behind its aft end" if lo >= 0.0 else "ahead of its forward end"
        raise error_at(
            sc.origin,
            f"{name}.x_cg_m",
            f"{x:g} m puts the CG {side}: the {name} drawn in the MJCF "
            f"({mjcf_path(sc.mjcf).name}) is {hi - lo:.4g} m long, so x_cg_m must lie "
            f"strictly between 0 and {hi - lo:.4g} m",
        )


def _stowage_x(m: mujoco.MjModel) -> float:
    """The stowage point on the payload axis, from the stage CG (frame origin), m."""
    return float(
        m.site_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "payload_chute_stowage"), 0]
    )


def _split_of(sc: Scenario, m: mujoco.MjModel) -> PayloadSplit:
    p = sc.payload
    return split_payload(
        p.mass_kg, (p.ixx_kg_m2, p.iyy_kg_m2, p.izz_kg_m2), sc.parachute.mass_kg, _stowage_x(m)
    )
