"""Figure of Sobol' indices beside FOSM importance factors (a consumer of results only)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def sobol_figure(path: Path, st_json: dict) -> Path:
    """Bar chart per output: first-order and total Sobol' indices with their 95% intervals,
    and FOSM's importance factors where FOSM gives them. Writes and returns `path`."""
    outs = st_json["outputs"]
    paths = st_json["parameters"]
    labels = [st_json["labels"].get(p, p) for p in paths]
    fig, axes = plt.subplots(len(outs), 1, figsize=(8, 2.6 * len(outs)), squeeze=False)
    x = np.arange(len(paths))
    w = 0.27
    for ax, (name, o) in zip(axes[:, 0], outs.items(), strict=True):
        for k, (key, lab) in enumerate(
            (("first_order", "Sobol' S1"), ("total_order", "Sobol' ST"))
        ):
            v = np.array([o[key][p] for p in paths])
            ci = np.array([o[f"{key}_ci95"][p] for p in paths])
            err = np.abs(np.stack([v - ci[:, 0], ci[:, 1] - v]))
            ax.bar(x + (k - 1) * w, v, w, yerr=err, capsize=2, label=lab)
        if o.get("fosm_importance"):
            f = np.array([o["fosm_importance"][p] for p in paths])
            ax.bar(x + w, f, w, label="FOSM importance", color="0.55")
        ax.set_title(name)
        ax.set_xticks(x, labels, fontsize=8)
        ax.set_ylim(min(0.0, ax.get_ylim()[0]), 1.05)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"Sobol' indices ({st_json['runs']} runs, 95% bootstrap) and FOSM importance")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
