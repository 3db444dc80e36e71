"""PNG plots of a single run (consumers of results only)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def relative_distance(trace: dict, path: Path, safe_distance_m: float, world: int = 0) -> Path:
    """d_rel against time after release, with the safe line (paper Fig. 2b)."""
    t, d = trace["t_s"], trace["d_rel"][:, world]
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    ax.plot(t, d, lw=2, label="d_rel (CG to CG)")
    ax.plot(t, trace["clearance"][:, world], lw=1, ls="--", label="surface clearance")
    ax.axhline(safe_distance_m, color="r", lw=1, label=f"safe distance {safe_distance_m:g} m")
    ej = np.nonzero(trace["ejected"][:, world])[0]
    if ej.size:
        ax.axvline(t[ej[0]], color="0.5", lw=0.8, ls=":", label="bag ejection")
    ax.set_xlabel("time after separation [s]")
    ax.set_ylabel("distance [m]")
    ax.set_title("Relative distance between the stages")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def inertial_positions(trace: dict, path: Path, world: int = 0) -> Path:
    """Downrange and height of both stages and the parachute (paper Fig. 6)."""
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    for key, label in (("booster_pos", "booster"), ("payload_pos", "payload")):
        p = trace[key][:, world]
        ax.plot(p[:, 0], p[:, 2], lw=2, label=label)
    ej = trace["ejected"][:, world]
    pc = trace["chute_pos"][:, world]
    ax.plot(pc[ej, 0], pc[ej, 2], lw=1, ls="--", label="parachute")
    ax.set_xlabel("downrange x [m]")
    ax.set_ylabel("altitude z [m]")
    ax.set_title("Inertial positions of the two stages")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
