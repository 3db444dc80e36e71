"""What to render and when: the frame clock, the events, one traced run."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sepmj.core.errors import SepmjError

EVENT_NAMES = {1: "bag ejection", 2: "line stretch, reefed", 3: "full inflation"}
# Sizes the layout can hold: below this the HUD and insets overlap; above,
# software GL buffers get unreasonable. Both even, for H.264.
MIN_SIZE_PX = (320, 180)
MAX_SIZE_PX = (3840, 2160)


@dataclass(frozen=True)
class RenderSpec:
    """What to render: size in pixels, frames per second, window [s after release]."""

    width: int = 1280
    height: int = 720
    fps: float = 30.0
    start_s: float | None = None
    end_s: float | None = None

    def check(self) -> None:
        """Raise SepmjError if the size or rate cannot be rendered."""
        w, h = self.width, self.height
        (w0, h0), (w1, h1) = MIN_SIZE_PX, MAX_SIZE_PX
        if w % 2 or h % 2 or not (w0 <= w <= w1 and h0 <= h <= h1):
            raise SepmjError(
                f"frame size {w}x{h} cannot be rendered: --width and --height must be even "
                f"(H.264 needs even sizes), width in [{w0}, {w1}] and height in [{h0}, {h1}]"
            )
        if not (self.fps > 0 and np.isfinite(self.fps)):
            raise SepmjError(f"--fps {self.fps:g}: must be a finite number > 0")


@dataclass(frozen=True)
class Run:
    """One traced world, as the renderer draws it.

    Attributes:
        vehicle: the run's compiled vehicle (sepmj.sim.model.Vehicle).
        tr: the trace arrays (`Trace.arrays()`), (T, N, ...) each.
        world: which of the N worlds.
        label: a name shown on the frame ("" for none), e.g. "NOMINAL".
        safe_distance_m: the safe CG-to-CG distance drawn on the strip chart, m.
    """

    vehicle: object
    tr: dict
    world: int = 0
    label: str = ""
    safe_distance_m: float = 15.0

    def sample(self, t: float) -> int:
        """Index of the trace sample at time t (s after release), the first at or after."""
        ts = self.tr["t_s"]
        return int(np.clip(np.searchsorted(ts, t - 1e-9), 0, len(ts) - 1))

    def at(self, name: str, k: int) -> np.ndarray:
        """Trace series `name` of this world at sample k."""
        return self.tr[name][k, self.world]

    def series(self, name: str) -> np.ndarray:
        """Trace series `name` of this world over time, (T, ...)."""
        return self.tr[name][:, self.world]


def frame_times(t: np.ndarray, spec: RenderSpec) -> np.ndarray:
    """Frame times within the trace's span, s after release: (F,)."""
    t0 = t[0] if spec.start_s is None else max(spec.start_s, t[0])
    t1 = t[-1] if spec.end_s is None else min(spec.end_s, t[-1])
    if t1 <= t0:
        raise SepmjError(f"empty time window [{t0:g}, {t1:g}] s")
    n = int(np.floor((t1 - t0) * spec.fps + 1e-9)) + 1
    return t0 + np.arange(n) / spec.fps


def event_times(tr: dict, res=None, world: int = 0) -> dict[str, float]:
    """Times (after release) of the events, from the trace."""
    t = tr["t_s"]
    out = {"clamp release": 0.0}
    ej = np.nonzero(tr["ejected"][:, world])[0]
    if ej.size:
        out["bag ejection"] = float(t[ej[0]])
    ph = tr["phase"][:, world]
    for code, name in ((2, "line stretch"), (3, "full inflation")):
        k = np.nonzero(ph >= code)[0]
        if k.size:
            out[name] = float(t[k[0]])
    return out


def event_label(run: Run, k: int, fps: float) -> str:
    """The current event at sample k, as the HUD names it."""
    phase = int(run.at("phase", k))
    t = float(run.tr["t_s"][k])
    if phase in EVENT_NAMES:
        return EVENT_NAMES[phase]
    if t < 0:
        return "clamped"
    if t < 0.5 / fps:
        return "clamp release"
    return "spring stroke" if run.at("spring_force", k) > 0 else "free flight"
