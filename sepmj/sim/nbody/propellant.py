"""Bodies that burn propellant, per world and per step, in MuJoCo's model fields.

Each step the propellant left at the step's midpoint (the mean of what is left
at its start and at its end: the consumption's own integral, so the mass
follows the step-mean thrust's exact impulse) sets the body's mass, CG and
inertia (`sepmj.core.vpropellant.wet`), written into the sim's per-world
`body_mass`, `body_inertia`, `body_ipos` (the CG moves off the body frame's
origin, the wet CG: the body's frame becomes `mjSAMEFRAME_BODYROT` so that
MuJoCo reads it) and `body_subtreemass` (every vehicle body is a child of the
world, its subtree itself), and into the force pass's mass column (gravity).
`update` returns the worlds whose mass changed: their position and velocity
stages are recomputed before the step (`VehicleEngine.run`), so the batch and
the plain loop (which recomputes them in `mj_step`) step from the same ones.
A burning body is compiled as a general body (`build.GENERAL_IPOS_M`: the
full mass-matrix pattern, translation coupled to rotation through the CG's
offset), so MuJoCo computes its mass matrix from the fields each step. The other constants of
`mj_setConst` (`body_invweight0`, `dof_invweight0`: the constraint solver's
scaling) stay those of the loaded mass.

Consumption of a thruster by run time t: its impulse to t / (isp_s g0), or
the integral of its mass-flow table, times scale.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sepmj.core import vpropellant
from sepmj.core.errors import SepmjError
from sepmj.core.vsites import site_of

_BODYROT = int(mujoco.mjtSameFrame.mjSAMEFRAME_BODYROT)
# A time after every burn, s (the laws' integrals are flat past their end).
_NEVER_S = 1.0e12


class Burns:
    """The burning bodies of an engine.

    Args:
        eng: the `VehicleEngine` (sc, n, compiled, value()).
        sim: its sim (per-world model fields, `field`).
        thrusters: the engine's `forces.ThrusterLoads`, in sc.thrusters' order.
        bprm: the force pass's (N, B, ...) body parameters; column 0 is written.
    """

    def __init__(self, eng, sim, thrusters, bprm) -> None:
        sc, c = eng.sc, eng.compiled
        self.sim, self.bprm, self.groups = sim, bprm, []
        loads = {th.name: th for th in thrusters}
        _check_overrides(sc, eng.overrides)
        for k, b in enumerate(sc.bodies):
            tanks = vpropellant.tanks_of(sc, b.name)
            if not tanks:
                continue
            bid = c.body[b.name]
            m = c.model
            if m.body_parentid[bid] != 0 or np.any(m.body_parentid[1:] == bid):
                raise SepmjError(f"'{b.name}' burns propellant: it must be a child of the world")
            mass = eng.value(f"bodies.{b.name}.mass_kg")
            inertia = tuple(eng.value(f"bodies.{b.name}.{a}_kg_m2") for a in ("ixx", "iyy", "izz"))
            parts, burns = [], []
            for t in tanks:
                p0 = eng.value(f"thrusters.{t.name}.propellant_kg")
                per_kg = np.asarray(vpropellant.tank_inertia(t)) / t.propellant_kg
                station = site_of(sc, t.propellant_site)[1]
                parts.append((p0, station, tuple(per_kg[i] * p0 for i in range(3))))
                burns.append(self._consumption(eng, t, loads[t.name]))
                used = burns[-1](_NEVER_S) - burns[-1](0.0)
                over = used > p0 * (1 + vpropellant.BURN_ROUNDOFF)
                if over.any():
                    w = int(np.argmax(over))
                    raise SepmjError(
                        f"thruster '{t.name}' burns {used[w]:.6g} kg of propellant in world {w}, "
                        f"more than the {p0[w]:.6g} kg loaded (its scale, isp_s or "
                        "propellant_kg varies between worlds)"
                    )
            dry = vpropellant.dry(mass, b.x_cg_m, inertia, parts)
            if not (np.all(dry[0] > 0) and min(np.min(i) for i in dry[2]) > 0):
                raise SepmjError(
                    f"'{b.name}' would have no dry mass or a dry inertia <= 0 in some world "
                    "once its propellant is out (its mass, inertia or propellant_kg varies "
                    "between worlds)"
                )
            base = [f(0.0) for f in burns]  # a law that began before t = 0 burnt nothing then
            self.groups.append((k, bid, b.x_cg_m, dry, parts, burns, base, base))
            if m.body_simple[bid] or np.any(m.dof_simplenum[m.body_dofadr[bid] :][:6]):
                raise SepmjError(f"'{b.name}' burns propellant: it must compile as a general body")
            # the inertial frame's position is read (mj_setConst marks it the body's)
            sim.field("body_sameframe")[:, bid] = _BODYROT
        self.active = bool(self.groups)

    @staticmethod
    def _consumption(eng, t, th):
        """Thruster t's consumption by run time t_s, (N,) kg."""
        if t.isp_s > 0:
            isp = eng.value(f"thrusters.{t.name}.isp_s")
            return lambda t_s: th.impulse_to(t_s) / (isp * vpropellant.G0_M_S2)
        ts, vs = vpropellant.mass_flow_table(t)
        return lambda t_s: th.scale * vpropellant.table_integral(t_s - th.start_s, ts, vs)

    def update(self, t_s: float, dt_s: float) -> np.ndarray:
        """Set each burning body's mass properties for the step [t_s, t_s + dt_s];
        (N,) bool: the worlds where any of them changed."""
        sim = self.sim
        mass, inertia = sim.field("body_mass"), sim.field("body_inertia")
        ipos, sub = sim.field("body_ipos"), sim.field("body_subtreemass")
        changed = np.zeros(len(self.bprm), bool)
        for gi, (k, bid, x_wet, dry, parts, burns, base, used0) in enumerate(self.groups):
            used1 = [f(t_s + dt_s) - f0 for f, f0 in zip(burns, base, strict=True)]
            left = [
                (p0 - 0.5 * (a + b), p0, s, i)
                for (p0, s, i), a, b in zip(parts, used0, used1, strict=True)
            ]
            m, x, ii = vpropellant.wet(*dry, left)
            changed |= mass[:, bid] != m
            mass[:, bid], sub[:, bid] = m, m
            inertia[:, bid] = np.stack(ii, 1)
            ipos[:, bid, 0] = x_wet - x  # body frame x points forwards, stations aft
            self.bprm[:, k, 0] = m
            self.groups[gi] = (k, bid, x_wet, dry, parts, burns, base, used1)
        sub[:, 0] = mass[:, 1:].sum(axis=1)
        return changed


def _check_overrides(sc, overrides) -> None:
    """SepmjError for a per-world isp_s or propellant_kg that no burn reads: a
    thruster without propellant, or one that burns at a mass flow."""
    for t in sc.thrusters:
        for field, read in (("propellant_kg", t.propellant_kg > 0), ("isp_s", t.isp_s > 0)):
            if f"thrusters.{t.name}.{field}" in overrides and not read:
                raise SepmjError(
                    f"'thrusters.{t.name}.{field}' cannot vary between worlds: thruster "
                    f"'{t.name}' "
                    + ("burns no propellant" if not t.propellant_kg else "burns at mass_flow_kg_s")
                    + " in the scenario, so no world would read it"
                )
