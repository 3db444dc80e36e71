"""The vehicle engine: N worlds of any vehicle, stepped in lockstep.

Each step, on `sims.BatchSim` (or the plain `sims.LoopSim`, bit for bit the same):

1. MuJoCo's position and velocity stages at the state, the pairs' distance
   sensors with them;
2. the mechanisms' events: welds off at their release times, hinges and balls
   engaged from their engage time until their release time or angle (the
   angles measured at the step's start, so a hinge is off in the step whose
   start finds it past its angle); a burning body's mass, CG and inertia set
   to those of the propellant left at the step's midpoint (`propellant`), and
   the worlds whose model changed have their stages recomputed;
3. each pair's d_rel (between its reference points, `dref`) and clearance are
   measured (minima, recontact, the safe distance per world, reach distances,
   analysis times with the relative attitude and rate there), each spring's
   stroke end (`strokes`), and every trace interval the bodies' states;
4. the force pass (`sepmj.sim.nbody.forces`) writes `xfrc_applied`, at the
   velocities at the step's time (`sepmj.sim.nbody.midstep`: the leapfrog
   reading of the Euler integrators' qvel, second order), with the hinges'
   torques from their springs, dampers and tables at the step's start
   (`hingetorque`), each follower of a wake at its q_wake and each covered face
   at its factor while its weld holds (`proximity`); the tables it queried
   outside their grids are counted (`tablecount`); the worlds where the
   acceleration jumps at this time (t = 0, a weld or joint changed, a mortar)
   get the half kick (`midstep.Kicks.restart`);
5. `mj_step` advances every live world; a world whose state stops being finite,
   or that MuJoCo rejects, is marked failed with its time and reason.

Per-world values of the scenario's numeric paths (`sepmj.core.vpaths`) come as
(N,) overrides: mass properties, spring stiffness and stroke go into the
model's per-world fields; the rest (release times, torques, thrust scales,
aerodynamic scales, the separation state) into the engine's arrays.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping

import mujoco
import numpy as np

from sepmj.core import carried, vpaths
from sepmj.core.errors import SepmjError
from sepmj.core.vschema import VehicleScenario
from sepmj.sim import jitnotice, tablerange
from sepmj.sim.nbody import dref, forces, hingetorque, kernel, midstep, propellant
from sepmj.sim.nbody.build import Compiled, build
from sepmj.sim.nbody.inputs import EngineInputs
from sepmj.sim.nbody.perworld import (  # noqa: F401  (re-exported)
    PER_WORLD,
    check_per_world,
    varies_per_world,
)
from sepmj.sim.nbody.proximity import Proximity
from sepmj.sim.nbody.results import PairResult, VehicleResult
from sepmj.sim.nbody.start import EngineStart
from sepmj.sim.nbody.strokes import StrokeEnds
from sepmj.sim.nbody.tablecount import VehicleCounter
from sepmj.sim.nbody.watch import PairAttitude, PairWatch, mechanism_links, safe_distances

jitnotice.install()  # a cold numba cache says that it compiles


class VehicleEngine(EngineInputs, EngineStart):
    """N worlds of a vehicle scenario.

    Args:
        sc: the vehicle scenario (validated).
        n: number of worlds.
        overrides: named dotted path (`sepmj.core.vpaths`) -> (n,) values.
        nthread: threads of the batch (results do not depend on it).
        loop: step with the plain one-world loop (`LoopSim`) instead of the batch.
    """

    def __init__(
        self,
        sc: VehicleScenario,
        n: int = 1,
        overrides: Mapping[str, np.ndarray] | None = None,
        *,
        nthread: int = 1,
        loop: bool = False,
    ) -> None:
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        _check_carried(sc, overrides or {})
        # a carrier given with its stowed parachute inside flies as its structure
        sc = carried.structures(sc)
        known = set(vpaths.scalar_paths(sc))
        self.overrides = {}
        for p, v in (overrides or {}).items():
            if p not in known:
                raise SepmjError(f"'{p}' is not a numeric parameter of vehicle '{sc.name}'")
            a = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
            self.overrides[p] = a
        check_per_world(self.overrides)
        self.sc, self.n, self.nthread, self.loop = sc, n, nthread, loop
        self.compiled: Compiled = build(sc)

    def value(self, path: str) -> np.ndarray:
        """(N,) per-world values of a numeric path."""
        if path in self.overrides:
            return self.overrides[path]
        return np.full(self.n, float(vpaths.get_path(self.sc, path)))

    # ------------------------------------------------------------------ run

    def run(
        self,
        trace: bool = True,
        step_callback: Callable[[int, int], None] | None = None,
        inputs: list | None = None,
    ) -> VehicleResult:
        """Fly every world from t = 0 to analysis.end_after_release_s.

        Args:
            trace: keep the bodies' states every trace interval.
            step_callback: called as step_callback(k, steps) after step k (from 1; a
                campaign's progress and stop requests); it does not change results.
            inputs: a list to append each step's (eq_active, xfrc_applied) to,
                copies: what MuJoCo was given (a benchmark replays them to time
                MuJoCo alone on the same trajectory, `tools/bench_bodies.py`).
        """
        sc, c, n = self.sc, self.compiled, self.n
        m = c.model
        dt = m.opt.timestep
        sim = self._sim()
        self.initial_state(sim.qpos, sim.qvel, m)
        kicks = midstep.Kicks(sc.integration.integrator, sim.qvel, dt)
        bodies, thrusters, hinges = self._bodies(), self._thrusters(), self._hinges()
        env = self._env()
        packed = self._pack(bodies, thrusters, hinges, env)
        burns = propellant.Burns(self, sim, thrusters, packed["bodies"][1])
        springs = hingetorque.HingeTorques(self)
        h_rel0, h_axis = self._hinge_refs()
        h_angle = np.zeros((n, len(hinges)))
        mach_k = np.zeros((n, len(bodies)))
        q_k = np.zeros((n, len(bodies)))
        tab_k = np.zeros((n, len(bodies), 2))  # each body's table lookup (Mach, incidence)
        tables = VehicleCounter(sc, n, c.body)  # tables queried outside their grids
        weld_t = {w.name: self.value(f"welds.{w.name}.release_time_s") for w in sc.welds}
        # a parachute's stowage pin releases at ejection, as a weld does
        weld_t.update(
            {p.name: self.value(f"parachutes.{p.name}.eject_time_s") for p in sc.parachutes}
        )
        chutes = self._chutes()
        prox = Proximity.build(sc, c, n, self.value)  # the wakes and covered faces
        wake_k = np.ones((n, len(bodies)))  # each body's q_wake / q_inf
        ejected = np.zeros((n, len(sc.parachutes)), bool)
        t_ls = np.full((n, len(sc.parachutes)), np.inf)
        cds = np.zeros((n, len(sc.parachutes)))
        riser_prev = np.zeros((n, len(sc.parachutes)))
        j_on = {j.name: self.value(f"joints.{j.name}.engage_time_s") for j in sc.joints}
        j_off = {j.name: self.value(f"joints.{j.name}.release_time_s") for j in sc.joints}
        released_at = {name: np.full(n, np.nan) for name in list(weld_t) + list(j_off)}
        angle_released = {j.name: np.zeros(n, bool) for j in sc.joints}
        a_cfg = sc.analysis
        watch = PairWatch(
            sc, n, a_cfg, mechanism_links(sc, c),
            safe=safe_distances(sc, self.value, self.overrides), dt=dt,
        )  # fmt: skip
        attitude = PairAttitude(sc, c)
        strokes = StrokeEnds(
            [c.tendon[s.name] for s in sc.springs],
            np.stack([c.spring_length0_m[s.name] + self.value(f"springs.{s.name}.compression_m")
                      for s in sc.springs], 1) if sc.springs else np.zeros((n, 0)),
        )  # fmt: skip
        d_offs = dref.offsets(sc, c, self.value, n)  # each pair's d_rel reference points
        steps = int(round(a_cfg.end_after_release_s / dt))
        every = max(1, int(round(a_cfg.trace_interval_s / dt)))
        failed = np.zeros(n, bool)
        fail_t = np.full(n, np.nan)
        fail_reason = [""] * n
        tr: dict[str, list] = {}
        sens_adr = [int(m.sensor_adr[c.sensor[p.name]]) for p in sc.pairs]
        bid = np.array([c.body[b] for b in sc.body_names])
        events: list[tuple[float, str]] = []
        # what the force passes write besides xfrc_applied, and their fixed inputs
        work = {"packed": packed, "chutes": chutes, "mach": mach_k, "q": q_k, "tab": tab_k}
        work["cds"] = cds
        work["prox"], work["wake"] = prox, wake_k
        engaged_before = np.zeros((n, len(sc.joints)), bool)  # the last step's joints
        for k in range(steps + 1):
            t = k * dt
            # hinge angles at the step's start (the last step left the position stage
            # computed; at k = 0 every angle is 0, as built): a hinge whose angle has
            # reached its release angle is off for this step's constraints and forces
            if hinges and k > 0:
                kernel.hinge_angles(sim.xquat, packed["h_int"], h_rel0, h_axis, h_angle)
                for jk, j in enumerate(sc.joints):
                    if j.kind == "hinge" and j.release_angle_deg > 0:
                        hit = np.abs(h_angle[:, jk]) >= j.release_angle_deg
                        angle_released[j.name] |= hit
            # events: welds and joints
            eq_before = np.array(sim.eq_active, copy=True)
            for name, tr_s in weld_t.items():
                on = t < tr_s
                newly = ~on & np.isnan(released_at[name])
                released_at[name][newly] = t
                sim.eq_active[:, c.eq[name][0]] = on
            engaged = np.zeros((n, len(sc.joints)), bool)
            for jk, j in enumerate(sc.joints):
                on = (t >= j_on[j.name]) & (t < j_off[j.name]) & ~angle_released[j.name]
                newly = ~on & (t >= j_on[j.name]) & np.isnan(released_at[j.name])
                released_at[j.name][newly] = t
                for e in c.eq[j.name]:
                    sim.eq_active[:, e] = on
                engaged[:, jk] = on
            qv = kicks.velocities(sim.qvel)  # the velocities at t, the loads read them
            qv_before, ejected_before = qv, ejected.copy()  # before the mortars' kicks
            for pk, p in enumerate(sc.parachutes):  # the mortar
                newly = released_at[p.name] == t
                if newly.any():
                    if qv_before is qv:
                        qv_before = qv.copy()
                    self._mortar(sim, qv, p, np.nonzero(newly)[0])
                ejected[:, pk] = np.isfinite(released_at[p.name])
            # the last step left the state's position and velocity stages computed
            # (a persistent batch); worlds whose constraints changed redo them
            changed = np.any(sim.eq_active != eq_before, axis=1)
            if burns.active:  # the mass at the step's midpoint; the stages follow it
                changed |= burns.update(t, dt) & ~failed
            if k == 0:
                sim.forward()
            elif changed.any():
                sim.forward(ids=np.nonzero(changed)[0])
            live = ~failed
            for pk in range(len(sc.parachutes)):  # line stretch: the riser first taut
                length = sim.ten_length[:, chutes["c_int"][pk, 4]]
                riser = chutes["riser_m"][:, pk]
                taut = ejected[:, pk] & np.isinf(t_ls[:, pk]) & (length >= riser)
                if taut.any():  # the crossing, within the step (the filling clock's start)
                    grow = length - riser_prev[:, pk]
                    f = np.clip((riser - riser_prev[:, pk]) / np.where(grow > 0, grow, 1.0), 0, 1)
                    t_ls[taut, pk] = (t - dt + f * dt)[taut]
                riser_prev[:, pk] = length
            d_rel = dref.d_rel(sc, c, sim.xipos, sim.xmat, d_offs)  # (N, P)
            clear = sim.sensordata[:, sens_adr] if sc.pairs else np.zeros((n, 0))
            rel = functools.partial(attitude, sim.xmat, qv)  # the pairs' attitude, if read
            watch.update(t, d_rel, clear, live, sim.eq_active, rel)
            strokes.update(t, sim.ten_length)
            if springs.active:  # hinge springs, dampers and torque-angle tables
                springs.update(sim, qv, h_angle, packed["h_torque"])
            loads = functools.partial(self._loads, sim, t, qv, engaged, ejected, t_ls, work)
            jumped = changed & ~failed
            if k < steps and (k == 0 or jumped.any()):  # the half kick where a jumps
                # the loads a half step each side of t (a thruster's over [t - dt/2, t])
                half = (t - 0.5 * dt, 0.5 * dt)
                before = None
                if k > 0:
                    before = (eq_before, qv_before, functools.partial(
                        self._loads, sim, t, qv_before, engaged_before, ejected_before, t_ls,
                        work, *half,
                    ))  # fmt: skip
                kicks.restart(
                    sim, None if k == 0 else np.nonzero(jumped)[0],
                    functools.partial(loads, *half), before,
                )  # fmt: skip
            loads(*kicks.thrust_window(t))
            tables.update(tab_k, sim.xipos, failed)
            out = {"mach": mach_k, "q_pa": q_k}
            if trace and k % every == 0:
                self._record(tr, t, sim, qv, bid, bodies, out, d_rel, clear)
            if k == steps:
                break
            if inputs is not None:
                inputs.append(
                    (np.array(sim.eq_active, copy=True), np.array(sim.xfrc_applied, copy=True))
                )
            errors = sim.step(
                np.nonzero(~failed)[0] if failed.any() else None, stage=mujoco.mjtStage.mjSTAGE_VEL
            )
            bad = ~np.all(np.isfinite(sim.qpos), axis=1) | ~np.all(np.isfinite(sim.qvel), axis=1)
            for w in np.nonzero((bad | np.isin(np.arange(n), list(errors))) & ~failed)[0]:
                failed[w] = True
                fail_t[w] = t + dt
                fail_reason[w] = errors.get(int(w), "state not finite (diverged)")
            kicks.after_step(sim.qvel)
            engaged_before = engaged
            if step_callback is not None:
                step_callback(k + 1, steps)
        chute_names = {p.name for p in sc.parachutes}
        for name, ts in released_at.items():
            if np.isfinite(ts[0]):
                what = "ejected" if name in chute_names else "released"
                events.append((float(ts[0]), f"{name} {what}"))
        for pk, p in enumerate(sc.parachutes):
            if np.isfinite(t_ls[0, pk]):
                events.append((float(t_ls[0, pk]), f"{p.name} line stretch"))
        for sk, s in enumerate(sc.springs):
            if np.isfinite(strokes.t_end[0, sk]):
                events.append((float(strokes.t_end[0, sk]), f"{s.name} stroke end"))
        events.sort()
        watch.check_reached(steps * dt, ~failed)
        pairs = watch.results()
        frac, queried = tables.result()
        tablerange.check_strict(sc, frac, queried, failed)  # analysis.strict_tables
        arrays = {key: np.stack(v) for key, v in tr.items()} if trace else None
        return VehicleResult(
            scenario=sc,
            compiled=c,
            body_names=sc.body_names,
            pairs=pairs,
            release_time_s=released_at,
            failed=failed,
            fail_time_s=fail_t,
            fail_reason=fail_reason,
            trace=arrays,
            events=events,
            line_stretch_s={p.name: t_ls[:, pk].copy() for pk, p in enumerate(sc.parachutes)},
            table_outside_fraction=frac,
            table_queried_range=queried,
            stroke_end_s={s.name: strokes.t_end[:, sk].copy() for sk, s in enumerate(sc.springs)},
        )

    def _loads(self, sim, t, qv, engaged, ejected, t_ls, work, t0, span) -> None:
        """Every load at the state and the velocities qv (N, nv) into xfrc_applied
        (`kernel.force_pass`, `kernel.parachute_pass`); a thruster's is its mean
        over [t0, t0 + span], s."""
        packed, chutes = work["packed"], work["chutes"]
        kernel.force_pass(
            t0, span, qv, sim.xpos, sim.xipos, sim.xmat, sim.site_xpos, *packed["bodies"],
            *packed["thrusters"], packed["h_int"], packed["h_axis"], packed["h_torque"], engaged,
            *packed["env"], sim.xfrc_applied, work["mach"], work["q"], work["tab"],
            work["prox"].args(t, sim.eq_active, t_ls, chutes["c_prm"], work["wake"]),
        )  # fmt: skip
        if self.sc.parachutes:
            kernel.parachute_pass(
                t, qv, sim.xpos, sim.xipos, sim.xmat, sim.site_xpos, sim.ten_length,
                chutes["c_int"], chutes["c_prm"], ejected, t_ls, *packed["env"][:3],
                packed["env"][4], sim.xfrc_applied, work["cds"],
                work["wake"][:, work["prox"].chute_body],
            )  # fmt: skip

    def _record(self, tr, t, sim, qv, bid, bodies, out, d_rel, clear) -> None:
        """Append the trace's rows at t (qv: the velocities at t, (N, nv))."""
        n = self.n
        rots = sim.xmat.reshape(n, -1, 3, 3)
        vel = np.empty((n, len(bodies), 3))
        rates = np.zeros((n, len(bodies), 3))
        for k, b in enumerate(bodies):
            vel[:, k], rates[:, k] = forces.com_velocity(b, qv, sim.xpos, sim.xipos, rots[:, b.id])
        for key, v in (
            ("t_s", np.full(n, t)),
            ("pos_m", sim.xipos[:, bid]),
            ("origin_m", sim.xpos[:, bid]),
            ("quat_wxyz", sim.xquat[:, bid]),
            ("vel_m_s", vel),
            ("rates_rad_s", rates),
            ("mach", out["mach"]),
            ("q_pa", out["q_pa"]),
            ("d_rel_m", d_rel),
            ("clearance_m", clear),
        ):
            tr.setdefault(key, []).append(np.array(v, copy=True))


def _check_carried(sc: VehicleScenario, overrides: Mapping) -> None:
    """SepmjError for a per-world value of a mass property that holds a stowed
    parachute (`in_carrier_mass`): taking the parachute out moves the carrier's
    CG, which this engine holds the same in every world."""
    held = set()
    for p in sc.parachutes:
        if p.in_carrier_mass:
            held |= {f"bodies.{p.carrier}.", f"bodies.{p.body}.mass_kg"}
    for path in overrides:
        if any(path.startswith(h) for h in held) and (
            path.endswith("_kg") or path.endswith("_kg_m2")
        ):
            raise SepmjError(
                f"'{path}' cannot vary between worlds in the vehicle engine: a parachute "
                "stowed in the carrier's mass (in_carrier_mass) moves the carrier's CG when "
                "it is taken out, and this engine holds each CG the same in every world"
            )


def simulate(sc: VehicleScenario, *, trace: bool = True) -> VehicleResult:
    """One world of sc."""
    return VehicleEngine(sc, 1).run(trace=trace)


__all__ = ["PairResult", "VehicleEngine", "VehicleResult", "simulate"]
