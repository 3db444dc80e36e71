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
# # Your own vehicle
#
# The vehicle format describes any number of bodies, the mechanisms that hold
# them (welds, joints, springs), thrusters and parachutes, and the pairs whose
# distance matters. Start from a packaged one, copied to a file of your own,
# and change it: through overrides, or in Python. Either way the change is
# checked exactly as `sepmj simulate --set` checks it.
#
# `SEPMJ_EXAMPLE_SHORT=1` cuts the flight short (the test suite runs it so).

# %%
import dataclasses
import os
import shutil
from pathlib import Path

import sepmj
from sepmj.core.scenario import packaged_scenario_path

SHORT = os.environ.get("SEPMJ_EXAMPLE_SHORT") == "1"
OUT = Path(os.environ.get("SEPMJ_EXAMPLE_OUT", "example-out"))
OUT.mkdir(parents=True, exist_ok=True)
cut = {"analysis.end_after_release_s": 1.0, "analysis.times_after_release_s": [0.5, 1.0]}

# %% [markdown]
# ## A file of your own
#
# `sepmj init my_vehicle.toml --scenario fairing` writes the packaged fairing jettison to
# a file; here we copy it. Edit the file, or override its values when loading.

# %%
mine = OUT / "my_vehicle.toml"
shutil.copyfile(packaged_scenario_path("fairing"), mine)
sc = sepmj.load(mine, cut if SHORT else None)
for b in sc.bodies:
    print(f"{b.name:14s} {b.mass_kg:8.1f} kg")
print("pairs:", [p.name for p in sc.pairs])

# %% [markdown]
# ## Changing it
#
# Overrides take the dotted keys of `--set`: members of the named arrays by
# name (`bodies.payload.mass_kg`). As keywords, `__` stands for the dot.

# %%
m = sc.body("payload").mass_kg
heavier = sepmj.load(mine, cut if SHORT else None, bodies__payload__mass_kg=1.2 * m)
print("payload:", heavier.body("payload").mass_kg, "kg")

# %% [markdown]
# A change made in Python with `dataclasses.replace` is checked before it
# runs, with the message `--set` would give:

# %%
bodies = tuple(
    dataclasses.replace(b, mass_kg=-1.0) if b.name == "payload" else b for b in sc.bodies
)
try:
    sepmj.simulate(dataclasses.replace(sc, bodies=bodies))
except sepmj.SepmjError as e:
    print(e)

# %%
bodies = tuple(
    dataclasses.replace(b, mass_kg=0.8 * b.mass_kg) if b.name == "payload" else b for b in sc.bodies
)
lighter = sepmj.check(dataclasses.replace(sc, bodies=bodies))
print("checked, as the overrides", lighter.origin.overrides[-1:])

# %% [markdown]
# ## Flying it
#
# Each pair's distances and each body's trajectory are arrays; `t_s` is the
# run's clock.

# %%
for name, s in (("as given", sc), ("payload 20% lighter", lighter)):
    run = sepmj.simulate(s)
    p = run.pairs["payload-fairing_left"]
    print(f"{name}: clearance payload-fairing_left at the end {p['clearance_m'][-1]:.3f} m")
for pair in run.summary["pairs"]:
    print(
        f"  {pair['name']:22s} min clearance {pair['min_clearance_m']:.3f} m "
        f"at {pair['min_clearance_time_s']:.2f} s, recontact: {pair['recontact']}"
    )

# %%
fairing = run.bodies["fairing_left"]
print(
    "fairing_left:",
    fairing.pos_m.shape,
    fairing.units["pos_m"],
    "| rates",
    fairing.series["rates_rad_s"].shape,
    fairing.units["rates_rad_s"],
)
fig = run.plot(OUT / "vehicle_run.png")

# %% [markdown]
# ## Its dispersions, to first order
#
# The same studies run on a vehicle; its outputs are per pair.

# %%
f = sepmj.fosm(lighter)
print(f"{f.stats['runs']} runs over {len(f.parameters)} parameters")
for name, per_t in list(f.stats["outputs"].items())[:4]:
    for t, o in per_t.items():
        print(f"  {name} at {t} s: E = {o['mean']:.3f}, sigma = {o['std']:.3f}")
