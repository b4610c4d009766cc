"""Simulate the HORYU-IV sensor, calibrate the gap-corrected polynomial, and plot its error map.

    PYTHONPATH=build/python /usr/bin/python3 examples/error_map.py [OUT_DIR]
"""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import quadsun

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
sensor = quadsun.scenario("horyu4")  # shipped with the package: found from any folder
sensor.set("sensor.height_mm", 3.16).set("attitudes.alpha_x_deg.n", 121)
sensor.set("attitudes.alpha_y_deg.n", 121)

# The forward model over the attitude grid, and the flight algorithm calibrated on it.
recording = sensor.simulate()
calibration = quadsun.calibrate(sensor, algorithm="poly_gap")
estimate = calibration.process(recording["signals"])
print(f"{estimate['valid'].sum()} of {len(estimate['valid'])} directions give a fine angle")

# The error map: another noise draw (seed + 1), its fine FOV and statistics.
m = quadsun.errormap(sensor, calibration)
fine = m.stats["fine_fov"]
print(f"k_G = {calibration.k_G:.4f}; mean error over the fine FOV {fine['mean_deg']:.4f} deg "
      f"(P99.7 {fine['p99_7_deg']:.4f} deg over {fine['n']} points)")

# On the grid: rows alpha_y, columns alpha_x (m.grid_shape; m.to_xarray() gives the same with
# named axes).
ax_deg, ay_deg = m.grid("alpha_x")[0], m.grid("alpha_y")[:, 0]
fig, ax = plt.subplots(figsize=(7, 6))
im = ax.pcolormesh(ax_deg, ay_deg, m.grid("error"), shading="nearest", cmap="viridis", vmax=0.2)
ax.contour(ax_deg, ay_deg, m.grid("fine").astype(float), levels=[0.5], colors="w")
ax.set(xlabel="alpha_x [deg]", ylabel="alpha_y [deg]", aspect="equal",
       title=f"HORYU-IV, {calibration.algorithm}: angle error (fine FOV in white)")
fig.colorbar(im, label="angle error [deg]")
fig.savefig(out / "error_map.png", dpi=100)
print(f"-> {out / 'error_map.png'}")
