#pragma once
// Bad input: a one-line message naming the problem (file, line, key, row, column). The CLI prints
// it as "quadsun: error: <message>" and exits with status 2, writing no output file. Beside the
// message an InputError carries what it is about as data -- its kind and where (file, line, the
// key or option) -- so a caller (the Python module) acts on it without reading the text.
#include <stdexcept>
#include <string>
#include <utility>

namespace quadsun {

enum class InputErrorKind {
  kBadValue,     // a value refused: out of range, not finite, inconsistent with another
  kBadType,      // a value of the wrong type (a string where a number is needed)
  kUnknownKey,   // a key or option that does not exist
  kMissingFile,  // a file that cannot be opened
};

// Where bad input is: each field empty (0) when not known or not meaningful.
struct InputWhere {
  std::string file;  // the file (or the name of the text) read
  int line = 0;      // its 1-based line
  std::string key;   // the key ("sensor.height_mm") or command-line option ("--radius")
};

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what, InputErrorKind kind = InputErrorKind::kBadValue,
                      InputWhere where = {})
      : std::runtime_error(what), kind_(kind), where_(std::move(where)) {}
  InputErrorKind kind() const { return kind_; }
  const InputWhere& where() const { return where_; }

 private:
  InputErrorKind kind_;
  InputWhere where_;
};

// The kind's name, as the Python module gives it ("bad_value", "bad_type", "unknown_key",
// "missing_file").
inline const char* InputErrorKindName(InputErrorKind k) {
  switch (k) {
    case InputErrorKind::kBadType:
      return "bad_type";
    case InputErrorKind::kUnknownKey:
      return "unknown_key";
    case InputErrorKind::kMissingFile:
      return "missing_file";
    case InputErrorKind::kBadValue:
      break;
  }
  return "bad_value";
}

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
