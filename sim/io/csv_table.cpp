#include "sim/io/csv_table.h"

#include <csv.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "sim/io/errors.h"

namespace quadsun {
namespace {

struct ParseState {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> current;
};

void OnField(void* s, size_t len, void* data) {
  auto* st = static_cast<ParseState*>(data);
  st->current.emplace_back(static_cast<const char*>(s), len);
}
void OnRow(int, void* data) {
  auto* st = static_cast<ParseState*>(data);
  st->records.push_back(std::move(st->current));
  st->current.clear();
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace

int CsvTable::Column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

double CsvTable::Number(size_t row, int col) const {
  const std::string cell = Trim(rows[row][col]);
  std::ostringstream where;
  where << path << ":" << row_line[row] << ": column '" << header[col] << "': ";
  if (cell.empty()) throw InputError(where.str() + "empty value");
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(cell.c_str(), &end);
  if (end != cell.c_str() + cell.size() || errno == ERANGE)
    throw InputError(where.str() + "not a number '" + cell.substr(0, 40) + "'");
  return v;
}

CsvTable ReadCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::vector<int> lines;
  std::string text, line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find('\0') != std::string::npos)
      throw InputError(path + ":" + std::to_string(lineno) + ": not a text file (NUL byte)");
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    lines.push_back(lineno);
    text += line;
    text += '\n';
  }
  if (lines.empty()) throw InputError(path + ": empty file (no header)");
  csv_parser p;
  if (csv_init(&p, CSV_STRICT | CSV_STRICT_FINI) != 0) throw InputError(path + ": csv init failed");
  ParseState st;
  const size_t n = csv_parse(&p, text.data(), text.size(), OnField, OnRow, &st);
  if (n != text.size() || csv_fini(&p, OnField, OnRow, &st) != 0) {
    const int rec = static_cast<int>(st.records.size());
    const int at = rec < static_cast<int>(lines.size()) ? lines[rec] : lineno;
    const std::string msg = csv_strerror(csv_error(&p));
    csv_free(&p);
    throw InputError(path + ":" + std::to_string(at) + ": " + msg);
  }
  csv_free(&p);
  CsvTable t;
  t.path = path;
  std::set<std::string> seen;
  for (auto& h : st.records[0]) {
    const std::string name = Trim(h);
    if (name.empty())
      throw InputError(path + ":" + std::to_string(lines[0]) + ": empty column name in header");
    if (!seen.insert(name).second)
      throw InputError(path + ":" + std::to_string(lines[0]) + ": duplicated column '" + name +
                       "'");
    t.header.push_back(name);
  }
  for (size_t r = 1; r < st.records.size(); ++r) {
    const int at = r < lines.size() ? lines[r] : lineno;
    if (st.records[r].size() != t.header.size()) {
      std::ostringstream m;
      m << path << ":" << at << ": " << st.records[r].size() << " fields, header has "
        << t.header.size();
      throw InputError(m.str());
    }
    t.rows.push_back(std::move(st.records[r]));
    t.row_line.push_back(at);
  }
  return t;
}

}  // namespace quadsun
