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
# # Which inputs matter?
#
# FOSM's importance factors are the shares of a linearised variance; Sobol'
# indices are the shares of the true variance, first-order (the parameter
# alone) and total (with its interactions). Where they agree the output is
# near-linear in its inputs.
#
# Sizes: `SEPMJ_EXAMPLE_RUNS` sets the Sobol' budget (default 2048);
# `SEPMJ_EXAMPLE_SHORT=1` cuts the flight at its first analysis time.

# %%
import os
from pathlib import Path

import sepmj

RUNS = int(os.environ.get("SEPMJ_EXAMPLE_RUNS", "2048"))
SHORT = os.environ.get("SEPMJ_EXAMPLE_SHORT") == "1"
OUT = Path(os.environ.get("SEPMJ_EXAMPLE_OUT", "example-out"))
OUT.mkdir(parents=True, exist_ok=True)
cut = {"analysis.end_after_release_s": 0.6, "analysis.times_after_release_s": [0.6]}
sc = sepmj.load("paper", cut if SHORT else None)

# %%
s = sepmj.sensitivity(sc, RUNS)
print(f"{s.runs} runs, base size n = {s.n_base}; outputs {', '.join(s.outputs)}")
for o in s.outputs:
    print(o)
    print(f"  {'parameter':28s} {'S1':>7s} {'95% CI':>17s} {'ST':>7s} {'FOSM':>7s}")
    fo = s.fosm_importance.get(o, {})
    for p in s.parameters:
        lo, hi = s.first_order_ci95[o][p]
        print(
            f"  {p:28s} {s.first_order[o][p]:7.3f} [{lo:6.3f}, {hi:6.3f}] "
            f"{s.total_order[o][p]:7.3f} {fo.get(p, float('nan')):7.3f}"
        )

# %% [markdown]
# S1 and ST of each parameter, one panel per output. ST - S1 is the share the
# parameter has through its interactions with the others.

# %%
fig = s.plot(OUT / "sobol.png")
