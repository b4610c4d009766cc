#!/usr/bin/env bash
# Install dependencies, build everything (library, CLI, tests, benchmarks) with warnings as errors,
# run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DQUADSUN_WERROR=ON -DQUADSUN_BUILD_TESTS=ON \
  -DQUADSUN_BUILD_BENCH=ON -DQUADSUN_BUILD_PYTHON=ON
cmake --build build -j"$(nproc)"
ctest --test-dir build -j"$(nproc)" --output-on-failure
