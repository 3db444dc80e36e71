# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # The paper case, end to end
#
# Samani & Pourtakdoust's stage separation: a booster, a payload and the
# payload's parachute, pushed apart by a spring. This notebook runs the nominal
# separation, then the paper's two ways of dispersing it: FOSM (first-order
# statistics from 2P + 1 runs, the paper's Eq. 7.1) and Monte Carlo.
#
# Sizes: `SEPMJ_EXAMPLE_RUNS` sets the Monte Carlo runs (default 2000);
# `SEPMJ_EXAMPLE_SHORT=1` cuts the flight at its first analysis time (the test
# suite runs the notebooks so). Figures go to `SEPMJ_EXAMPLE_OUT`.

# %%
import os
from pathlib import Path

import sepmj

RUNS = int(os.environ.get("SEPMJ_EXAMPLE_RUNS", "2000"))
SHORT = os.environ.get("SEPMJ_EXAMPLE_SHORT") == "1"
OUT = Path(os.environ.get("SEPMJ_EXAMPLE_OUT", "example-out"))
OUT.mkdir(parents=True, exist_ok=True)
cut = {"analysis.end_after_release_s": 0.6, "analysis.times_after_release_s": [0.6]}

# %% [markdown]
# ## The scenario
#
# `sepmj.load` reads a packaged scenario by name, or a TOML file, and takes
# overrides by the dotted keys of `sepmj ... --set`. Every value is in SI
# units, named by its key's suffix.

# %%
sc = sepmj.load("paper", cut if SHORT else None)
print(sc.description)
print(f"booster {sc.booster.mass_kg} kg, payload {sc.payload.mass_kg} kg")
print(f"spring {sc.spring.stiffness_n_m} N/m over {sc.spring.compression_m} m")
print("analysis times after release, s:", sc.analysis.times_after_release_s)

# %% [markdown]
# ## One separation
#
# `sepmj.simulate` returns the summary `sepmj simulate` writes to
# summary.json, and each body's trajectory as arrays whose names carry their
# units.

# %%
run = sepmj.simulate(sc)
for a in run.summary["analysis_times"]:
    print(f"t = {a['t_after_release_s']:g} s: d_rel = {a['d_rel_m']:.2f} m")
print(
    "minimum clearance after the spring stroke:",
    f"{run.summary['min_clearance_after_stroke_m']:.3f} m",
)

# %%
payload = run.bodies["payload"]
print("samples:", run.t_s.shape, "payload position", payload.pos_m.shape, payload.units["pos_m"])
print("every series and its unit:")
for key in list(run.series)[:8]:
    print(f"  {key:32s} {str(run.series[key].shape):10s} {run.units[key]}")

# %%
fig = run.plot(OUT / "paper_run.png")

# %% [markdown]
# ## FOSM
#
# Central differences at +-1 sigma of each dispersed parameter give the
# gradient; `table` holds E, sigma and E +- 3 sigma of each output at each
# analysis time, `importance` each parameter's share of the variance.

# %%
f = sepmj.fosm(sc)
t = f.table
for i in range(len(t["output"])):
    print(
        f"{t['output'][i]:10s} t = {t['t_s'][i]:g} s: E = {t['mean'][i]:8.3f}, "
        f"sigma = {t['std'][i]:6.3f}"
    )

# %%
at = max(f.importance["d_rel_m"])
print(f"alpha^2 of d_rel at {at:g} s:")
for path, a2 in sorted(f.importance["d_rel_m"][at].items(), key=lambda kv: -kv[1]):
    print(f"  {path:28s} {a2:.3f}")

# %% [markdown]
# ## Monte Carlo
#
# `sepmj.monte_carlo` runs a campaign (in a temporary directory unless `out` is
# given); its samples are arrays, its statistics a table like FOSM's.

# %%
mc = sepmj.monte_carlo(sc, RUNS)
print(f"{mc.stats['runs']} runs, {mc.stats['failed']} failed; inputs {mc.inputs.shape}")
fosm_d = {
    t: (m, s)
    for o, t, m, s in zip(*(f.table[c] for c in ("output", "t_s", "mean", "std")), strict=True)
    if o == "d_rel_m"
}
for o, tt, m, s in zip(*(mc.table[c] for c in ("output", "t_s", "mean", "std")), strict=True):
    if o == "d_rel_m":
        print(
            f"d_rel at {tt:g} s: MC {m:.2f} +- {s:.2f} m, "
            f"FOSM {fosm_d[tt][0]:.2f} +- {fosm_d[tt][1]:.2f} m"
        )
for tt, p in mc.p_unsafe.items():
    print(f"P(d_rel < safe distance) at {tt:g} s: {p:.3g}")

# %%
fig = mc.plot(OUT / "paper_mc.png")
