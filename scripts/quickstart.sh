#!/usr/bin/env bash
# Install dependencies, build the quadsun CLI (only: the tests, benchmarks and Python module are
# scripts/test.sh's), and run the default scenario (HORYU-IV sweep) to horyu4.h5.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target quadsun   # the CLI only; scripts/test.sh builds the rest
build/quadsun simulate scenarios/horyu4.toml --out horyu4.h5
