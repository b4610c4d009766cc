#!/usr/bin/env bash
# Makes the real-shaped turntable recording of docs/processing.md: 29 beta lines (alpha_y from -7
# to 7 deg, 0.5 deg apart) x 81 alpha steps (alpha_x from -8 to 8 deg, 0.2 deg) x 10 repeats at
# each step (0.1 s apart), simulated with scenarios/turntable/sensor.toml (offset die, inverted
# outputs on 2.5 V, window response, noise, ADC), channels renamed as the bench wires them:
# A=V4, B=V2, C=V3, D=V1. Usage: scripts/turntable_example.sh [OUT_DIR] (default /tmp/turntable;
# needs build/quadsun). Writes OUT_DIR/recording.csv (t, beta_deg, alpha_deg, sun_*, V1..V4).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-/tmp/turntable}"
mkdir -p "$out"
cp scenarios/turntable/sensor.toml "$out/sensor.toml"
awk 'BEGIN {
  pi = atan2(0, -1); print "t,sun_x,sun_y,sun_z"; t = 0
  for (j = 0; j < 29; ++j) for (i = 0; i < 81; ++i) for (r = 0; r < 10; ++r) {
    ay = (-7 + 0.5 * j) * pi / 180; ax = (-8 + 0.2 * i) * pi / 180
    x = sin(ax) / cos(ax); y = sin(ay) / cos(ay); n = sqrt(x * x + y * y + 1)
    printf "%.1f,%.17g,%.17g,%.17g\n", t, x / n, y / n, 1 / n; t += 0.1
  }
}' > "$out/turntable_attitudes.csv"
build/quadsun simulate "$out/sensor.toml" --out "$out/simulated.csv"
# The bench's file: its own names for the angles and channels; no ideal columns.
awk -F, '/^#/ { next }
         $1 == "t" { print "t,beta_deg,alpha_deg,sun_x,sun_y,sun_z,V4,V2,V3,V1"; next }
         { printf "%s,%.6f,%.6f,%s,%s,%s,%s,%s,%s,%s\n", $1, $6, $5, $2, $3, $4, $7, $8, $9, $10 }' \
  "$out/simulated.csv" > "$out/recording.csv"
rm -f "$out/simulated.csv"
echo "turntable_example: $(($(wc -l < "$out/recording.csv") - 1)) samples -> $out/recording.csv"
