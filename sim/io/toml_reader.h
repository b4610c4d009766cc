#pragma once
// Strict reading of TOML tables: every key read is recorded; a key never read is an error naming
// file, line and key (like pbrt-v4's ReportUnused). Type errors name the expected type.
#include <toml++/toml.h>

#include <array>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "sim/io/errors.h"

namespace quadsun {

class TomlSection {
 public:
  // `path` is the dotted key of this table ("" for the root); `file` names the source in messages.
  TomlSection(const toml::table* table, std::string path, std::shared_ptr<const std::string> file);

  bool Has(const std::string& key) const;
  double Double(const std::string& key, double fallback);
  int64_t Int(const std::string& key, int64_t fallback);
  bool Bool(const std::string& key, bool fallback);
  std::string String(const std::string& key, const std::string& fallback);
  std::array<double, 4> Double4(const std::string& key, const std::array<double, 4>& fallback);
  std::vector<double> Doubles(const std::string& key);
  std::vector<std::string> Strings(const std::string& key);  // missing: empty
  TomlSection& Sub(const std::string& key);                  // missing sub-table reads as empty
  // Records `key` as read without reading it (a key accepted and ignored).
  void MarkUsed(const std::string& key) { used_.insert(key); }
  // Throws InputError for the first key of this table (recursively) that was never read, naming
  // the known keys nearest to it.
  void CheckAllUsed() const;
  // Up to three keys this table knows (read or marked, full dotted keys) within an edit distance
  // of max(2, length / 3) of `key`, nearest first.
  std::vector<std::string> NearestKeys(const std::string& key) const;
  // "file:line: " for a key of this table (or "file: " when unknown).
  std::string Where(const std::string& key) const;
  // The same as data: file, line and the full key (InputError's `where`).
  InputWhere Place(const std::string& key) const;
  std::string Key(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

 private:
  const toml::node* Get(const std::string& key);
  [[noreturn]] void TypeError(const std::string& key, const char* expected) const;
  const toml::table* table_;
  std::string path_;
  std::shared_ptr<const std::string> file_;
  std::set<std::string> used_;
  std::map<std::string, std::shared_ptr<TomlSection>> subs_;
};

// Parse a file; syntax errors become InputError "file:line:col: message".
toml::table ParseTomlFile(const std::string& path);
// The same for text in memory; `name` stands for the file in messages.
toml::table ParseTomlText(const std::string& text, const std::string& name);
// Apply a --set override "dotted.key=value" (value parsed as TOML, else taken as a string).
void ApplyOverride(toml::table& root, const std::string& assignment);
// Line of a dotted key in the root table, 0 when absent.
int KeyLine(const toml::table& root, const std::string& dotted);

}  // namespace quadsun
