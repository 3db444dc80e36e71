"""PNG figures of a separation of any number of bodies, each named by its own name.

- `pair_distances_figure`: d_rel and clearance of every pair against time,
  with the safe distance;
- `trajectories_figure`: every body's CG, downrange against altitude and from
  above (downrange against cross-range), in the launch-site frame and relative
  to the first body.

`write_vehicle_plots` writes both. The data are those of `sepmj.views.vehicle`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from sepmj.views.vehicle import Pair, check_trace, finite, rgb  # noqa: E402

__all__ = ["pair_distances_figure", "trajectories_figure", "write_vehicle_plots"]

FILES = ("pair_distances.png", "trajectories.png")


def _colour(i: int) -> tuple[float, float, float]:
    return tuple(c / 255 for c in rgb(i))


def pair_distances_figure(
    bodies: Sequence[str],
    pairs: Sequence[Pair],
    trace: dict,
    *,
    safe_distance_m: float,
    title: str = "",
    safe_lines: Sequence[tuple[str, float]] = (),
) -> Figure:
    """d_rel (top) and surface clearance (bottom) of each pair against time, with
    the safe distances; a legend entry per pair on each axis.

    Args:
        safe_distance_m: the safe distance drawn on d_rel, m, when safe_lines is
            empty.
        safe_lines: (measure, distance m) of each pair's safe distance, measure
            "d_rel" or "clearance" (`sepmj.core.vschema.Pair.safe_measure`): each
            distinct one is drawn on its measure's axis.
    """
    tr = check_trace(bodies, pairs, trace)
    t = tr["t_s"]
    fig, (ax_d, ax_c) = plt.subplots(2, 1, figsize=(7, 6.4), dpi=120, sharex=True)
    for j, (name, _, _) in enumerate(pairs):
        ax_d.plot(t, finite(tr["d_rel_m"][:, j]), lw=2, color=_colour(j), label=name)
        ax_c.plot(t, finite(tr["clearance_m"][:, j]), lw=1.5, color=_colour(j), label=name)
    for measure, dist in dict.fromkeys(safe_lines or (("d_rel", safe_distance_m),)):
        ax = ax_c if measure == "clearance" else ax_d
        ax.axhline(dist, color="r", lw=1, ls="--", label=f"safe {dist:g} m")
    ax_d.set_ylabel("d_rel, CG to CG [m]")
    ax_c.set_ylabel("clearance, surface to surface [m]")
    ax_c.set_xlabel("time from the run's start [s]")
    ax_d.set_title(title or "Distance between the bodies of each pair")
    for ax in (ax_d, ax_c):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8)
    if not pairs:  # a single body: nothing to separate from
        ax_c.text(0.5, 0.5, "no body pairs listed", transform=ax_c.transAxes, ha="center")
    fig.tight_layout()
    return fig


def trajectories_figure(bodies: Sequence[str], trace: dict, *, title: str = "") -> Figure:
    """Each body's CG from the side (downrange against altitude, left) and from
    above (downrange against cross-range, right), a start marker each; top row
    in the launch-site frame, bottom row relative to the first body (metres
    apart, where the top row's paths lie on one another). A legend entry per
    body on each axis."""
    tr = check_trace(bodies, None, trace)
    pos = finite(tr["pos_m"])
    ref = bodies[0]
    rel = pos - pos[:, :1]
    fig, axes = plt.subplots(2, 2, figsize=(10, 8), dpi=120)
    for row, p, what in ((0, pos, ""), (1, rel, f" relative to {ref}")):
        ax_side, ax_top = axes[row]
        for i, body in enumerate(bodies):
            for ax, k in ((ax_side, 2), (ax_top, 1)):
                ax.plot(p[:, i, 0], p[:, i, k], lw=1.8, color=_colour(i), label=body)
                ax.plot(p[:1, i, 0], p[:1, i, k], "o", ms=4, color=_colour(i))
        d = "Δ" if row else ""
        ax_side.set_ylabel(f"{d}altitude z [m]")
        ax_top.set_ylabel(f"{d}cross-range y [m]")
        ax_side.set_title(f"side: downrange vs altitude{what}", fontsize=10)
        ax_top.set_title(f"top: downrange vs cross-range{what}", fontsize=10)
        for ax in (ax_side, ax_top):
            ax.set_xlabel(f"{d}downrange x [m]")
            ax.ticklabel_format(useOffset=False)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def write_vehicle_plots(
    folder: str | Path,
    bodies: Sequence[str],
    pairs: Sequence[Pair],
    trace: dict,
    *,
    safe_distance_m: float,
    title: str = "",
    safe_lines: Sequence[tuple[str, float]] = (),
) -> list[Path]:
    """Write `pair_distances.png` and `trajectories.png` into folder (created);
    safe_distance_m and safe_lines as `pair_distances_figure` takes them.

    Returns:
        The paths written, in that order.

    Raises:
        ValueError: the trace disagrees with the bodies and pairs.
    """
    check_trace(bodies, pairs, trace)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, fig in zip(
        FILES,
        (
            pair_distances_figure(
                bodies,
                pairs,
                trace,
                safe_distance_m=safe_distance_m,
                title=title,
                safe_lines=safe_lines,
            ),  # fmt: skip
            trajectories_figure(bodies, trace, title=title),
        ),
        strict=True,
    ):
        fig.savefig(folder / name)
        plt.close(fig)
        out.append(folder / name)
    return out
