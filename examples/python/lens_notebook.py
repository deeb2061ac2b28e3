# %% [markdown]
# # A freshwater lens from Python
#
# The island lens of Stoeckl and Houben (2012) at dx = 15 mm, with the sea as a boundary,
# at twice the paper's recharge: build the scene from its file, see what it holds, run
# it, then plot the lens depth against time and the salinity field. Cells are marked
# `# %%` (VS Code, Spyder and Jupytext open them as a notebook); run as a script it
# writes its two pictures beside the run. EISPH_EXAMPLE_END_TIME shortens it (CI runs
# 120 s of the 3 000 here).

# %%
import os
from pathlib import Path

import matplotlib

if not os.environ.get("DISPLAY"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import eisph

ROOT = Path(__file__).resolve().parents[2] if "__file__" in globals() else Path.cwd()
OUT = Path(os.environ.get("EISPH_EXAMPLE_OUT", "out/lens_notebook"))
END = float(os.environ.get("EISPH_EXAMPLE_END_TIME", "3000"))

# %% The scene: the case's dict, its recharge doubled, checked as the command line does
case = eisph.scene(ROOT / "cases" / "lens_stoeckl2012_sea_boundary_dx15mm.json").case
for zone in case["inflows"]:
    zone["velocity_m_s"] = [2.0 * v for v in zone["velocity_m_s"]]
scene = eisph.Scene(case)
facts = scene.facts()
print(f"{facts['name']}: {facts['fluid_particles']} fluid particles, "
      f"{facts['inflow_particles']} in the recharge zone, dx = {facts['dx_m']} m, "
      f"first step {facts['first_dt_s']:.3g} s")

# %% Run it (a progress bar in a terminal or a notebook; Ctrl-C stops it, keeping what
# it wrote, and eisph.resume(OUT) goes on)
run = eisph.run(scene, out=OUT, backend="auto", end_time=END, force=True)
print(run, run.summary["steps"], "steps")

# %% The lens depth against time (diagnostics.csv's lens columns)
d = run.diagnostics(as_frame=False)
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(d["time_s"] / 60.0, d["lens_depth_max_m"], label="deepest")
ax.plot(d["time_s"] / 60.0, d["lens_depth_m"], label="at the centre")
ax.set_xlabel("time (min)")
ax.set_ylabel("lens depth below sea level (m)")
ax.legend()
fig.tight_layout()
fig.savefig(OUT / "lens_depth.png", dpi=120)

# %% The salinity field at the last output, particle by particle
p = run.particles()
fluid = p["kind"] == 0
fig, ax = plt.subplots(figsize=(7, 3))
sc = ax.scatter(p["x"][fluid], p["y"][fluid], c=p["salinity"][fluid], s=6, cmap="viridis",
                vmin=0.0, vmax=1.0)
ax.set_aspect("equal")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_title(f"salinity at t = {p['time']:.0f} s", fontsize=10)
fig.colorbar(sc, ax=ax, label="C")
fig.tight_layout()
fig.savefig(OUT / "salinity.png", dpi=120)
print("fresh water (C < 0.5) in the last output:",
      f"{np.sum(p['fluid_volume'][fluid & (p['salinity'] < 0.5)]):.4f} m^2")
