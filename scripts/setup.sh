#!/usr/bin/env bash
# Installs quadsun's build dependencies from Debian 12 packages (idempotent).
# Usage: scripts/setup.sh [--cli] [--fuzz]   (run as root, or with sudo available)
#   --cli  only what the quadsun CLI needs (scripts/quickstart.sh); without it, also what the tests,
#          benchmarks, the CGAL oracle, the Python module and the format check need.
#   --fuzz also installs clang-14 with libFuzzer and its OpenMP runtime (scripts/fuzz.sh).
set -euo pipefail
CLI=(cmake g++ make pkg-config
     libeigen3-dev libhdf5-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libcsv-dev
     libmuparser-dev libdeflate-dev libceres-dev gnuplot-nox)
REST=(libcgal-dev libgmp-dev libmpfr-dev libboost-dev hdf5-tools
      pybind11-dev python3-dev python3-numpy python3-pytest python3-h5py python3-pandas
      python3-pip python3-setuptools python3-wheel python3-xarray
      python3-matplotlib libgtest-dev libgmock-dev libbenchmark-dev clang-format)
cli_only=0 fuzz=0
for a in "$@"; do
  case "$a" in
    --cli) cli_only=1 ;;
    --fuzz) fuzz=1 ;;
    *) echo "setup: unknown option '$a' (options: --cli, --fuzz)" >&2; exit 2 ;;
  esac
done
PKGS=("${CLI[@]}")
[ $cli_only = 1 ] || PKGS+=("${REST[@]}")
[ $fuzz = 1 ] && PKGS+=(clang-14 libclang-rt-14-dev libomp-14-dev)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all dependencies present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
