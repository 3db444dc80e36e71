"""`simulate`: one separation, its summary and each body's trajectory as arrays.

`sepmj simulate` runs through `run_simulation` too, so the command's
summary.json and `simulate(...).summary` are one computation.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sepmj.api.scenarios import AnyScenario, resolve_scenario

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# The paper case's trace (`sepmj.sim.outputs`) by the API's names, which carry
# their units: trace key -> (API key, unit).
PAPER_SERIES = {
    "booster_pos": ("booster.pos_m", "m"),
    "booster_quat": ("booster.quat_wxyz", "1"),
    "booster_vel": ("booster.vel_m_s", "m/s"),
    "payload_pos": ("payload.pos_m", "m"),
    "payload_quat": ("payload.quat_wxyz", "1"),
    "payload_vel": ("payload.vel_m_s", "m/s"),
    "chute_pos": ("chute.pos_m", "m"),
    "chute_vel": ("chute.vel_m_s", "m/s"),
    "riser_attach": ("payload.riser_attach_pos_m", "m"),
    "mach_booster": ("booster.mach", "1"),
    "mach_payload": ("payload.mach", "1"),
    "q_booster": ("booster.q_pa", "Pa"),
    "q_payload": ("payload.q_pa", "Pa"),
    "alpha_booster": ("booster.alpha_rad", "rad"),
    "alpha_payload": ("payload.alpha_rad", "rad"),
    "drag_booster": ("booster.axial_force_n", "N"),
    "drag_payload": ("payload.axial_force_n", "N"),
    "thrust": ("booster.thrust_n", "N"),
    "chute_drag": ("chute.drag_n", "N"),
    "chute_cd_s": ("chute.cd_s_m2", "m^2"),
    "d_rel": ("booster-payload.d_rel_m", "m"),
    "rel_pos": ("booster-payload.rel_pos_m", "m"),
    "clearance": ("booster-payload.clearance_m", "m"),
    "spring_force": ("spring_force_n", "N"),
    "riser_tension": ("riser_tension_n", "N"),
    "phase": ("phase", "1"),
    "released": ("released", "1"),
    "ejected": ("ejected", "1"),
}

# A vehicle's trace (`sepmj.sim.nbody.results.VehicleResult`): per body and per pair.
VEHICLE_BODY_SERIES = {
    "pos_m": "m",
    "origin_m": "m",
    "quat_wxyz": "1",
    "vel_m_s": "m/s",
    "rates_rad_s": "rad/s",
    "mach": "1",
    "q_pa": "Pa",
}
VEHICLE_PAIR_SERIES = {"d_rel_m": "m", "clearance_m": "m"}


@dataclass(frozen=True)
class BodyTrajectory:
    """One body's traced time series (world frame: the launch site's on the flat
    Earth, ECI on the WGS-84 one).

    Attributes:
        name: the body's name ("booster", "payload", "chute" in the paper case).
        t_s: (T,) sample times, s (`SimulationResult.t_s`).
        pos_m: (T, 3) position, m: the CG (a paper-case stage's frame origin is
            its CG; the chute is a point mass).
        vel_m_s: (T, 3) CG velocity, m/s.
        quat_wxyz: (T, 4) body-to-world attitude quaternion, scalar first; None
            for the paper case's chute (a point mass).
        series: every (T, ...) array of this body by its name with its unit's
            suffix (`units` gives the unit), e.g. "mach", "q_pa", "rates_rad_s".
        units: series key -> unit ("m", "m/s", "rad", "Pa", "N", "1", ...).
    """

    name: str
    t_s: np.ndarray
    pos_m: np.ndarray
    vel_m_s: np.ndarray
    quat_wxyz: np.ndarray | None
    series: dict[str, np.ndarray]
    units: dict[str, str]


@dataclass(frozen=True)
class SimulationResult:
    """One separation: summary, time series by body and by pair, units.

    Attributes:
        scenario: the validated scenario that ran.
        summary: the summary, exactly summary.json of `sepmj simulate`.
        failed: whether the run diverged (summary["fail_reason"] says how).
        t_s: (T,) sample times, s: after clamp release in the paper format, on
            the run's clock in the vehicle format.
        bodies: body name -> its `BodyTrajectory`.
        pairs: pair name "a-b" -> {"d_rel_m": (T,) CG-to-CG distance, m,
            "clearance_m": (T,) surface-to-surface distance, m; the paper
            case's "booster-payload" also has "rel_pos_m": (T, 3), m}.
        series: every traced array, "t_s" too, by a key that ends in its unit
            ("booster.pos_m", "booster-payload.d_rel_m", "riser_tension_n").
        units: series key -> unit.
        run: the engine's own result (`sepmj.sim.engine.RunResult` or
            `sepmj.sim.nbody.results.VehicleResult`), world axis of length 1.
        model: the compiled model (`sepmj.sim.model.Vehicle` or the vehicle's
            `sepmj.sim.nbody.build.Compiled`), for the recording and renders.
    """

    scenario: AnyScenario
    summary: dict[str, Any]
    failed: bool
    t_s: np.ndarray
    bodies: dict[str, BodyTrajectory]
    pairs: dict[str, dict[str, np.ndarray]]
    series: dict[str, np.ndarray]
    units: dict[str, str]
    run: Any = field(repr=False)
    model: Any = field(repr=False)

    def plot(self, path: str | Path | None = None) -> Figure:
        """Distances of each pair against time, with the safe distance, and the
        bodies' paths relative to the first body (x against z, m).

        Args:
            path: also save the figure there (PNG, ...).

        Returns:
            The matplotlib Figure.
        """
        from sepmj.views import notebook

        a = self.scenario.analysis
        return notebook.simulation_figure(
            self.t_s,
            self.pairs,
            {k: b.pos_m for k, b in self.bodies.items()},
            safe_distance_m=a.safe_distance_m,
            title=self.scenario.name,
            time_label="time after release [s]" if self.scenario_format == "paper" else "time [s]",
            path=path,
        )

    @property
    def scenario_format(self) -> str:
        """The scenario's format: "paper" (booster, payload, parachute) or
        "vehicle" ([[bodies]])."""
        return "vehicle" if hasattr(self.scenario, "bodies") else "paper"


def simulate(scenario: AnyScenario | str | Path | None = None) -> SimulationResult:
    """Simulate one separation, as `sepmj simulate` does.

    Args:
        scenario: a scenario object (`load`; one changed with
            `dataclasses.replace` is validated first, as `--set` would be:
            `check`), or a packaged name or a file's path (None: "paper").

    Returns:
        A `SimulationResult`: the summary (summary.json), each body's
        trajectory and each pair's distances as arrays with their units.

    Raises:
        SepmjError: bad input (the message `sepmj simulate` prints), e.g. a
            ScenarioError for a non-physical value, or a table queried outside
            its grid with analysis.strict_tables.
    """
    return run_simulation(resolve_scenario(scenario))


def with_engine(s: dict, sc) -> dict:
    """summary s with `engine` (which flew the run) after its description, and
    `engine_note` when the scenario's overrides moved it (`sepmj.api.engines`)."""
    from sepmj.api.engines import engine_change, engine_name

    out: dict = {}
    for k, v in s.items():
        out[k] = v
        if k == "description":
            out["engine"] = engine_name(sc)
            note = engine_change(sc)
            if note:
                out["engine_note"] = note
    return out


def run_simulation(
    sc: AnyScenario, inputs: Mapping[str, np.ndarray] | None = None
) -> SimulationResult:
    """`simulate` of a validated scenario; inputs: dotted path -> (1,) values of
    numeric leaves for this run (a campaign sample or a design point, as
    `sepmj simulate --from` replays them)."""
    from sepmj.sim.mjlog import quiet_mujoco

    quiet_mujoco()  # MuJoCo's warnings are data of the result, as on the command line
    if hasattr(sc, "bodies"):
        return _vehicle(sc, inputs)
    from sepmj.sim import engine
    from sepmj.views import summary

    eng = engine.Engine(sc, 1, inputs or {}, nthread=1)
    res = eng.run(trace=True)
    s = with_engine(summary.summarize(res, sc), sc)
    tr = res.trace.arrays()
    t = tr.pop("t_s")
    series: dict[str, np.ndarray] = {"t_s": t}
    units = {"t_s": "s"}
    for key, v in tr.items():
        name, unit = PAPER_SERIES.get(key, (key, "1"))
        series[name] = v[:, 0]
        units[name] = unit
    bodies = {}
    for b in ("booster", "payload", "chute"):
        mine = {k.split(".", 1)[1]: v for k, v in series.items() if k.startswith(b + ".")}
        bodies[b] = BodyTrajectory(
            name=b,
            t_s=t,
            pos_m=mine["pos_m"],
            vel_m_s=mine["vel_m_s"],
            quat_wxyz=mine.get("quat_wxyz"),
            series=mine,
            units={k: units[f"{b}.{k}"] for k in mine},
        )
    pair = {k.split(".", 1)[1]: v for k, v in series.items() if k.startswith("booster-payload.")}
    return SimulationResult(
        scenario=sc,
        summary=s,
        failed=bool(res.failed[0]),
        t_s=t,
        bodies=bodies,
        pairs={"booster-payload": pair},
        series=series,
        units=units,
        run=res,
        model=eng.vehicle,
    )


def _vehicle(sc, inputs) -> SimulationResult:
    from sepmj.sim.nbody.engine import VehicleEngine
    from sepmj.views import vsummary

    res = VehicleEngine(sc, 1, inputs or {}).run(trace=True)
    s = with_engine(vsummary.summarize(res), sc)
    tr = res.trace
    t = tr["t_s"][:, 0]
    series: dict[str, np.ndarray] = {"t_s": t}
    units = {"t_s": "s"}
    bodies = {}
    for k, b in enumerate(res.body_names):
        mine = {key: tr[key][:, 0, k] for key in VEHICLE_BODY_SERIES if key in tr}
        bodies[b] = BodyTrajectory(
            name=b,
            t_s=t,
            pos_m=mine["pos_m"],
            vel_m_s=mine["vel_m_s"],
            quat_wxyz=mine["quat_wxyz"],
            series=mine,
            units={key: VEHICLE_BODY_SERIES[key] for key in mine},
        )
        for key, v in mine.items():
            series[f"{b}.{key}"] = v
            units[f"{b}.{key}"] = VEHICLE_BODY_SERIES[key]
    pairs = {}
    for k, p in enumerate(res.pairs):
        pairs[p.name] = {key: tr[key][:, 0, k] for key in VEHICLE_PAIR_SERIES}
        for key, v in pairs[p.name].items():
            series[f"{p.name}.{key}"] = v
            units[f"{p.name}.{key}"] = VEHICLE_PAIR_SERIES[key]
    return SimulationResult(
        scenario=sc,
        summary=s,
        failed=bool(res.failed[0]),
        t_s=t,
        bodies=bodies,
        pairs=pairs,
        series=series,
        units=units,
        run=res,
        model=res.compiled,
    )
