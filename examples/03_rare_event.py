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
# # A rare event
#
# How likely is the payload to be closer to the booster than a given distance
# at the last analysis time? Monte Carlo would need about 100 / P runs for a
# 20% interval. FORM finds the most probable failure (the design point) in a
# few batches of 2P + 1 runs; importance sampling around it, and subset
# simulation (no design point needed), give P with an interval.
#
# Sizes: `SEPMJ_EXAMPLE_RUNS` sets the importance-sampling runs (default 2000);
# `SEPMJ_EXAMPLE_SHORT=1` cuts the flight at its first analysis time.

# %%
import os

import sepmj

RUNS = int(os.environ.get("SEPMJ_EXAMPLE_RUNS", "2000"))
SHORT = os.environ.get("SEPMJ_EXAMPLE_SHORT") == "1"
cut = {"analysis.end_after_release_s": 0.6, "analysis.times_after_release_s": [0.6]}
sc = sepmj.load("paper", cut if SHORT else None)
T = sc.analysis.times_after_release_s[-1]

# %% [markdown]
# ## The event
#
# FOSM gives d_rel's mean and sigma at T: take a distance 2 sigma below the
# mean, so that P is a few in a hundred. (Much further below, at +3 s, the
# distance approaches contact, where d_rel is not smooth in the inputs and FORM
# finds no design point; subset simulation or NAIS are the methods there.)

# %%
f = sepmj.fosm(sc)
row = (f.table["output"] == "d_rel_m") & (f.table["t_s"] == T)
mean, sigma = float(f.table["mean"][row][0]), float(f.table["std"][row][0])
threshold = round(mean - 2.0 * sigma, 2)
event = f"d_rel@{T:g}<{threshold:g}"
print(f"d_rel at {T:g} s: E = {mean:.2f} m, sigma = {sigma:.2f} m; event {event}")

# %% [markdown]
# ## FORM, then importance sampling at the design point

# %%
form = sepmj.reliability(sc, event, method="form")
print(f"FORM: beta = {form.beta:.3f}, P = Phi(-beta) = {form.p:.3g} ({form.runs} runs)")
for path, a2 in sorted(form.importance.items(), key=lambda kv: -kv[1]):
    print(f"  {path:28s} alpha^2 {a2:.3f}, design point {form.design_point[path]:.5g}")

# %%
imp = sepmj.reliability(sc, event, method="is", runs=RUNS)
lo, hi = imp.ci95
print(f"IS: P = {imp.p:.3g} [{lo:.3g}, {hi:.3g}], CoV {imp.cov:.2f} ({imp.runs} runs)")

# %% [markdown]
# ## Subset simulation
#
# It needs no design point, so it also holds for events that are not smooth
# (minima over time, recontact).

# %%
sub = sepmj.reliability(sc, event, method="subset", runs_per_level=max(100, RUNS // 4))
lo, hi = sub.ci95
print(
    f"subset: P = {sub.p:.3g} [{lo:.3g}, {hi:.3g}] ({sub.runs} runs, "
    f"{sub.data['subset']['levels']} levels)"
)

# %% [markdown]
# ## The design point, flown
#
# The design point is a set of values of the dispersed parameters: load it as
# overrides and fly it. It lies on the event's boundary: d_rel at T is the
# threshold.

# %%
worst = sepmj.simulate(sepmj.load("paper", {**(cut if SHORT else {}), **form.design_point}))
d = worst.summary["analysis_times"][-1]["d_rel_m"]
print(f"d_rel at {T:g} s at the design point: {d:.3f} m (threshold {threshold:g} m)")
fig = worst.plot()  # a notebook shows it inline
