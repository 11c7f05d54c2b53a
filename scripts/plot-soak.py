"""Plots the soak CSVs (scripts/soak) into one PNG: a row of panels per scene."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

folder, scenes = sys.argv[1], sys.argv[2:]
panels = [("kinetic_energy", "kinetic energy (J)", False), ("enstrophy", "enstrophy (m^3/s^2)", True),
          ("max_vorticity", "max |omega| (1/s)", True), ("dt", "dt (s)", True),
          ("vortons", "vortons", False), ("rss_mib", "RSS (MiB)", False)]
fig, axes = plt.subplots(len(scenes), len(panels), figsize=(3.2 * len(panels), 2.6 * len(scenes)), squeeze=False)
for row, scene in enumerate(scenes):
    with open(f"{folder}/{scene}.csv") as f:
        rows = list(csv.DictReader(f))
    step = [int(r["step"]) for r in rows]
    for col, (key, label, log) in enumerate(panels):
        ax = axes[row][col]
        ax.plot(step, [float(r[key]) for r in rows], lw=1)
        if key == "kinetic_energy":
            ax.plot(step, [float(r["buoyancy_work"]) + float(rows[0]["kinetic_energy"]) for r in rows], lw=1,
                    ls="--", label="E(0) + buoyancy work")
            ax.legend(fontsize=6)
        if log:
            ax.set_yscale("log")
        ax.set_title(f"{scene}: {label}", fontsize=8)
        ax.tick_params(labelsize=6)
        ax.set_xlabel("step", fontsize=7)
fig.tight_layout()
fig.savefig(f"{folder}/soak.png", dpi=110)
print(f"wrote {folder}/soak.png")
