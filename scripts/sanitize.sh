#!/usr/bin/env bash
# The whole test suite built with AddressSanitizer + UndefinedBehaviorSanitizer (reports are fatal),
# into build-asan/. CGAL's oracle (geometry/cgal_oracle.cpp) is built sanitized too, without UBSan's
# vptr check only: CGAL's arrangement iterators trip it inside CGAL's own headers. LeakSanitizer is
# off (detect_leaks=0): it needs ptrace, which containers often forbid. ~20 min fresh build on 2 cores.
# Left out: the tests labelled "long" (tests/CMakeLists.txt: the screening, honesty and front-end
# programs, whole diagnoses), the slowest whole diagnoses of the other programs and the
# whole-command kill/resume/thread-count checks, named in SLOW below (each 30-230 s sanitized,
# together about 60 % of the sanitized suite's CPU time): the code they run is run sanitized by the
# shorter tests of the same programs (truthless: Truthless.ADetectorOffset...,
# Cli.TruthlessDiagnose...; detector families: Diagnosis.AQuadrantNominalOnAPsd...; signatures:
# Signature.NoiseAlone..., Signature.Empirical..., Signature.TruthlessDeadChannel...; interrupted
# and resumed files: Stream.*Resume*, MapStream.*Resumed*), and they all run in the Release suite.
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
# four of the five truthless signature searches (their code: Signature.TruthlessDeadChannel...)
SLOW+='|Signature\.TruthlessNoiseAloneGivesNone'
SLOW+='|Signature\.TruthlessObscurationOnOneElementIsOnItsChannel'
SLOW+='|Signature\.TruthlessCompressedChannelIsItsOwnLevel'
SLOW+='|Signature\.TruthlessSearchIsIdenticalForOneAndTwoThreads'
# and the whole-command kill, resume and thread-count checks (their code: Stream.*, MapStream.*)
SLOW+='|Reliability\.SweepsKilledRepeatedlyThenResumedEqualTheUninterruptedFile'
SLOW+='|Reliability\.TradeKilledRepeatedlyThenResumedEqualsTheUninterruptedFile'
SLOW+='|Reliability\.OneTwoAndFourThreadsGiveByteIdenticalFiles'
SLOW+='|Trade\.ResumeAfterAKillGivesTheSameFile'
ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan -j"$(nproc)" --output-on-failure -LE long -E "^($SLOW)\$"
