#pragma once
// libFuzzer glue: the input goes to a file (the readers take paths, as the CLI does).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tests/fuzz/fuzz_targets.h"

namespace quadsun::fuzz {

inline std::string TempPath(const char* tag) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/quadsun_fuzz_" + std::to_string(getpid()) + tag;
}

inline std::string WriteInput(const uint8_t* data, size_t size, const char* ext) {
  static const std::string path = TempPath(ext);
  return Rewrite(path, std::string(reinterpret_cast<const char*>(data), size));
}

}  // namespace quadsun::fuzz
