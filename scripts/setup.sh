#!/usr/bin/env bash
# Installs quadsun's build dependencies from Debian 12 packages (idempotent).
# Usage: scripts/setup.sh [--fuzz]   (run as root, or with sudo available)
#   --fuzz also installs clang-14 with libFuzzer and its OpenMP runtime (scripts/fuzz.sh).
set -euo pipefail
PKGS=(cmake g++ make pkg-config
      libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev
      libhdf5-dev hdf5-tools libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libcsv-dev
      libmuparser-dev libdeflate-dev pybind11-dev python3-dev python3-numpy python3-pytest python3-h5py
      python3-pip python3-setuptools python3-wheel python3-xarray
      python3-matplotlib libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox)
[ "${1:-}" = "--fuzz" ] && PKGS+=(clang-14 libclang-rt-14-dev libomp-14-dev)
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
