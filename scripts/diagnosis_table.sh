#!/bin/bash
# Regenerates the results table of docs/diagnosis_results.md: every effect of the library concealed in a
# recording (quadsun conceal), then diagnosed (quadsun diagnose). Usage: scripts/diagnosis_table.sh
# [build dir]. Prints a markdown table; the recordings and reports go to a temporary directory.
# LIST=1: prints only the cases' names, one per line, running nothing (scripts/doc_numbers.py
# --check compares them with the table's rows; --measure diagnosis_results rewrites the table).
set -euo pipefail
cd "$(dirname "$0")/.."
Q=${1:-build}/quadsun
# REPORTS=dir keeps every recording and report there (e.g. to compare two builds' report.json).
if [ -n "${REPORTS:-}" ]; then
  T=$REPORTS
  mkdir -p "$T"
else
  T=$(mktemp -d)
  trap 'rm -rf "$T"' EXIT
fi
S=scenarios/diagnosis
row() {  # name nominal effects [conceal options] -- [diagnose options]
  local name=$1 nominal=$2 effects=$3
  if [ -n "${LIST:-}" ]; then echo "$name"; return; fi
  shift 3
  local copt=() dopt=() seen=0
  for a in "$@"; do
    if [ "$a" = "--" ]; then seen=1; elif [ $seen = 0 ]; then copt+=("$a"); else dopt+=("$a"); fi
  done
  if [ "$effects" = none ]; then
    "$Q" simulate "$S/$nominal" --out "$T/$name.csv" ${copt[@]+"${copt[@]}"} 2>/dev/null
    : >"$T/$name.conceal.log"
  else
    "$Q" conceal "$S/$nominal" --effect "$effects" --out "$T/$name.csv" \
      --truth "$T/$name.truth.toml" ${copt[@]+"${copt[@]}"} 2>"$T/$name.conceal.log"
  fi
  local t0=$(date +%s.%N)
  "$Q" diagnose "$S/$nominal" "$T/$name.csv" --report "$T/$name" ${dopt[@]+"${dopt[@]}"} 2>/dev/null
  local t1=$(date +%s.%N)
  /usr/bin/python3 - "$T/$name/report.json" "$name" "$effects" "$(echo "$t1 - $t0" | bc)" \
    "$(sed -n 's/.*mean angle error of \([0-9.e-]*\) deg.*/\1/p' "$T/$name.conceal.log")" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
found = ", ".join(e["name"] for e in d["effects"]) or "nothing"
if not d.get("explained", True):
    found = "not explained" + (" (partial: " + ", ".join(e["name"] for e in d["partial"]) + ")" if d["partial"] else "")
    d["effects"] = d["partial"]
pars = "; ".join(", ".join(([e["setting"]] if e.get("setting") else []) + [f"{k} = {v:.5g} ± {e['uncertainties'][k]:.2g}" for k, v in e["parameters"].items()]) or "(switch)" for e in d["effects"])
amb = "; ".join("/".join(g) for g in d["ambiguous"]) or "-"
err = f"{float(sys.argv[5]):.3f}" if sys.argv[5] else "-"
print(f"| {sys.argv[2]} | {sys.argv[3]} | {err} | {found} | {pars or '-'} | {amb} | "
      f"{1e3*d['baseline']['rms_V']:.2f} → {1e3*d['final']['rms_V']:.2f} | "
      f"{d['baseline']['chi2_dof']:.3g} → {d['final']['chi2_dof']:.3g} | {float(sys.argv[4]):.1f} |")
PY
}
if [ -z "${LIST:-}" ]; then
  echo "| case | planted | mean angle error with the nominal calibration [deg] | found (in order) | fitted parameters ± 1 sigma | ambiguous | residual RMS [mV] | chi2/dof | time [s] |"
  echo "|---|---|---|---|---|---|---|---|---|"
fi
row null grid.toml none
for e in ${ONLY:-detector_offset detector_rotation height gap_width pinhole_diameter refraction \
  mask_thickness solar_disc gain_mismatch dark_offset stray_light saturation}; do
  row "$e" grid.toml "$e"
done
row cosine grid_nocosine.toml cosine
row offset+gain grid.toml detector_offset,gain_mismatch
row rotation+stray grid.toml detector_rotation,stray_light
N3="--set attitudes.alpha_x_deg.min=-3 --set attitudes.alpha_x_deg.max=3"
N3="$N3 --set attitudes.alpha_y_deg.min=-3 --set attitudes.alpha_y_deg.max=3"
row "refraction, +-3 deg" grid.toml refraction $N3 -- $N3
row "real sun, 0.5 mV" grid.toml solar_disc --set effects.noise.sigma_V=0.0005 --set effects.adc.bits=16 -- \
  --set effects.noise.sigma_V=0.0005 --set effects.adc.bits=16
row "sun of 1 deg (implausible)" grid.toml solar_disc --truth-set effects.solar_disc.angular_radius_deg=1.0
W15="--set attitudes.alpha_x_deg.min=-15 --set attitudes.alpha_x_deg.max=15 --set attitudes.alpha_x_deg.n=31"
W15="$W15 --set attitudes.alpha_y_deg.min=-15 --set attitudes.alpha_y_deg.max=15 --set attitudes.alpha_y_deg.n=31"
row "window n 1.8, +-15 deg" grid.toml refraction_index $W15 -- $W15
L2="--set attitudes.alpha_x_deg.n=401 --set attitudes.alpha_y_deg.min=2 --set attitudes.alpha_y_deg.max=2"
L2="$L2 --set attitudes.alpha_y_deg.n=1"
row "line scan at alpha_y = 2 deg" grid.toml detector_offset $L2 -- $L2
GT="--set attitudes.kind=ground_test --set attitudes.inclination_deg=3"
GT="$GT --set attitudes.rotation_deg.min=-8 --set attitudes.rotation_deg.max=8"
row "ground-test path" grid.toml gain_mismatch $GT -- $GT
# Front end, wiring, temperature and orbit laws (issue 13).
for e in inverted_output channel_swap angular_response; do row "$e" grid.toml "$e"; done
row "angular_response2" grid.toml angular_response,angular_response2
for e in gain_temperature dark_temperature stray_light_orbit; do row "$e" thermal_orbit.toml "$e"; done
row "stray_light_orbit2" thermal_orbit.toml stray_light_orbit,stray_light_orbit2
row "stray_light_period" thermal_orbit.toml stray_light_orbit,stray_light_period
L1="--set attitudes.alpha_x_deg.n=401 --set attitudes.alpha_y_deg.min=1 --set attitudes.alpha_y_deg.max=1"
L1="$L1 --set attitudes.alpha_y_deg.n=1"
row "inverted output, line scan" grid.toml inverted_output $L1 -- $L1
row "swap A-C, line scan" grid.toml channel_swap $L1 --truth-set 'effects.channel_swap.mapping="A=C,B=B,C=A,D=D"' -- $L1
row "swap+offset" grid.toml channel_swap,detector_offset
row "dark temperature+saturation" thermal_orbit.toml dark_temperature,saturation --truth-set effects.saturation.U_sat_V=1.1
row "swap A-B, truthless" orbit.toml channel_swap --truth-set 'effects.channel_swap.mapping="A=B,B=A,C=C,D=D"' -- --truthless
row "orbit, paper case" orbit.toml crosstalk --truth-set effects.saturation.U_sat_V=1.2
row "orbit, truthless" orbit.toml crosstalk --truth-set effects.saturation.U_sat_V=1.2 -- --truthless
# The PSD family (docs/psd.md): a PSD recording under the quadrant nominal; a PSD's own effects.
row detector_family grid.toml detector_family
row "psd_distortion (PSD nominal)" psd_grid.toml psd_distortion
row "detector_family_of_psd (PSD nominal)" psd_grid.toml detector_family_of_psd
row "psd_resistance_length (PSD nominal)" psd_grid.toml psd_resistance_length
row "detector_offset (PSD nominal)" psd_grid.toml detector_offset
