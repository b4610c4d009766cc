#!/usr/bin/env python3
"""Writes scenarios/diagnosis/thermal_raster.csv: the sun path of the temperature and orbit
stray-light tests of the diagnosis (scenarios/diagnosis/thermal_orbit.toml).

A boustrophedon raster of 20 x 20 directions over +-7 deg, flown 7 times in 4 orbits of 5400 s
(2800 samples, one every 7.7 s): each direction is seen at 7 phases of the orbit, so the
temperature and the orbit phase are not tied to the direction."""
import math
import sys

n, passes, span, orbit, orbits = 20, 7, 7.0, 5400.0, 4
out = sys.argv[1] if len(sys.argv) > 1 else "scenarios/diagnosis/thermal_raster.csv"
total = n * n * passes
dt = orbits * orbit / total
with open(out, "w") as f:
    f.write("t,sun_x,sun_y,sun_z\n")
    k = 0
    for p in range(passes):
        for j in range(n):
            ay = -span + 2 * span * j / (n - 1)
            for i in range(n):
                ii = i if (j + p) % 2 == 0 else n - 1 - i
                ax = -span + 2 * span * ii / (n - 1)
                x, y = math.tan(math.radians(ax)), math.tan(math.radians(ay))
                norm = math.sqrt(x * x + y * y + 1)
                f.write("%.6f,%.17g,%.17g,%.17g\n" % (k * dt, x / norm, y / norm, 1 / norm))
                k += 1
