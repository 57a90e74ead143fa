// The one CSV reader: every CSV file bacsim reads (dataset rows, result files, the calibration's
// bias file, a method's failures) goes through it, so that every file gets the same rules and
// every error names file, line and column.
//
// Rules: one record per line (LF or CR LF); cells split at commas, a cell may be quoted "..." with
// "" for a quote (commas inside quotes kept); blank lines skipped; lines starting with '#' are
// comments except where they are the header. The file is read whole through ReadTextFile (regular
// files below a size limit only).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bacsim/core/text_io.h"

namespace bacsim::core {

struct CsvRow {
  int line = 0;                    // 1-based line in the file
  std::vector<std::string> cells;  // as read (quotes removed), not trimmed
};

struct CsvFile {
  std::string path;
  std::string header;  // the header line as read ("" when the file has none)
  int header_line = 0;
  std::vector<CsvRow> rows;

  // "path:line: " of a row, for messages.
  std::string Where(const CsvRow& row) const;
  // "path:line: column NAME" of a row.
  std::string At(const CsvRow& row, const std::string& column) const;
};

enum class CsvHeader {
  kNone,      // every line is a record
  kRequired,  // the first non-blank line must be CsvOptions::expected_header exactly
  kDetect,    // the first non-blank line is the header when it starts with '#' or is not all numbers
};

struct CsvOptions {
  CsvHeader header = CsvHeader::kDetect;
  std::string expected_header;  // with kRequired; also fixes the column count
  // Allowed column counts of the records; empty: any. With several, the first record picks one
  // and every other must agree.
  std::vector<size_t> columns;
  bool trim = false;  // strip spaces and tabs around each cell
  long long max_bytes = kMaxTextFileBytes;
};

// Throws std::runtime_error naming the file (and line) on a missing or oversized file, a wrong
// header, an unclosed quote or a wrong column count.
CsvFile ReadCsv(const std::string& path, const CsvOptions& options = {});
// The same rules on text already in memory; `path` names it in messages.
CsvFile ParseCsv(const std::string& text, const std::string& path, const CsvOptions& options = {});

// A cell as a number: the whole cell must parse (a leading '+' allowed). Finite only unless
// allow_non_finite (then nan, inf, -inf are accepted). Throws "path:line: column NAME: 'x' is not
// a (finite) number".
double CsvDouble(const CsvFile& file, const CsvRow& row, size_t col, const std::string& column,
                 bool allow_non_finite = false);
// A cell as a whole number in [lo, hi]. Throws naming file, line and column.
int64_t CsvInteger(const CsvFile& file, const CsvRow& row, size_t col, const std::string& column,
                   int64_t lo = INT64_MIN, int64_t hi = INT64_MAX);

}  // namespace bacsim::core
