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
// --resume (WriteAtomically does not remove it); the CLI prints the message and exits with 130.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(const std::string& what) : std::runtime_error(what) {}
};
inline constexpr int kExitInterrupted = 130;

}  // namespace quadsun
