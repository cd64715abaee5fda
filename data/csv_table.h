#pragma once
// A small RFC-4180 CSV reader (quoted fields, "" escapes, CRLF) that keeps line
// numbers and column names for error messages.
#include <map>
#include <string>
#include <vector>

namespace caslayout::data {

struct CsvTable {
  std::string file;
  std::vector<std::string> header;        // empty when read without a header
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;                 // 1-based line of each row

  // Index of a named column; throws InputError naming the file if absent.
  size_t column(const std::string& name) const;
  bool has_column(const std::string& name) const;
  // Throws InputError "file:line: column: ..." for a bad cell.
  [[noreturn]] void fail(size_t row, const std::string& col, const std::string& what) const;
  double number(size_t row, size_t col) const;  // finite number or throws
};

// Parses CSV text. With has_header the first record names the columns. Every
// row must have as many fields as the first record (else InputError).
CsvTable parse_csv(const std::string& text, const std::string& file, bool has_header);
CsvTable read_csv(const std::string& path, bool has_header);

}  // namespace caslayout::data
