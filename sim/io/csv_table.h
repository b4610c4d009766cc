#pragma once
// CSV tables read with libcsv (RFC 4180 quoting). Lines starting with '#' are comments. Errors name
// file, line and column.
#include <string>
#include <vector>

namespace quadsun {

struct CsvTable {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> row_line;  // 1-based line number in the file of each row
  // Index of a column, -1 when absent.
  int Column(const std::string& name) const;
  // Parse a numeric cell; InputError "file:line: column 'name': ..." when not a number.
  double Number(size_t row, int col) const;
};

// Reads the file; throws InputError on I/O, syntax, empty file, duplicated or empty header names,
// or a row whose field count differs from the header's.
CsvTable ReadCsv(const std::string& path);

}  // namespace quadsun
