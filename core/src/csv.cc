#include "bacsim/core/csv.h"

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace bacsim::core {
namespace {

std::string Trimmed(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::vector<std::string> SplitLine(const std::string& line, const std::string& where) {
  std::vector<std::string> f;
  std::string cur;
  bool quoted = false, was_quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"' && cur.empty() && !was_quoted) {
      quoted = was_quoted = true;
    } else if (c == ',') {
      f.push_back(cur);
      cur.clear();
      was_quoted = false;
    } else {
      cur += c;
    }
  }
  if (quoted) throw std::runtime_error(where + "unclosed quote");
  f.push_back(cur);
  return f;
}

bool ParseNumber(const std::string& s, double* v) {
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (b != e && *b == '+') ++b;
  const auto res = std::from_chars(b, e, *v);
  return !s.empty() && res.ec == std::errc() && res.ptr == e;
}

std::string Counts(const std::vector<size_t>& columns) {
  std::string want;
  for (size_t c : columns) want += (want.empty() ? "" : " or ") + std::to_string(c);
  return want;
}

}  // namespace

std::string CsvFile::Where(const CsvRow& row) const { return path + ":" + std::to_string(row.line) + ": "; }

std::string CsvFile::At(const CsvRow& row, const std::string& column) const {
  return path + ":" + std::to_string(row.line) + ": column " + column;
}

CsvFile ParseCsv(const std::string& text, const std::string& path, const CsvOptions& options) {
  CsvFile csv;
  csv.path = path;
  std::vector<size_t> columns = options.columns;
  if (options.header == CsvHeader::kRequired && columns.empty())
    columns = {SplitLine(options.expected_header, path + ": ").size()};
  size_t expected = columns.size() == 1 ? columns[0] : 0;
  bool first = true;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (Trimmed(line).empty()) continue;
    const std::string where = path + ":" + std::to_string(n) + ": ";
    if (first) {
      first = false;
      bool is_header = false;
      if (options.header == CsvHeader::kRequired) {
        if (line != options.expected_header)
          throw std::runtime_error(where + "header is '" + line + "', expected '" + options.expected_header + "'");
        is_header = true;
      } else if (options.header == CsvHeader::kDetect) {
        is_header = line[0] == '#';
        double v;
        for (const std::string& c : SplitLine(line, where)) is_header = is_header || !ParseNumber(Trimmed(c), &v);
      }
      if (is_header) {
        csv.header = line;
        csv.header_line = n;
        continue;
      }
    }
    if (line[0] == '#') continue;
    CsvRow row;
    row.line = n;
    row.cells = SplitLine(line, where);
    if (options.trim)
      for (std::string& c : row.cells) c = Trimmed(c);
    if (!columns.empty()) {
      if (expected == 0) {
        for (size_t c : columns)
          if (row.cells.size() == c) expected = c;
        if (expected == 0)
          throw std::runtime_error(where + "expected " + Counts(columns) + " columns, got " +
                                   std::to_string(row.cells.size()));
      } else if (row.cells.size() != expected) {
        throw std::runtime_error(where + "expected " + std::to_string(expected) + " columns" +
                                 (columns.size() > 1 ? " (as the first row)" : "") + ", got " +
                                 std::to_string(row.cells.size()));
      }
    }
    csv.rows.push_back(std::move(row));
  }
  if (options.header == CsvHeader::kRequired && csv.header.empty())
    throw std::runtime_error(path + ": empty file, expected header '" + options.expected_header + "'");
  return csv;
}

CsvFile ReadCsv(const std::string& path, const CsvOptions& options) {
  return ParseCsv(ReadTextFile(path, options.max_bytes), path, options);
}

double CsvDouble(const CsvFile& file, const CsvRow& row, size_t col, const std::string& column, bool allow_non_finite) {
  const std::string& s = row.cells.at(col);
  double v = 0.0;
  if (!ParseNumber(s, &v)) throw std::runtime_error(file.At(row, column) + ": '" + s + "' is not a number");
  if (!allow_non_finite && !std::isfinite(v))
    throw std::runtime_error(file.At(row, column) + ": '" + s + "' is not a finite number");
  return v;
}

int64_t CsvInteger(const CsvFile& file, const CsvRow& row, size_t col, const std::string& column, int64_t lo,
                   int64_t hi) {
  const std::string& s = row.cells.at(col);
  int64_t v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size())
    throw std::runtime_error(file.At(row, column) + ": '" + s + "' is not an integer");
  if (v < lo || v > hi)
    throw std::runtime_error(file.At(row, column) + ": " + s + " is not in " + std::to_string(lo) + ".." +
                             std::to_string(hi));
  return v;
}

}  // namespace bacsim::core
