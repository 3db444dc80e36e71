"""The batch engine: N worlds of one compiled model, stepped in lockstep.

One engine serves every run count: a nominal run is a batch of one, FOSM a batch
of 2n+1, Monte Carlo a batch of N. Its parts, each a module of its own:

* `sepmj.sim.setup`: per-world parameters and model values, the initial state;
* `sepmj.sim.events`: clamp release, bag ejection, line stretch;
* `sepmj.sim.stepforces`: every load of every world in one compiled pass;
* `sepmj.sim.outputs`: what a run measures, and where the clearance sensor runs;
* `sepmj.sim.screen`: divergence and MuJoCo warnings as per-world failures.

Each step:

1. `sepmj.sim.kinematics` gives positions, force sites and tendon lengths in
   closed form from qpos;
2. events fire;
3. the force pass writes the loads to `xfrc_applied` at each body's CoM;
4. the outputs are measured;
5. `mujoco.batch.Batch.step` advances all live worlds in C on a thread pool,
   and the screen marks the worlds that failed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import mujoco
import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario, replace_path
from sepmj.physics.aero import AeroTable
from sepmj.sim import gates, jitnotice, kinematics, measures, setup, stepforces, tablerange
from sepmj.sim.events import Events
from sepmj.sim.model import Vehicle, build
from sepmj.sim.outputs import Outputs
from sepmj.sim.results import RunResult, Trace
from sepmj.sim.screen import after_step, mark_failures
from sepmj.sim.setup import MODEL_PATHS, STRUCTURAL_PATHS
from sepmj.sim.sims import BatchSim, LoopSim

jitnotice.install()  # a cold numba cache says that it compiles

__all__ = ["CLEARANCE_CUTOFF_M", "Engine", "RunResult", "Trace", "simulate"]

# Clearance sensor cutoff when not tracing. Clearances above it read as the
# cutoff, which cannot change the reported minima: the clearance at the end of
# the spring stroke is about the 0.1 m spring stroke, far below the cutoff.
CLEARANCE_CUTOFF_M = 2.0

# Collision runs only where a contact can exist (see the loop): MuJoCo makes a
# contact only between geoms closer than their margin, and d_rel - r_sum is a
# lower bound on the clearance. The slack covers round-off between sepmj's
# kinematics and MuJoCo's (1e-12 m) many times over.
CONTACT_GATE_SLACK_M = 0.01


class Engine:
    """N worlds of a scenario on one `mujoco.batch.Batch`.

    Args:
        sc: the scenario (validated).
        n: number of worlds.
        overrides: dotted path -> (n,) per-world values of numeric leaves.
        nthread: threads of the batch (0: all CPUs). Results do not depend on it.
        vehicle: a compiled vehicle of sc, to reuse.
    """

    def __init__(
        self,
        sc: Scenario,
        n: int = 1,
        overrides: Mapping[str, np.ndarray] | None = None,
        *,
        nthread: int = 0,
        vehicle: Vehicle | None = None,
    ) -> None:
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        overrides = {k: np.asarray(v, dtype=float) for k, v in (overrides or {}).items()}
        for p, v in overrides.items():
            if v.shape not in ((n,), ()):
                raise ValueError(f"override '{p}' has shape {v.shape}, expected ({n},)")
            if p in STRUCTURAL_PATHS and np.ptp(np.broadcast_to(v, (n,))) > 0:
                raise SepmjError(f"'{p}' changes the geometry: it cannot vary between worlds")
        structural = {p: v for p, v in overrides.items() if p in STRUCTURAL_PATHS}
        for p, v in structural.items():
            sc = replace_path(sc, p, float(np.broadcast_to(v, (n,))[0]))
        self.scenario = sc
        self.n = n
        self.vehicle = vehicle if vehicle is not None and not structural else build(sc)
        self._layout = kinematics.Layout.of(self.vehicle.model, tuple(self.vehicle.site.values()))
        self._clearance_sensor = mujoco.mj_name2id(
            self.vehicle.model, mujoco.mjtObj.mjOBJ_SENSOR, "clearance"
        )
        self.p = setup.batched_scenario(sc, overrides, n)
        self.nthread = nthread
        self._model_overrides = {k: v for k, v in overrides.items() if k in MODEL_PATHS}
        self.aero_b = AeroTable.from_scenario(sc.aero.booster)
        self.aero_p = AeroTable.from_scenario(sc.aero.payload)
        self.wind_tab, self.environment = setup.environment(sc)

    def apply_model_values(self, b) -> dict[str, np.ndarray]:
        """Write the per-world model fields into sim b, and read every one back."""
        return setup.apply_model_values(
            b, self.vehicle, self.scenario, self.p, self._model_overrides
        )

    def initial_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Place the clamped stack at the separation state, every world, in place."""
        setup.initial_state(qpos, qvel, self.vehicle, self.scenario, self.p, self.wind_tab)

    def stow(self, b, model_values: dict[str, np.ndarray]) -> None:
        """Carry the stowed parachute in the payload body, every world (`setup.stow`)."""
        setup.stow(b, self.vehicle, model_values)

    def unstow(self, b, model_values: dict[str, np.ndarray], ids: np.ndarray) -> None:
        """Bag ejection's model change in worlds ids (`setup.unstow`)."""
        setup.unstow(b, self.vehicle, model_values, ids)

    def _split(self, i: int, mass_kg, inertia, chute_kg):
        """World i's payload structure less its stowed parachute (`setup.split`)."""
        return setup.split(self.vehicle, i, mass_kg, inertia, chute_kg)

    def force_inputs(self, model_values: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """The force pass's per-world parameters (N, ncol) and model ids."""
        return setup.force_inputs(self.vehicle, self.p, model_values)

    # diverging worlds overflow before they are caught and marked failed
    @np.errstate(over="ignore", invalid="ignore")
    def run(
        self,
        *,
        trace: bool = False,
        grid_interval_s: float = 0.05,
        step_callback=None,
        reference: bool = False,
    ) -> RunResult:
        """Simulate every world from separation to the end of the analysis.

        Args:
            trace: keep time series (for recordings and plots; small N only).
            grid_interval_s: spacing of the d_rel grid kept for every world, s.
            step_callback: called as f(step, nsteps) after each step (progress).
            reference: step with the plain one-MjData-per-world loop instead of
                the batch (the reference the batch is tested against).

        Returns:
            The run's outputs.
        """
        sc, v, n = self.scenario, self.vehicle, self.n
        m = v.model
        dt = float(m.opt.timestep)
        sim = (LoopSim if reference else BatchSim)(m, n, self.nthread)
        model_values = self.apply_model_values(sim)
        self.stow(sim, model_values)
        if not trace:
            # Readings above the cutoff come back as the cutoff; MuJoCo skips the
            # geom pairs whose bounding spheres are farther apart, the bulk of
            # the sensor's cost. Exact for the minima: see CLEARANCE_CUTOFF_M.
            sim.field("sensor_cutoff")[:, self._clearance_sensor] = CLEARANCE_CUTOFF_M
        qpos, qvel = sim.qpos, sim.qvel
        eq, xfrc = sim.eq_active, sim.xfrc_applied
        self.initial_state(qpos, qvel)
        eq[:, v.eq["clamp"]] = 1.0
        sens = sim.sensordata
        # a copy: bag ejection moves the payload's CoM (written to the model too)
        body_ipos = np.array(
            np.broadcast_to(sim.field_values("body_ipos"), (n, m.nbody, 3)), dtype=float
        )
        kin_buf = kinematics.empty(self._layout, n)
        kin = kinematics.kinematics(self._layout, qpos, body_ipos)
        warn = sim.warning
        r_sum = setup.bounding_radii(v)
        sel = (m.geom_contype | m.geom_conaffinity) > 0
        contact_gate = 2 * float(np.max(m.geom_margin[sel], initial=0.0)) + CONTACT_GATE_SLACK_M
        contact_world_steps = 0
        half_dt = 0.5 * dt
        acc_prev = np.zeros(qvel.shape)
        qvel_before = np.zeros(qvel.shape)
        qv = qvel + half_dt * acc_prev  # the velocities at t, qvel + a dt/2 (see the loop)
        sensor_world_steps = 0
        t_end = sc.clamp.release_time_s + sc.analysis.end_after_release_s
        nsteps = int(math.ceil(t_end / dt - 1e-9))

        ib, ip, ic = v.body["booster"], v.body["payload"], v.body["chute"]
        s_stow = v.site["payload_chute_stowage"]
        meas = measures.for_run(sc, self.p, n, dt)
        cutoff = sim.field("sensor_cutoff")[:, self._clearance_sensor]
        base_cutoff = cutoff.copy()
        ev = Events.start(v, self.p, model_values, dt, kin.ten_length[:, v.tendon["riser"]])
        out = Outputs(
            sc,
            v,
            model_values,
            dt,
            kin.ten_length[:, v.tendon["spring"]],
            nsteps,
            trace=trace,
            grid_interval_s=grid_interval_s,
        )
        failed = np.zeros(n, bool)
        sensor_on, contact_on, constraint_on = (np.zeros(n, bool) for _ in range(3))
        fail_reason = [""] * n
        fail_time = np.full(n, np.nan)
        warn_prev = warn[:, :, 0].sum(axis=1).astype(np.int64)
        warned = np.zeros(n, bool)
        prm, idx = self.force_inputs(model_values)
        dofs = tuple(
            int(idx[stepforces.IDX_NAMES.index(f"dof_{b}")]) for b in ("booster", "payload")
        )
        envk = self.environment
        diag = np.zeros((n, len(stepforces.OUT_COLUMNS)))
        tables = tablerange.Counter(sc, n)

        for k in range(nsteps + 1):
            t = k * dt
            # the stowed parachute rides at its stowage point (its mass is in
            # the payload body; its slides carry no force until ejection)
            kin = kinematics.positions(
                self._layout, qpos, body_ipos, kin_buf, ~ev.ejected, ic, s_stow
            )
            # The clearance sensor, and collision (the position stage's
            # largest part), run only where they can matter at this step's
            # positions, which are the ones mj_step collides (`sim.gates`).
            # With the clamp released and no contact possible no equality is
            # active either, and the whole constraint pipeline goes off too.
            # The sensor runs inside the step, which reads it at its start
            # state, these positions: its reading is measured after the step.
            n_sensed, n_contact = gates.step_gates(
                kin.xpos, ib, ip, r_sum, ev.released, failed, out.done_stroke,
                out.min_clear_after, trace, contact_gate, sensor_on, contact_on, constraint_on,
            )  # fmt: skip
            n_forced = 0
            if meas.needs_sensor(k):  # exact clearances at analysis times and in windows
                n_forced = meas.force_sensor(k, kin.xpos, ib, ip, r_sum, failed, sensor_on, cutoff)
                if n_forced:
                    n_sensed = int(np.count_nonzero(sensor_on))
            sim.set_gates(sensor_on, contact_on, constraint_on)
            sensor_world_steps += n_sensed
            contact_world_steps += n_contact

            ev.release(k, eq)
            e = ev.ejecting(k, failed)
            if e.size:
                ev.eject(e, qvel, qv, kin.xmat, kin.xpos, kin.site_xpos)
                qv[e] = qvel[e] + half_dt * acc_prev[e]
                self.unstow(sim, model_values, e)
                body_ipos[e, ip] = sim.field("body_ipos")[e, ip]
                # the split payload's CoM (xipos) for this step's loads
                kin = kinematics.kinematics(self._layout, qpos, body_ipos, kin_buf)
            ev.line_stretch(t, dt, kin.ten_length[:, v.tendon["riser"]])

            # Leapfrog reading of MuJoCo's semi-implicit Euler: the stored qvel
            # is the half-step velocity v(t - dt/2), so the velocity at t is
            # qv = qvel + a dt/2, with a the last step's acceleration (made by
            # the screen after each step; above for the ejected worlds). Forces
            # use it, which makes positions second-order accurate (see the
            # half kick).
            stepforces.loads(
                t, qv, kin, ev.released, ev.ejected, ev.t_ls, prm, idx, envk,
                self.aero_b, self.aero_p, xfrc, diag,
            )  # fmt: skip
            meas.rates(k, kin.xmat, qv, ib, ip, *dofs)  # qv: v(t), before the step
            tables.update(diag, failed)  # tables queried outside their grids
            restart = e if k else None
            if k == 0 or restart.size:
                # The half kick: start the stored velocity at v(t) - a(t+) dt/2,
                # a(t+) from mj_forward with the loads just written, so that
                # the step lands on v(t + dt/2). At t = 0 for every world; again
                # at bag ejection, where the acceleration jumps (the mortar
                # kick, the stage's split, the bag's drag): leapfrog across a
                # jump in a at a grid point without this restart leaves a
                # velocity error dt/2 (a+ - a-), a first-order error in
                # everything after.
                sim.forward(acc=True, ids=restart)
                rows = slice(None) if restart is None else restart
                a0 = sim.qacc[rows]
                a0 = np.where(np.isfinite(a0), a0, 0.0)
                qvel[rows] = qv[rows] - half_dt * a0
                acc_prev[rows] = a0
                qvel_before[rows] = qvel[rows]

            n_failed = int(np.count_nonzero(failed))
            if k == nsteps or n_failed == n:  # no step follows: sense here
                if n_sensed:
                    sim.sense(np.nonzero(sensor_on)[0])
                clear = np.where(sensor_on, sens[:, v.clearance_adr], np.inf)
                out.record(k, t, kin, clear, ev, diag)
                meas.record(k, t, kin.xpos, kin.xmat, ib, ip, clear, ev.released)
                break

            errors = sim.step(None if n_failed == 0 else np.nonzero(~failed)[0])
            finite, new_warning = after_step(
                qpos, qvel, qvel_before, dt, acc_prev, warn, warn_prev, failed, warned, qv
            )
            mark_failures(
                errors, finite, new_warning, qpos, qvel, acc_prev, warn,
                failed, warned, fail_reason, fail_time, t, dt,
            )  # fmt: skip
            # step k's measurements: its clearance was sensed in the step (not
            # in worlds that failed in it, whose readings may be of a reset)
            clear = np.where(sensor_on & ~failed, sens[:, v.clearance_adr], np.inf)
            out.record(k, t, kin, clear, ev, diag)
            meas.record(k, t, kin.xpos, kin.xmat, ib, ip, clear, ev.released)
            if n_forced:
                cutoff[:] = base_cutoff
            if step_callback is not None:
                step_callback(k + 1, nsteps)

        res = out.result(ev, failed, fail_reason, fail_time, model_values, sensor_world_steps)
        frac, queried = tables.result()
        tablerange.check_strict(sc, frac, queried, failed)  # analysis.strict_tables
        return dataclasses.replace(
            res,
            contact_world_steps=contact_world_steps,
            table_outside_fraction=frac,
            table_queried_range=queried,
            **meas.results(failed),
        )


def simulate(sc: Scenario, *, trace: bool = True, nthread: int = 1) -> RunResult:
    """The nominal run: a batch of one through the same engine."""
    return Engine(sc, 1, nthread=nthread).run(trace=trace)
