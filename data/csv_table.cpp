#include "data/csv_table.h"

#include <cmath>
#include <cstdlib>

#include "core/error.h"
#include "data/file_util.h"

namespace caslayout::data {

size_t CsvTable::column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  std::string cols;
  for (const auto& h : header) cols += (cols.empty() ? "" : ", ") + h;
  throw InputError(SourceLoc{file, 1, 0, name}, "missing CSV column \"" + name + "\" (columns: " + cols + ")");
}

bool CsvTable::has_column(const std::string& name) const {
  for (const auto& h : header)
    if (h == name) return true;
  return false;
}

void CsvTable::fail(size_t row, const std::string& col, const std::string& what) const {
  throw InputError(SourceLoc{file, row < lines.size() ? lines[row] : 0, 0, col}, what);
}

double CsvTable::number(size_t row, size_t col) const {
  const std::string& s = rows[row][col];
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
    fail(row, col < header.size() ? header[col] : "column " + std::to_string(col + 1),
         "expected a finite number, found \"" + s + "\"");
  return v;
}

CsvTable parse_csv(const std::string& text, const std::string& file, bool has_header) {
  CsvTable t;
  t.file = file;
  std::vector<std::string> rec;
  std::string field;
  bool in_quotes = false, field_started = false;
  int line = 1, rec_line = 1;
  size_t width = 0;
  auto end_record = [&]() {
    rec.push_back(field);
    field.clear();
    bool blank = rec.size() == 1 && rec[0].empty() && !field_started;
    if (!blank) {
      if (t.header.empty() && t.rows.empty() && has_header) {
        t.header = rec;
        width = rec.size();
      } else {
        if (width == 0) width = rec.size();
        if (rec.size() != width)
          throw InputError(SourceLoc{file, rec_line, 0, ""},
                           detail::cat("expected ", width, " CSV fields, found ", rec.size()));
        t.rows.push_back(rec);
        t.lines.push_back(rec_line);
      }
    }
    rec.clear();
    field_started = false;
  };
  for (size_t i = 0; i < text.size(); ++i) {
    char c = text[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') field += '"', ++i;
        else in_quotes = false;
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    if (c == '"') {
      in_quotes = true;
      field_started = true;
    } else if (c == ',') {
      rec.push_back(field);
      field.clear();
      field_started = true;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      end_record();
      ++line;
      rec_line = line;
    } else {
      field += c;
      field_started = true;
    }
  }
  if (in_quotes) throw InputError(SourceLoc{file, rec_line, 0, ""}, "unterminated quoted CSV field");
  if (!field.empty() || !rec.empty() || field_started) end_record();
  return t;
}

CsvTable read_csv(const std::string& path, bool has_header) {
  return parse_csv(read_text_file(path), path, has_header);
}

}  // namespace caslayout::data
