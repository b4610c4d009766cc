#!/usr/bin/env bash
# Do two quadsun binaries write the same numbers? For kernel work that must not change results
# (issue 24: "files identical before and after"): runs 25 cases — simulate with every effect
# switch (plain and per-point optics, the solar disc with and without a thick mask, saturation with crosstalk, wiring, temperature, stray light,
# empirical rate term, ADC off), CSV, and errormap with every algorithm and the saturation
# compensation — with each binary, then compares every dataset bit for bit (the files' one
# timestamp aside) and the JSON/CSV text byte for byte.
#   scripts/same_outputs.sh OLD_BINARY NEW_BINARY [WORK_DIR]
# e.g. git worktree add /tmp/old <rev> && (cd /tmp/old && cmake -S . -B b && cmake --build b -j2)
#      scripts/same_outputs.sh /tmp/old/b/quadsun build/quadsun
set -euo pipefail
old=$1 new=$2 work=${3:-$(mktemp -d)}
S="$(cd "$(dirname "$0")/.." && pwd)/scenarios"
run() {  # binary, output folder
  local B=$1 O=$2
  mkdir -p "$O"
  local G=(--set attitudes.alpha_x_deg.n=81 --set attitudes.alpha_y_deg.n=81 --compression none --quiet)
  "$B" simulate "$S/horyu4.toml" "${G[@]}" --out "$O/default.h5"
  "$B" simulate "$S/horyu4_saturated.toml" "${G[@]}" --out "$O/saturated.h5"
  "$B" simulate "$S/horyu4.toml" "${G[@]}" --out "$O/many.h5" \
    --set effects.detector_offset.enabled=true --set effects.detector_offset.dx_mm=0.03 \
    --set effects.gain_mismatch.enabled=true --set 'effects.gain_mismatch.gains=[1.02,0.97,1.01,0.99]' \
    --set effects.dark_offset.enabled=true --set 'effects.dark_offset.offsets_V=[0.01,-0.003,0.002,0.0]' \
    --set effects.saturation.enabled=true --set effects.saturation.U_sat_V=1.5 \
    --set effects.saturation.crosstalk_k=0.08 --set effects.inverted_output.enabled=true \
    --set effects.channel_swap.enabled=true --set effects.channel_swap.mapping=A=B,B=A,C=D,D=C \
    --set effects.noise.shot_V=0.001 --set effects.angular_response.enabled=true \
    --set 'effects.angular_response.coefficients=[0.01,-0.02,0.1]' \
    --set effects.gain_temperature.enabled=true --set effects.gain_temperature.tc_per_K=0.001 \
    --set effects.dark_temperature.enabled=true --set 'effects.dark_temperature.offsets_V=[0.001,0.002,0,0]'
  "$B" simulate "$S/horyu4.toml" "${G[@]}" --out "$O/noadc.h5" --set effects.adc.enabled=false \
    --set effects.detector_rotation.enabled=true --set effects.detector_rotation.psi_deg=2
  "$B" simulate "$S/horyu4.toml" "${G[@]}" --out "$O/nonoise.h5" --set effects.noise.enabled=false \
    --set effects.refraction.enabled=true
  "$B" simulate "$S/horyu4.toml" "${G[@]}" --out "$O/mask.h5" --set effects.mask_thickness.enabled=true
  "$B" simulate "$S/horyu4.toml" "${G[@]}" --out "$O/sun.h5" --set effects.solar_disc.enabled=true
  "$B" simulate "$S/horyu4.toml" "${G[@]}" --out "$O/sun_mask.h5" --set effects.solar_disc.enabled=true \
    --set effects.mask_thickness.enabled=true
  "$B" simulate "$S/horyu4_spin.toml" --compression none --quiet --out "$O/spin.h5" \
    --set effects.stray_light.enabled=true --set effects.stray_light.pedestal_V=0.02 \
    --set 'effects.stray_light.cos_V=[0.01]'
  "$B" simulate "$S/horyu4_spin.toml" --compression none --quiet --out "$O/spin_emp.h5" \
    --set effects.empirical.enabled=true --set effects.empirical.scale=0.01 \
    --set effects.empirical.variable=rate
  "$B" simulate "$S/horyu4.toml" "${G[@]}" --out "$O/default.csv"
  for a in poly poly2d poly_gap lut; do
    "$B" errormap "$S/horyu4.toml" "${G[@]}" --png none --algorithm $a --out "$O/map_$a.h5" > "$O/map_$a.json"
  done
  "$B" errormap "$S/horyu4_saturated.toml" "${G[@]}" --png none --compensate-saturation --k 0.1 \
    --out "$O/map_sat.h5" > "$O/map_sat.json"
  "$B" errormap "$S/horyu4_saturated.toml" "${G[@]}" --png none --compensate-saturation --k 0.1 \
    --gap-aware-sum --algorithm poly_gap --out "$O/map_satgap.h5" > "$O/map_satgap.json"
  "$B" errormap "$S/horyu4.toml" "${G[@]}" --png none --out "$O/map_many.h5" \
    --set effects.gain_mismatch.enabled=true --set 'effects.gain_mismatch.gains=[1.02,0.97,1.01,0.99]' \
    --set effects.saturation.enabled=true --set effects.saturation.U_sat_V=1.5 > "$O/map_many.json"
}
run "$old" "$work/old"
run "$new" "$work/new"
/usr/bin/python3 - "$work/old" "$work/new" <<'PY'
import os, sys
import h5py, numpy as np
a, b = sys.argv[1:3]
def datasets(path):
    out = {}
    with h5py.File(path) as f:
        f.visititems(lambda n, o: out.__setitem__(n, np.asarray(o[()])) if isinstance(o, h5py.Dataset) else None)
    return out
bad = 0
for name in sorted(os.listdir(a)):
    pa, pb = os.path.join(a, name), os.path.join(b, name)
    if name.endswith(".h5"):
        da, db = datasets(pa), datasets(pb)
        diff = sorted(k for k in set(da) | set(db) if k not in da or k not in db
                      or da[k].dtype != db[k].dtype or da[k].tobytes() != db[k].tobytes())
    else:
        diff = [] if open(pa, "rb").read() == open(pb, "rb").read() else ["text"]
    print(("same " if not diff else "DIFF ") + name + (" " + ",".join(diff) if diff else ""))
    for k in diff if name.endswith(".h5") else []:  # how far, for the float datasets that differ
        if k in da and k in db and da[k].dtype.kind == "f" and da[k].shape == db[k].shape:
            x, y = da[k].astype(float), db[k].astype(float)
            m = np.isfinite(x) & np.isfinite(y)
            scale = max(np.abs(x[m]).max(), 1e-300) if m.any() else 1.0
            print(f"     {k}: max |old - new| = {np.abs(x[m] - y[m]).max():.3g}"
                  f" ({np.abs(x[m] - y[m]).max() / scale:.3g} of max |old|), NaN pattern "
                  + ("same" if (np.isnan(x) == np.isnan(y)).all() else "DIFFERS"))
    bad += bool(diff)
print(f"{bad} of {len(os.listdir(a))} files differ")
sys.exit(1 if bad else 0)
PY
