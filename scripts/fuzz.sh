#!/usr/bin/env bash
# Builds the libFuzzer targets with clang-14 (ASan + UBSan, reports fatal) into build-fuzz/ and runs
# each for SECONDS (default 60) from a seed corpus of the project's own valid and malformed inputs.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]   (targets: scenario recording_csv recording_hdf5
# calibration). A crash leaves crash-<hash> in build-fuzz/artifacts/ and fails the script; copy it to
# tests/fuzz/regressions/<target>/ (replayed by the sanitized test suite) and fix the reader.
# -seed=1: a CI run replays the same input sequence, so a finding there can be reproduced (the
# number of executions in SECONDS depends on the machine's load). QUADSUN_FUZZ_JOBS: targets run at
# once (default: the number of cores).
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}
shift || true
TARGETS=${*:-scenario recording_csv recording_hdf5 calibration}
scripts/setup.sh --fuzz
# -g1: line tables only (a crash's stack, file:line), a faster build than -g.
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
  -DCMAKE_CXX_COMPILER=clang++-14 -DQUADSUN_FUZZ=ON -DQUADSUN_BUILD_TESTS=OFF -DQUADSUN_BUILD_BENCH=OFF
cmake --build build-fuzz -j"$(nproc)" --target $(for t in $TARGETS; do echo -n "fuzz_$t "; done)
mkdir -p build-fuzz/artifacts
seeds() {  # the seed corpus of a target: files of the matching kind from the source tree
  case $1 in
    scenario) ls scenarios/*.toml scenarios/diagnosis/*.toml tests/bad_inputs/scen_*.toml \
                tests/data/recordings/*/truth.toml ;;
    recording_csv) ls tests/bad_inputs/rec_*.csv; head -c 20000 tests/data/recordings/dev_null/recording.csv > build-fuzz/seed_head.csv; echo build-fuzz/seed_head.csv ;;
    recording_hdf5) ls tests/bad_inputs/rec_*.h5 tests/fuzz/seeds/*.h5 ;;
    calibration) ls tests/bad_inputs/cal_*.toml tests/fuzz/seeds/*.cal.toml ;;
  esac
}
# The targets run two at a time (one per core of the 2-core CI machine), each with its own log.
run() {
  local t=$1 corpus=build-fuzz/corpus/$1
  ASAN_OPTIONS=detect_leaks=0 build-fuzz/tests/fuzz/fuzz_"$t" "$corpus" -max_total_time="$SECONDS_EACH" \
    -max_len=65536 -timeout=10 -rss_limit_mb=2048 -artifact_prefix=build-fuzz/artifacts/"$t"- \
    -seed=1 -print_final_stats=1 2>build-fuzz/fuzz_"$t".log
}
for t in $TARGETS; do
  corpus=build-fuzz/corpus/$t
  mkdir -p "$corpus"
  for f in $(seeds "$t"); do cp "$f" "$corpus/"; done
  [ -d "tests/fuzz/regressions/$t" ] && cp tests/fuzz/regressions/"$t"/* "$corpus/" 2>/dev/null || true
done
JOBS=${QUADSUN_FUZZ_JOBS:-$(nproc)}
status=0
set -- $TARGETS
while [ $# -gt 0 ]; do
  pids=() names=()
  for _ in $(seq "$JOBS"); do
    [ $# -gt 0 ] || break
    echo "== fuzz_$1 for ${SECONDS_EACH} s"
    run "$1" & pids+=($!) names+=("$1")
    shift
  done
  for i in "${!pids[@]}"; do
    wait "${pids[$i]}" || status=1
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb|ERROR|SUMMARY" \
      build-fuzz/fuzz_"${names[$i]}".log | sed "s/^/fuzz_${names[$i]}: /" || true
  done
done
exit $status
