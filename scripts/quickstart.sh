#!/usr/bin/env bash
# Install dependencies, build the quadsun CLI (only: the tests, benchmarks and Python module are
# scripts/test.sh's), and run the default scenario (HORYU-IV sweep) to horyu4.h5.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --cli   # only what the CLI needs (no CGAL, Boost, GMP, MPFR, pybind11, GoogleTest)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DQUADSUN_BUILD_TESTS=OFF -DQUADSUN_BUILD_BENCH=OFF \
  -DQUADSUN_BUILD_PYTHON=OFF
cmake --build build -j"$(nproc)" --target quadsun   # the CLI only; scripts/test.sh builds the rest
build/quadsun simulate scenarios/horyu4.toml --out horyu4.h5
