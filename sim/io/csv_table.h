#pragma once
// CSV tables read with libcsv (RFC 4180 quoting). Lines starting with '#' are comments. Errors name
// file, line and column.
#include <string>
#include <string_view>
#include <vector>

namespace quadsun {

struct CsvTable {
  std::string path;
  std::vector<std::string> header;
  std::vector<int> row_line;  // 1-based line number in the file of each row
  size_t Rows() const { return row_line.size(); }
  // The cell's text, NUL-terminated in place (data()[size()] == '\0', for strtod).
  std::string_view Cell(size_t row, size_t col) const {
    const size_t i = row * header.size() + col;
    return std::string_view(cells_.data() + start_[i], start_[i + 1] - start_[i] - 1);
  }
  // Index of a column, -1 when absent.
  int Column(const std::string& name) const;
  // Parse a numeric cell; InputError "file:line: column 'name': ..." when not a number.
  double Number(size_t row, int col) const;

  // Every data cell in one buffer, row by row, each followed by a NUL; start_[i] is cell i's
  // offset (one past the last: the buffer's size). ~1/10 of a string per cell at 6e5 rows.
  std::string cells_;
  std::vector<size_t> start_;
};

// Reads the file (its non-comment lines parsed by libcsv in chunks of whole lines); throws InputError on I/O,
// syntax, empty file, duplicated or empty header names, or a row whose field count differs from
// the header's.
CsvTable ReadCsv(const std::string& path);

}  // namespace quadsun
