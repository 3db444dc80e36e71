"""Two ways to step N worlds of one model behind one interface.

`BatchSim` is the fast path: `mujoco.batch.Batch`, stepping every world in C on
a thread pool, with live (N, ...) views of MjData fields. `LoopSim` is the
plain reference: one MjModel copy and one MjData per world, `mj_step` in a
Python loop. The engine runs on either; tests check they agree bit for bit
(the `py_rollout` pattern of MuJoCo's rollout tests).

Both expose the same (N, ...) arrays: writable state and inputs `qpos`, `qvel`,
`eq_active`, `xfrc_applied`; derived fields `xpos`, `xipos`, `xmat`, `xquat`,
`site_xpos`, `ten_length`, `ten_velocity`, `sensordata`, current at the state
(position and velocity stages; `qacc` is the last step's); and `warning`
(N, mjNWARNING, 2).
"""

from __future__ import annotations

import copy

import mujoco
import numba
import numpy as np
from mujoco import batch as mjbatch

DERIVED = (
    "xpos",
    "xipos",
    "xmat",
    "xquat",
    "site_xpos",
    "ten_length",
    "ten_velocity",
    "sensordata",
    "qacc",
)
INPUTS = ("qpos", "qvel", "eq_active", "xfrc_applied")
VEL = mujoco.mjtStage.mjSTAGE_VEL
SENSOR_OFF = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
CONTACT_OFF = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
CONSTRAINT_OFF = int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)


@numba.njit(cache=True, nogil=True)
def gate_flags(flags, sensor_on, contact_on, constraint_on):
    """Set the sensor, contact and constraint disable bits per world, in place.

    Args:
        flags: (N,) int, mjtDisableBit flags, written.
        sensor_on, contact_on, constraint_on: (N,) bool; off sets mjDSBL_SENSOR,
            mjDSBL_CONTACT and mjDSBL_CONSTRAINT (no sensors, no collision, no
            constraint pipeline at all).
    """
    for w in range(flags.shape[0]):
        f = flags[w] & ~(SENSOR_OFF | CONTACT_OFF | CONSTRAINT_OFF)
        if not sensor_on[w]:
            f |= SENSOR_OFF
        if not contact_on[w]:
            f |= CONTACT_OFF
        if not constraint_on[w]:
            f |= CONSTRAINT_OFF
        flags[w] = f


class BatchSim:
    """N worlds on `mujoco.batch.Batch` (persistent MjData per world).

    Args:
        model: the compiled model.
        n: number of worlds.
        nthread: threads (0: all CPUs); results do not depend on it.
        persistent: a persistent batch: a step with stage=VEL leaves the new
            state's position and velocity stages computed, and the next step
            continues from them (the vehicle engine; `step`).
    """

    def __init__(
        self, model: mujoco.MjModel, n: int, nthread: int = 0, persistent: bool = False
    ) -> None:
        self.model, self.n = model, n
        self.b = mjbatch.Batch(model, n, nthread=nthread, persistent=persistent)
        self.b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        for name in INPUTS + DERIVED:
            setattr(self, name, self.b.bind(name))
        self.warning = self.b.warning
        self._flags = None

    def field(self, name: str) -> np.ndarray:
        """Writable per-world model values, (N, ...) (`Batch.expand`)."""
        return self.b.expand(name)

    def field_values(self, name: str) -> np.ndarray:
        """Per-world model values, (N, ...), read back from the batch."""
        e = self.b.expanded(name)
        base = getattr(self.model, name)
        return e if e is not None else np.broadcast_to(base, (self.n,) + np.shape(base))

    def set_const(self) -> None:
        self.b.set_const()

    def _flag_array(self) -> np.ndarray:
        if self._flags is None:
            self._flags = self.b.expand("opt.disableflags")
        return self._flags

    def set_sensors(self, on: np.ndarray) -> None:
        """Enable the sensor stage in the worlds where `on` (N,) is true."""
        f = self._flag_array()
        f[:] = np.where(on, f & ~SENSOR_OFF, f | SENSOR_OFF)

    def set_gates(
        self, sensor_on: np.ndarray, contact_on: np.ndarray, constraint_on: np.ndarray
    ) -> None:
        """Sensors, collision, and the whole constraint pipeline of the next step,
        on or off per world, (N,) bool. The step's sensors read its start state."""
        gate_flags(self._flag_array(), sensor_on, contact_on, constraint_on)

    def forward(self, acc: bool = False, ids: np.ndarray | None = None) -> None:
        """Recompute derived fields at the current state (acc: through mj_forward).

        ids: the worlds to recompute (None: all).
        """
        self.b.forward(ids=ids, stage=mujoco.mjtStage.mjSTAGE_ACC if acc else VEL)

    def sense(self, ids: np.ndarray) -> None:
        """Position stage and its sensors at the current state, worlds `ids` only."""
        on = np.zeros(self.n, bool)
        on[ids] = True
        self.set_sensors(on)
        self.b.forward(ids=ids, stage=mujoco.mjtStage.mjSTAGE_POS)
        self.set_sensors(np.zeros(self.n, bool))

    def step(
        self, ids: np.ndarray | None, stage: int = mujoco.mjtStage.mjSTAGE_NONE
    ) -> dict[int, str]:
        """One mj_step of the worlds `ids` (None: all); errors by world.

        With stage NONE, derived fields are NOT recomputed at the new state
        (sepmj.sim.kinematics gives what the engine needs, `sense` the sensors);
        with stage VEL they are, sensors included, as mj_step1 does (and a
        persistent batch's next step starts from them).
        """
        try:
            self.b.step(ids=ids, stage=stage)
        except mjbatch.SimulationError as e:
            return {int(i): self.b.error(int(i)) for i in np.asarray(e.ids)}
        return {}


class LoopSim:
    """The plain reference: a Python loop over one MjData per world."""

    def __init__(
        self, model: mujoco.MjModel, n: int, nthread: int = 0, persistent: bool = False
    ) -> None:
        del nthread, persistent
        self.model, self.n = model, n
        self.models = [copy.deepcopy(model) for _ in range(n)]
        self.datas = [mujoco.MjData(m) for m in self.models]
        d0 = self.datas[0]
        for name in INPUTS + DERIVED:
            setattr(self, name, np.zeros((n,) + np.shape(getattr(d0, name))))
        self.warning = np.zeros((n, len(d0.warning), 2))
        self._fields: dict[str, np.ndarray] = {}
        self._dflags = np.full(n, int(model.opt.disableflags), dtype=np.int64)
        self._pull()

    def field(self, name: str) -> np.ndarray:
        if name not in self._fields:
            self._fields[name] = np.stack([self._get(m, name) for m in self.models])
        return self._fields[name]

    def field_values(self, name: str) -> np.ndarray:
        return np.stack([self._get(m, name) for m in self.models])

    @staticmethod
    def _get(m: mujoco.MjModel, name: str) -> np.ndarray:
        if name.startswith("opt."):
            return np.asarray(getattr(m.opt, name[4:]))
        return np.array(getattr(m, name))

    def _push_fields(self) -> None:
        for name, arr in self._fields.items():
            for m, row in zip(self.models, arr, strict=True):
                if name.startswith("opt."):
                    setattr(m.opt, name[4:], type(getattr(m.opt, name[4:]))(row))
                else:
                    getattr(m, name)[...] = row

    def set_const(self) -> None:
        self._push_fields()
        for m, d in zip(self.models, self.datas, strict=True):
            mujoco.mj_setConst(m, d)

    def set_sensors(self, on: np.ndarray) -> None:
        f = self._dflags
        f[:] = np.where(on, f & ~SENSOR_OFF, f | SENSOR_OFF)
        self._push_flags()

    def set_gates(
        self, sensor_on: np.ndarray, contact_on: np.ndarray, constraint_on: np.ndarray
    ) -> None:
        gate_flags(self._dflags, sensor_on, contact_on, constraint_on)
        self._push_flags()

    def _push_flags(self) -> None:
        for m, f in zip(self.models, self._dflags, strict=True):
            m.opt.disableflags = int(f)

    def _push(self) -> None:
        self._push_fields()
        self._push_flags()
        for i, d in enumerate(self.datas):
            d.qpos[:] = self.qpos[i]
            d.qvel[:] = self.qvel[i]
            d.eq_active[:] = self.eq_active[i]
            d.xfrc_applied[:] = self.xfrc_applied[i]

    def _pull(self) -> None:
        for i, d in enumerate(self.datas):
            for name in INPUTS + DERIVED:
                getattr(self, name)[i] = getattr(d, name)
            for j, w in enumerate(d.warning):
                self.warning[i, j] = (w.number, w.lastinfo)

    def forward(self, acc: bool = False, ids: np.ndarray | None = None) -> None:
        self._push()
        for i in range(self.n) if ids is None else ids:
            m, d = self.models[i], self.datas[i]
            if acc:
                mujoco.mj_forward(m, d)
            else:
                mujoco.mj_fwdPosition(m, d)
                mujoco.mj_sensorPos(m, d)
                mujoco.mj_fwdVelocity(m, d)
                mujoco.mj_sensorVel(m, d)
        self._pull()

    def sense(self, ids: np.ndarray) -> None:
        self._push()
        for i in ids:
            m, d = self.models[i], self.datas[i]
            m.opt.disableflags = int(self._dflags[i]) & ~SENSOR_OFF
            mujoco.mj_fwdPosition(m, d)
            mujoco.mj_sensorPos(m, d)
            m.opt.disableflags = int(self._dflags[i]) | SENSOR_OFF
        self._dflags |= SENSOR_OFF
        self._pull()

    def step(
        self, ids: np.ndarray | None, stage: int = mujoco.mjtStage.mjSTAGE_NONE
    ) -> dict[int, str]:
        self._push()
        errors = {}
        for i in range(self.n) if ids is None else ids:
            m, d = self.models[i], self.datas[i]
            try:
                mujoco.mj_step(m, d)
                if int(stage) >= int(mujoco.mjtStage.mjSTAGE_VEL):
                    mujoco.mj_fwdPosition(m, d)
                    mujoco.mj_sensorPos(m, d)
                    mujoco.mj_fwdVelocity(m, d)
                    mujoco.mj_sensorVel(m, d)
            except mujoco.FatalError as e:
                errors[int(i)] = str(e)
        self._pull()
        return errors
