#include "sim/io/toml_reader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "sim/io/errors.h"

namespace quadsun {

TomlSection::TomlSection(const toml::table* table, std::string path,
                         std::shared_ptr<const std::string> file)
    : table_(table), path_(std::move(path)), file_(std::move(file)) {}

InputWhere TomlSection::Place(const std::string& key) const {
  int line = 0;
  if (table_) {
    if (const toml::node* n = table_->get(key)) line = static_cast<int>(n->source().begin.line);
    if (line == 0) line = static_cast<int>(table_->source().begin.line);
  }
  return {*file_, line, Key(key)};
}

std::string TomlSection::Where(const std::string& key) const {
  const InputWhere w = Place(key);
  std::ostringstream m;
  m << w.file;
  if (w.line > 0) m << ":" << w.line;
  m << ": ";
  return m.str();
}

bool TomlSection::Has(const std::string& key) const { return table_ && table_->contains(key); }

const toml::node* TomlSection::Get(const std::string& key) {
  used_.insert(key);
  return table_ ? table_->get(key) : nullptr;
}

void TomlSection::TypeError(const std::string& key, const char* expected) const {
  throw InputError(Where(key) + "key '" + Key(key) + "': expected " + expected,
                   InputErrorKind::kBadType, Place(key));
}

double TomlSection::Double(const std::string& key, double fallback) {
  const toml::node* n = Get(key);
  if (!n) return fallback;
  double v;
  if (auto f = n->value_exact<double>()) {
    v = *f;
  } else if (auto i = n->value_exact<int64_t>()) {
    v = static_cast<double>(*i);
  } else {
    TypeError(key, "a number");
  }
  if (!std::isfinite(v))
    throw InputError(Where(key) + "key '" + Key(key) + "': must be finite",
                     InputErrorKind::kBadValue, Place(key));
  return v;
}

int64_t TomlSection::Int(const std::string& key, int64_t fallback) {
  const toml::node* n = Get(key);
  if (!n) return fallback;
  if (auto i = n->value_exact<int64_t>()) return *i;
  TypeError(key, "an integer");
}

bool TomlSection::Bool(const std::string& key, bool fallback) {
  const toml::node* n = Get(key);
  if (!n) return fallback;
  if (auto b = n->value_exact<bool>()) return *b;
  TypeError(key, "true or false");
}

std::string TomlSection::String(const std::string& key, const std::string& fallback) {
  const toml::node* n = Get(key);
  if (!n) return fallback;
  if (auto s = n->value_exact<std::string>()) {
    // One line of text: names and paths end up in titles, file names and the resolved dump, and
    // toml++ writes a string that starts with a newline as a literal block whose first newline a
    // reader drops (found by fuzzing: the dump did not load back to the same scenario).
    for (const char c : *s)
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
        throw InputError(Where(key) + "key '" + Key(key) +
                         "': control character in the string (one line of text expected)");
    return *s;
  }
  TypeError(key, "a string");
}

std::vector<double> TomlSection::Doubles(const std::string& key) {
  const toml::node* n = Get(key);
  std::vector<double> out;
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) TypeError(key, "an array of numbers");
  for (const auto& e : *a) {
    if (auto f = e.value_exact<double>()) {
      out.push_back(*f);
    } else if (auto i = e.value_exact<int64_t>()) {
      out.push_back(static_cast<double>(*i));
    } else {
      TypeError(key, "an array of numbers");
    }
    if (!std::isfinite(out.back()))
      throw InputError(Where(key) + "key '" + Key(key) + "': elements must be finite",
                       InputErrorKind::kBadValue, Place(key));
  }
  return out;
}

std::vector<std::string> TomlSection::Strings(const std::string& key) {
  const toml::node* n = Get(key);
  std::vector<std::string> out;
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) TypeError(key, "an array of strings");
  for (const auto& e : *a) {
    auto v = e.value_exact<std::string>();
    if (!v) TypeError(key, "an array of strings");
    out.push_back(*v);
  }
  return out;
}

std::array<double, 4> TomlSection::Double4(const std::string& key,
                                           const std::array<double, 4>& fallback) {
  if (!Has(key)) {
    used_.insert(key);
    return fallback;
  }
  const std::vector<double> v = Doubles(key);
  if (v.size() != 4) TypeError(key, "an array of 4 numbers [A, B, C, D]");
  return {v[0], v[1], v[2], v[3]};
}

TomlSection& TomlSection::Sub(const std::string& key) {
  const toml::node* n = Get(key);
  const toml::table* t = nullptr;
  if (n) {
    t = n->as_table();
    if (!t) TypeError(key, "a table");
  }
  auto it = subs_.find(key);
  if (it == subs_.end())
    it = subs_.emplace(key, std::make_shared<TomlSection>(t, Key(key), file_)).first;
  return *it->second;
}

namespace {

// Edit distance between two keys: insertions, deletions, substitutions and transpositions of
// neighbours each count 1 (optimal string alignment), so "heigth" is 1 from "height".
size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i)
    for (size_t j = 1; j <= b.size(); ++j) {
      d[i][j] =
          std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

}  // namespace

std::vector<std::string> TomlSection::NearestKeys(const std::string& key) const {
  std::set<std::string> known = used_;
  for (const auto& [k, sub] : subs_) known.insert(k);
  const size_t limit = std::max<size_t>(2, key.size() / 3);
  std::vector<std::pair<size_t, std::string>> near;
  for (const std::string& k : known)
    if (const size_t d = EditDistance(key, k); d <= limit) near.emplace_back(d, Key(k));
  std::sort(near.begin(), near.end());
  std::vector<std::string> out;
  for (size_t i = 0; i < near.size() && i < 3; ++i) out.push_back(near[i].second);
  return out;
}

void TomlSection::CheckAllUsed() const {
  if (!table_) return;
  for (const auto& [k, sub] : subs_) sub->CheckAllUsed();
  for (auto&& [k, v] : *table_) {
    const std::string key(k.str());
    if (!used_.count(key)) {
      std::string nearest;
      for (const std::string& n : NearestKeys(key))
        nearest += (nearest.empty() ? " (nearest: '" : ", '") + n + "'";
      throw InputError(
          Where(key) + "unknown key '" + Key(key) + "'" + (nearest.empty() ? "" : nearest + ")"),
          InputErrorKind::kUnknownKey, Place(key));
    }
  }
}

toml::table ParseTomlFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file", InputErrorKind::kMissingFile, {path});
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseTomlText(ss.str(), path);
}

toml::table ParseTomlText(const std::string& text, const std::string& name) {
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw InputError(name + ":" +
                     std::to_string(1 + std::count(text.begin(), text.begin() + nul, '\n')) +
                     ": not a text file (NUL byte)");
  try {
    return toml::parse(std::string_view(text), std::string_view(name));
  } catch (const toml::parse_error& e) {
    std::ostringstream m;
    m << name << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
      << e.description();
    throw InputError(m.str());
  }
}

void ApplyOverride(toml::table& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set '" + assignment + "': expected key=value");
  const std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, std::string_view("--set"));
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", value}};  // bare word: take it as a string
  }
  toml::table* t = &root;
  std::string rest = key;
  for (;;) {
    const auto dot = rest.find('.');
    if (dot == std::string::npos) break;
    const std::string part = rest.substr(0, dot);
    rest = rest.substr(dot + 1);
    if (!t->contains(part)) t->insert(part, toml::table{});
    toml::node* n = t->get(part);
    if (!n->is_table())
      throw InputError("--set '" + assignment + "': '" + part + "' is not a table");
    t = n->as_table();
  }
  if (rest.empty()) throw InputError("--set '" + assignment + "': empty key");
  t->insert_or_assign(rest, *parsed.get("v"));
}

int KeyLine(const toml::table& root, const std::string& dotted) {
  const toml::node* n = root.at_path(dotted).node();
  return n ? static_cast<int>(n->source().begin.line) : 0;
}

}  // namespace quadsun
