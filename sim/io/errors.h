#pragma once
// Bad input: a one-line message naming the problem (file, line, key, row, column). The CLI prints
// it as "quadsun: error: <message>" and exits with status 2, writing no output file.
#include <stdexcept>
#include <string>

namespace quadsun {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

inline constexpr int kExitBadInput = 2;

// A run stopped on request (SIGINT, SIGTERM) between blocks: the temporary output is kept for
// --resume when `keep_output` (WriteAtomically does not remove it), removed otherwise (an output
// that cannot be continued); the CLI prints the message and exits with 130.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(const std::string& what, bool keep_output = true)
      : std::runtime_error(what), keep_output_(keep_output) {}
  bool keep_output() const { return keep_output_; }

 private:
  bool keep_output_;
};
inline constexpr int kExitInterrupted = 130;

}  // namespace quadsun
