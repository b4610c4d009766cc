// libFuzzer target: recording_hdf5 reader (what it checks: tests/fuzz/fuzz_targets.h).
// scripts/fuzz.sh runs it.
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = quadsun::fuzz::WriteInput(data, size, ".h5");
  quadsun::fuzz::RecordingHdf5(path);
  return 0;
}
