#!/usr/bin/env bash
# The whole test suite built with AddressSanitizer + UndefinedBehaviorSanitizer (reports are fatal),
# into build-asan/. CGAL's oracle (geometry/cgal_oracle.cpp) is built sanitized too, without UBSan's
# vptr check only: CGAL's arrangement iterators trip it inside CGAL's own headers. LeakSanitizer is
# off (detect_leaks=0): it needs ptrace, which containers often forbid. ~15 min build on 2 cores.
# The tests labelled "long" (tests/CMakeLists.txt: whole-recording screening searches) are left out.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUADSUN_SANITIZE=ON -DQUADSUN_BUILD_BENCH=OFF
cmake --build build-asan -j"$(nproc)"
ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan -j"$(nproc)" --output-on-failure -LE long
