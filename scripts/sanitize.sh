#!/usr/bin/env bash
# The whole test suite built with AddressSanitizer + UndefinedBehaviorSanitizer (reports are fatal),
# into build-asan/. CGAL's oracle (geometry/cgal_oracle.cpp) is built sanitized too, without UBSan's
# vptr check only: CGAL's arrangement iterators trip it inside CGAL's own headers. LeakSanitizer is
# off (detect_leaks=0): it needs ptrace, which containers often forbid. ~15 min build on 2 cores.
# Left out: the tests labelled "long" (tests/CMakeLists.txt: the screening, honesty and front-end
# programs, whole diagnoses) and the slowest whole diagnoses of the other programs, named in SLOW
# below (each 30-230 s sanitized, together about half of the
# sanitized suite's CPU time): the code they run is
# run sanitized by the shorter tests of the same programs (truthless: Truthless.ADetectorOffset...,
# Cli.TruthlessDiagnose...; detector families: Diagnosis.AQuadrantNominalOnAPsd...; signatures:
# Signature.NoiseAlone..., Signature.Empirical...).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
# -g1: line tables only, all a sanitizer report's stack needs (file:line), a faster build than -g.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUADSUN_SANITIZE=ON \
  -DQUADSUN_BUILD_BENCH=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
cmake --build build-asan -j"$(nproc)"
SLOW='Truthless\.OutsideSaturatedTelemetryNamesSaturationAndCrosstalk'
SLOW+='|Diagnosis\.TruthlessFindsSaturationAndCrosstalkFromTheSignalsInTime'
SLOW+='|Diagnosis\.TruthlessFindsSaturationFromTheSignalsAlone'
SLOW+='|Diagnosis\.TruthlessSeesADetectorOffsetThroughTheCosineFactor'
SLOW+='|Diagnosis\.APsdNominalOnAQuadrantRecordingNamesTheQuadrant'
SLOW+='|Signature\.NoneWhereTheLibraryExplainsTheRecording'
ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan -j"$(nproc)" --output-on-failure -LE long -E "^($SLOW)\$"
