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

// What libcsv's callbacks build: the header's fields, then every record's cells into the table's
// buffer (the field count checked per record against the header's).
struct ParseState {
  CsvTable* t = nullptr;
  std::vector<std::string> header;
  bool in_header = true;
  size_t fields = 0;     // of the current record
  size_t records = 0;    // completed, the header included
  long bad_record = -1;  // first data record with another field count than the header's
  size_t bad_fields = 0;
};

void OnField(void* s, size_t len, void* data) {
  auto* st = static_cast<ParseState*>(data);
  ++st->fields;
  if (st->in_header) {
    st->header.emplace_back(static_cast<const char*>(s), len);
    return;
  }
  if (st->bad_record >= 0) return;
  st->t->cells_.append(static_cast<const char*>(s), len);
  st->t->cells_.push_back('\0');
  st->t->start_.push_back(st->t->cells_.size());
}
void OnRow(int, void* data) {
  auto* st = static_cast<ParseState*>(data);
  if (!st->in_header && st->bad_record < 0 && st->fields != st->header.size()) {
    st->bad_record = static_cast<long>(st->records);
    st->bad_fields = st->fields;
  }
  st->in_header = false;
  st->fields = 0;
  ++st->records;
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
  const std::string cell = Trim(std::string(Cell(row, col)));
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
  if (!in) throw InputError(path + ": cannot open file", InputErrorKind::kMissingFile, {path});
  // The parser, freed however the read ends.
  struct Parser {
    csv_parser p;
    bool ok = csv_init(&p, CSV_STRICT | CSV_STRICT_FINI) == 0;
    ~Parser() {
      if (ok) csv_free(&p);
    }
  } parser;
  if (!parser.ok) throw InputError(path + ": csv init failed");
  csv_parser& p = parser.p;
  CsvTable t;
  t.path = path;
  t.start_.push_back(0);
  ParseState st;
  st.t = &t;
  std::vector<int> lines;  // the file line of each record (one record per non-comment line)
  // The non-comment lines, parsed in chunks of whole lines of at least kChunk bytes (a small file
  // in one call): the text is never held whole.
  constexpr size_t kChunk = size_t{4} << 20;
  std::string text, line;
  text.reserve(kChunk + 4096);
  int lineno = 0;
  auto parse = [&](bool last) {
    const size_t n = csv_parse(&p, text.data(), text.size(), OnField, OnRow, &st);
    if (n != text.size() || (last && csv_fini(&p, OnField, OnRow, &st) != 0)) {
      const size_t rec = st.records;
      const std::string msg = csv_strerror(csv_error(&p));
      throw InputError(path + ":" + std::to_string(rec < lines.size() ? lines[rec] : lineno) +
                       ": " + msg);
    }
    text.clear();
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find('\0') != std::string::npos)
      throw InputError(path + ":" + std::to_string(lineno) + ": not a text file (NUL byte)");
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    lines.push_back(lineno);
    text += line;
    text += '\n';
    if (text.size() >= kChunk) parse(false);
  }
  if (lines.empty()) throw InputError(path + ": empty file (no header)");
  parse(true);
  std::set<std::string> seen;
  for (auto& h : st.header) {
    const std::string name = Trim(h);
    if (name.empty())
      throw InputError(path + ":" + std::to_string(lines[0]) + ": empty column name in header");
    if (!seen.insert(name).second)
      throw InputError(path + ":" + std::to_string(lines[0]) + ": duplicated column '" + name +
                       "'");
    t.header.push_back(name);
  }
  if (st.bad_record >= 0) {
    const size_t r = static_cast<size_t>(st.bad_record);
    std::ostringstream m;
    m << path << ":" << (r < lines.size() ? lines[r] : lineno) << ": " << st.bad_fields
      << " fields, header has " << t.header.size();
    throw InputError(m.str());
  }
  for (size_t r = 1; r < st.records; ++r)
    t.row_line.push_back(r < lines.size() ? lines[r] : lineno);
  return t;
}

}  // namespace quadsun
