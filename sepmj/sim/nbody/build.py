"""A vehicle scenario's MJCF, generated from its bodies' stated geometry.

Every number of the model comes from the scenario once (`sepmj.core.vschema`):
a body's dimensions give its geoms and default sites, its placement the body
frame in the stack, its mass properties the `<inertial>`; springs become
dead-band spatial tendons, welds `<weld>` equalities, a hinge two `<connect>`
equalities on its axis (a ball one), each pair a `<distance>` sensor between
the two bodies' geometry. `mjcf_text` is the document (`sepmj simulate` can
write it out); `build` compiles it.

Body frames: x along the body's axis, nose forwards, origin on the axis at the
forward end (so the body lies at x <= 0); at qpos0 each body frame sits at its
`Placement` in the stack frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from sepmj.core.vschema import Body, Geometry, VehicleScenario
from sepmj.core.vsites import default_sites

# Contact and distance: every collision geom collides with every other (the
# bodies are all children of the world, so none is excluded as a parent).
GEOM_GROUP = 2
SITE_GROUP = 4
# Clearance sensors read at most this, m: beyond it the pair is far apart.
CLEARANCE_CUTOFF_M = 1000.0
# Equality constraints (welds, hinge pins) as stiff as the step allows: MuJoCo
# advises a time constant of at least two steps.
EQ_TIMECONST_MIN_S = 0.002
# Half the spacing of a hinge's two pins along its axis, as a fraction of the
# body's length (two pins on the axis leave one rotation free), and its floor, m.
HINGE_PIN_FRACTION = 0.25
HINGE_PIN_MIN_M = 0.02
# Cone noses are convex meshes of this many points around the base.
CONE_POINTS = 24
# A burning body's inertial is compiled this far off its origin, m (MuJoCo takes
# under ~1e-6 m as none): a general body, with the full mass-matrix pattern its
# moving CG needs, not a "simple" one (diagonal). `build` puts the CG back at the
# origin; the engine moves it each step (`sepmj.sim.nbody.propellant`).
GENERAL_IPOS_M = 1e-5


@dataclass(frozen=True)
class Compiled:
    """A compiled vehicle and its ids.

    Attributes:
        model: the compiled model; text: its MJCF.
        body, site, tendon, sensor: name -> id (bodies by the scenario's names;
            tendons by spring name and PARACHUTE_riser; sensors by pair name).
        qpos_adr, qvel_adr: body name -> address of its joint(s) in qpos / qvel.
        eq: mechanism name -> equality ids (a weld one, a hinge two, a ball one,
            a parachute its stowage pin).
        body_pos0: (B, 3) each body frame's position (its CG) in the stack frame at
            qpos0, m.
        body_quat0: (B, 4) its orientation there (w first).
        spring_length0_m: spring name -> its length at the start, m.
    """

    model: mujoco.MjModel
    text: str
    body: dict[str, int]
    site: dict[str, int]
    tendon: dict[str, int]
    sensor: dict[str, int]
    qpos_adr: dict[str, int]
    qvel_adr: dict[str, int]
    eq: dict[str, tuple[int, ...]]
    body_pos0: np.ndarray
    body_quat0: np.ndarray
    spring_length0_m: dict[str, float]


def _f(*xs: float) -> str:
    return " ".join(f"{x:.12g}" for x in xs)


def roll_quat(roll_deg: float) -> np.ndarray:
    """(4,) w-first quaternion of a roll about x."""
    h = math.radians(roll_deg) / 2
    return np.array([math.cos(h), math.sin(h), 0.0, 0.0])


def _roll_matrix(roll_deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(roll_deg)), math.sin(math.radians(roll_deg))
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def site_points(sc: VehicleScenario) -> dict[str, tuple[str, np.ndarray]]:
    """site name -> (body name, (3,) position in the body frame, m)."""
    out: dict[str, tuple[str, np.ndarray]] = {}
    for b in sc.bodies:
        for name, (st, y, z) in default_sites(b).items():
            out[name] = (b.name, np.array([-st, y, z]))
    for s in sc.sites:
        out[s.name] = (s.body, np.array([-s.x_m, s.y_m, s.z_m]))
    return out


def stack_point(sc: VehicleScenario, body: str, local: np.ndarray) -> np.ndarray:
    """A body-frame point in the stack frame at the start, m (3,)."""
    pl = sc.body(body).placement
    return np.array([pl.x_m, pl.y_m, pl.z_m]) + _roll_matrix(pl.roll_deg) @ local


def _geoms(b: Body, g: Geometry) -> list[str]:
    """The body's geoms (collision and visual at once)."""
    rgba = _f(*g.rgba)
    hit = 1 if g.collision else 0
    common = f'contype="{hit}" conaffinity="{hit}" condim="3" group="{GEOM_GROUP}" rgba="{rgba}"'
    r, length, out = g.diameter_m / 2, g.length_m, []
    n = b.name
    if g.shape == "sphere":
        out.append(
            f'<geom name="{n}_sphere" type="sphere" pos="{_f(-r, 0, 0)}" size="{_f(r)}" {common}/>'
        )
    elif g.shape == "box":
        out.append(
            f'<geom name="{n}_box" type="box" pos="{_f(-length / 2, 0, 0)}" '
            f'size="{_f(length / 2, r, r)}" {common}/>'
        )
    elif g.shape == "shell":
        t, k = g.thickness_m, g.segments
        arc = math.radians(g.arc_deg)
        rm = r - t / 2
        half_w = rm * math.tan(arc / k / 2)
        for i in range(k):
            th = -arc / 2 + (i + 0.5) * arc / k  # from +y towards +z
            q = roll_quat(math.degrees(th))
            out.append(
                f'<geom name="{n}_panel_{i}" type="box" '
                f'pos="{_f(-length / 2, rm * math.cos(th), rm * math.sin(th))}" '
                f'quat="{_f(*q)}" size="{_f(length / 2, t / 2, half_w)}" {common}/>'
            )
    else:  # a body of revolution
        nl = g.nose_length_m if g.nose != "flat" else 0.0
        out.append(
            f'<geom name="{n}_body" type="cylinder" fromto="{_f(-nl, 0, 0, -length, 0, 0)}" '
            f'size="{_f(r)}" {common}/>'
        )
        if g.nose == "ellipsoid":
            out.append(
                f'<geom name="{n}_nose" type="ellipsoid" pos="{_f(-nl, 0, 0)}" '
                f'size="{_f(nl, r, r)}" {common}/>'
            )
        elif g.nose == "cone":
            out.append(f'<geom name="{n}_nose" type="mesh" mesh="{n}_cone" {common}/>')
        for i in range(g.fins):
            th = 2 * math.pi * i / g.fins
            rc = r + g.fin_span_m / 2
            q = roll_quat(math.degrees(th))
            out.append(
                f'<geom name="{n}_fin_{i}" type="box" '
                f'pos="{_f(-length + g.fin_chord_m / 2, rc * math.cos(th), rc * math.sin(th))}" '
                f'quat="{_f(*q)}" size="{_f(g.fin_chord_m / 2, g.fin_span_m / 2, 0.005)}" '
                f"{common}/>"
            )
    return out


def _cone_mesh(b: Body, g: Geometry) -> str:
    r, nl = g.diameter_m / 2, g.nose_length_m
    pts = [(0.0, 0.0, 0.0)]
    for i in range(CONE_POINTS):
        th = 2 * math.pi * i / CONE_POINTS
        pts.append((-nl, r * math.cos(th), r * math.sin(th)))
    return f'<mesh name="{b.name}_cone" vertex="{_f(*[c for p in pts for c in p])}"/>'


def cg_local(b: Body) -> np.ndarray:
    """The CG in the body's geometry frame (origin at the forward end), m (3,)."""
    return np.array([-b.x_cg_m, b.y_cg_m, b.z_cg_m])


def _body_xml(
    b: Body,
    sites: dict[str, tuple[str, np.ndarray]],
    at: np.ndarray | None = None,
    general: bool = False,
) -> list[str]:
    """The body, its frame origin at its CG (a free body whose origin is off its
    CG does not keep its momentum under MuJoCo's Euler step: the offset turns
    between the step's mass matrix and the next state); its geoms and sites in
    a <frame> at the forward end."""
    pl = b.placement
    q = roll_quat(pl.roll_deg)
    o = cg_local(b)
    if at is None:  # else: where it rides (a stowed canopy, at its stowage site)
        at = np.array([pl.x_m, pl.y_m, pl.z_m]) + _roll_matrix(pl.roll_deg) @ o
    lines = [f'<body name="{b.name}" pos="{_f(*at)}" quat="{_f(*q)}">']
    if b.dof == 6:
        lines.append(f'  <freejoint name="{b.name}"/>')
        inertia = _f(b.ixx_kg_m2, b.iyy_kg_m2, b.izz_kg_m2)
    else:
        for ax, v in zip("xyz", ("1 0 0", "0 1 0", "0 0 1"), strict=True):
            lines.append(f'  <joint name="{b.name}_{ax}" type="slide" axis="{v}"/>')
        inertia = _f(*([1e-6 * b.mass_kg] * 3))
    ipos = "0 0 0"
    if general:  # burns propellant: see GENERAL_IPOS_M
        lines.append("  <!-- burns propellant: its CG moves (set per step by sepmj) -->")
        ipos = _f(GENERAL_IPOS_M, 0, 0)
    lines.append(f'  <inertial pos="{ipos}" mass="{b.mass_kg:.12g}" diaginertia="{inertia}"/>')
    lines.append(f'  <frame pos="{_f(*(-o))}">')
    if b.geometry is not None:
        lines += ["    " + g for g in _geoms(b, b.geometry)]
    for name, (owner, p) in sites.items():
        if owner == b.name:
            lines.append(
                f'    <site name={quoteattr(name)} pos="{_f(*p)}" size="0.02" '
                f'group="{SITE_GROUP}"/>'
            )
    lines += ["  </frame>", "</body>"]
    return lines


def spring_lengths(sc: VehicleScenario) -> dict[str, float]:
    """Each spring's length at the start (the stack as placed), m."""
    pts = site_points(sc)
    out = {}
    for s in sc.springs:
        a, b = (stack_point(sc, *pts[x]) for x in (s.site_a, s.site_b))
        out[s.name] = float(np.linalg.norm(a - b))
    return out


def mjcf_text(sc: VehicleScenario) -> str:
    """The vehicle as an MJCF document."""
    sites = site_points(sc)
    dt = sc.integration.timestep_s
    tc = max(2 * dt, EQ_TIMECONST_MIN_S)
    out = [
        f"<mujoco model={quoteattr(sc.name)}>",
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{dt:.12g}" integrator="{_integrator(sc)}" gravity="0 0 0" '
        'density="0" viscosity="0">',
        '    <flag autoreset="disable"/>',
        "  </option>",
        '  <visual><global offwidth="1920" offheight="1080"/>'
        '<map znear="0.01" zfar="20000"/></visual>',
        '  <statistic extent="10" center="0 0 0"/>',
        "  <asset>",
    ]
    out += [
        "    " + _cone_mesh(b, b.geometry)
        for b in sc.bodies
        if b.geometry is not None and b.geometry.shape == "cylinder" and b.geometry.nose == "cone"
    ]
    out += [
        "  </asset>",
        "  <worldbody>",
        '    <light name="sun" directional="true" pos="0 0 1" dir="0.3 0.3 -1"/>',
    ]
    stowed = {p.body: stack_point(sc, p.carrier, sites[p.stowage_site][1]) for p in sc.parachutes}
    burning = {t.body for t in sc.thrusters if t.propellant_kg > 0}
    for b in sc.bodies:
        out += ["    " + x for x in _body_xml(b, sites, stowed.get(b.name), b.name in burning)]
    out.append("  </worldbody>")
    lengths = spring_lengths(sc)
    if sc.springs or sc.parachutes:
        out.append("  <tendon>")
        for s in sc.springs:
            free = lengths[s.name] + s.compression_m
            out += [
                f'    <spatial name="{s.name}" stiffness="{s.stiffness_n_m:.12g}" '
                f'springlength="{_f(free, 1.0e6)}" width="0.01" rgba="0.2 0.9 0.2 1">',
                f"      <site site={quoteattr(s.site_a)}/>",
                f"      <site site={quoteattr(s.site_b)}/>",
                "    </spatial>",
            ]
        for p in sc.parachutes:  # the riser pulls only beyond its length
            out += [
                f'    <spatial name="{p.name}_riser" stiffness="{p.riser_stiffness_n_m:.12g}" '
                f'springlength="{_f(0.0, p.riser_length_m)}" width="0.008" rgba="0.9 0.8 0.3 1">',
                f"      <site site={quoteattr(p.attach_site)}/>",
                f'      <site site="{p.body}_cg"/>',
                "    </spatial>",
            ]
        out.append("  </tendon>")
    eqs = []
    sr = f'solref="{_f(tc, 1.0)}"'
    for w in sc.welds:
        eqs.append(f'<weld name="{w.name}" body1="{w.body_a}" body2="{w.body_b}" {sr}/>')
    for j in sc.joints:
        for k, anchor in enumerate(_pins(sc, j, sites)):
            eqs.append(
                f'<connect name="{j.name}_pin{k}" body1="{j.body}" body2="{j.parent}" '
                f'anchor="{_f(*anchor)}" {sr}/>'
            )
    for p in sc.parachutes:  # stowed: pinned at its stowage site until ejection
        eqs.append(
            f'<connect name="{p.name}_stow" body1="{p.body}" body2="{p.carrier}" '
            f'anchor="0 0 0" {sr}/>'
        )
    if eqs:
        out += ["  <equality>"] + ["    " + e for e in eqs] + ["  </equality>"]
    if sc.pairs:
        out.append("  <sensor>")
        for p in sc.pairs:
            out.append(
                f'    <distance name="{p.name}" body1="{p.a}" body2="{p.b}" '
                f'cutoff="{CLEARANCE_CUTOFF_M:.12g}"/>'
            )
        out.append("  </sensor>")
    out.append("</mujoco>")
    return "\n".join(out) + "\n"


def _integrator(sc: VehicleScenario) -> str:
    return {"euler": "Euler", "rk4": "RK4"}.get(
        sc.integration.integrator, sc.integration.integrator
    )


def hinge_axis(j) -> np.ndarray:
    """A joint's unit axis in its body's frame (3,)."""
    a = np.asarray(j.axis, dtype=float)
    return a / np.linalg.norm(a)


def _pins(sc: VehicleScenario, j, sites) -> list[np.ndarray]:
    """A joint's pin points in its body's frame: two on a hinge's axis, one for a ball."""
    p = sites[j.site][1] - cg_local(sc.body(j.body))  # in the body frame (origin at the CG)
    if j.kind == "ball":
        return [p]
    g = sc.body(j.body).geometry
    length = g.length_m if g is not None else 1.0
    h = max(HINGE_PIN_FRACTION * length, HINGE_PIN_MIN_M)
    a = hinge_axis(j)
    return [p - h * a, p + h * a]


def build(sc: VehicleScenario) -> Compiled:
    """Compile a vehicle scenario's model.

    Raises:
        SepmjError: if MuJoCo rejects the generated model (a bug, or geometry
            MuJoCo cannot use), naming the scenario file.
        ScenarioError: two bodies' collision geometry interpenetrates at the
            start (`sepmj.sim.nbody.overlap`).
    """
    from sepmj.core.errors import SepmjError

    text = mjcf_text(sc)
    try:
        m = mujoco.MjModel.from_xml_string(text)
    except ValueError as e:
        raise SepmjError(f"{sc.origin.file}: MuJoCo cannot compile the vehicle: {e}") from None

    def ids(kind, names):
        return {x: mujoco.mj_name2id(m, kind, x) for x in names}

    body = ids(mujoco.mjtObj.mjOBJ_BODY, sc.body_names)
    burning = [body[t.body] for t in sc.thrusters if t.propellant_kg > 0]
    if burning:  # general bodies now (GENERAL_IPOS_M): their CG back at the origin
        m.body_ipos[burning] = 0.0
        mujoco.mj_setConst(m, mujoco.MjData(m))
    qpos_adr = {b: int(m.jnt_qposadr[m.body_jntadr[i]]) for b, i in body.items()}
    qvel_adr = {b: int(m.jnt_dofadr[m.body_jntadr[i]]) for b, i in body.items()}
    eq = {w.name: (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, w.name),) for w in sc.welds}
    for j in sc.joints:
        n_pins = 1 if j.kind == "ball" else 2
        eq[j.name] = tuple(
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"{j.name}_pin{k}")
            for k in range(n_pins)
        )
    for p in sc.parachutes:
        eq[p.name] = (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"{p.name}_stow"),)
    c = Compiled(
        model=m,
        text=text,
        body=body,
        site=ids(mujoco.mjtObj.mjOBJ_SITE, site_points(sc)),
        tendon=ids(
            mujoco.mjtObj.mjOBJ_TENDON,
            [s.name for s in sc.springs] + [f"{p.name}_riser" for p in sc.parachutes],
        ),
        sensor=ids(mujoco.mjtObj.mjOBJ_SENSOR, [p.name for p in sc.pairs]),
        qpos_adr=qpos_adr,
        qvel_adr=qvel_adr,
        eq=eq,
        body_pos0=np.array([m.body_pos[body[b]] for b in sc.body_names]).reshape(-1, 3),
        body_quat0=np.array([m.body_quat[body[b]] for b in sc.body_names]).reshape(-1, 4),
        spring_length0_m=spring_lengths(sc),
    )
    from sepmj.sim.nbody.overlap import check_start_overlap

    check_start_overlap(sc, c)  # bodies interpenetrating at the start: refused
    return c
