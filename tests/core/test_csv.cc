// The one CSV reader: quoting, header handling, column counts and numbers, each error naming
// file, line and column.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "bacsim/core/csv.h"
#include "common/message_of.h"

namespace bacsim::core {
namespace {

using bacsim::testutil::MessageOf;

TEST(Csv, QuotesCommentsBlankLinesAndCrLf) {
  const CsvFile f = ParseCsv("# a comment header\r\n1,\"x, \"\"y\"\"\",3\r\n\r\n# later comment\n 4 ,b,6\n", "t.csv");
  EXPECT_EQ(f.header, "# a comment header");
  EXPECT_EQ(f.header_line, 1);
  ASSERT_EQ(f.rows.size(), 2u);
  EXPECT_EQ(f.rows[0].line, 2);
  EXPECT_EQ(f.rows[0].cells, (std::vector<std::string>{"1", "x, \"y\"", "3"}));
  EXPECT_EQ(f.rows[1].line, 5);
  EXPECT_EQ(f.rows[1].cells[0], " 4 ");  // not trimmed unless asked
  CsvOptions trim;
  trim.header = CsvHeader::kNone;
  trim.trim = true;
  EXPECT_EQ(ParseCsv("4 , b\n", "t.csv", trim).rows[0].cells, (std::vector<std::string>{"4", "b"}));
  CsvOptions no_header;
  no_header.header = CsvHeader::kNone;
  EXPECT_EQ(MessageOf([&] { ParseCsv("1,\"open\n", "q.csv", no_header); }), "q.csv:1: unclosed quote");
}

TEST(Csv, HeaderDetectedRequiredOrNone) {
  EXPECT_EQ(ParseCsv("t,x\n1,2\n", "d.csv").header, "t,x");    // not all numbers: a header
  EXPECT_EQ(ParseCsv("1,2\n3,4\n", "d.csv").rows.size(), 2u);  // all numbers: a record
  CsvOptions req;
  req.header = CsvHeader::kRequired;
  req.expected_header = "track,reason";
  EXPECT_EQ(ParseCsv("track,reason\n0,a\n", "r.csv", req).rows.size(), 1u);
  EXPECT_EQ(MessageOf([&] { ParseCsv("track,why\n", "r.csv", req); }),
            "r.csv:1: header is 'track,why', expected 'track,reason'");
  EXPECT_EQ(MessageOf([&] { ParseCsv("\n", "r.csv", req); }), "r.csv: empty file, expected header 'track,reason'");
  EXPECT_EQ(MessageOf([&] { ParseCsv("track,reason\n0,a,b\n", "r.csv", req); }), "r.csv:2: expected 2 columns, got 3");
}

TEST(Csv, ColumnCountsAgreeWithTheFirstRow) {
  CsvOptions o;
  o.columns = {4, 7};
  EXPECT_EQ(ParseCsv("1,2,3,4,5,6,7\n", "i.csv", o).rows[0].cells.size(), 7u);
  EXPECT_EQ(MessageOf([&] { ParseCsv("1,2,3\n", "i.csv", o); }), "i.csv:1: expected 4 or 7 columns, got 3");
  EXPECT_EQ(MessageOf([&] { ParseCsv("1,2,3,4\n1,2,3,4,5,6,7\n", "i.csv", o); }),
            "i.csv:2: expected 4 columns (as the first row), got 7");
}

TEST(Csv, NumbersParseWholeAndNameTheColumn) {
  CsvOptions no_header;
  no_header.header = CsvHeader::kNone;
  const CsvFile f = ParseCsv("+1.5,nan,1e400,12,x7,3000000000\n", "n.csv", no_header);
  const CsvRow& r = f.rows[0];
  EXPECT_EQ(CsvDouble(f, r, 0, "a"), 1.5);
  EXPECT_TRUE(std::isnan(CsvDouble(f, r, 1, "b", true)));
  EXPECT_EQ(MessageOf([&] { CsvDouble(f, r, 1, "b"); }), "n.csv:1: column b: 'nan' is not a finite number");
  EXPECT_EQ(MessageOf([&] { CsvDouble(f, r, 2, "c"); }), "n.csv:1: column c: '1e400' is not a number");
  EXPECT_EQ(CsvInteger(f, r, 3, "d", 0, 20), 12);
  EXPECT_EQ(MessageOf([&] { CsvInteger(f, r, 3, "d", 0, 10); }), "n.csv:1: column d: 12 is not in 0..10");
  EXPECT_EQ(MessageOf([&] { CsvInteger(f, r, 4, "e"); }), "n.csv:1: column e: 'x7' is not an integer");
  EXPECT_EQ(CsvInteger(f, r, 5, "f"), 3000000000LL);
}

TEST(Csv, FilesAreReadWithASizeLimit) {
  EXPECT_NE(MessageOf([] { ReadCsv("/nonexistent/x.csv"); }).find("/nonexistent/x.csv: cannot read"),
            std::string::npos);
  EXPECT_NE(MessageOf([] { ReadCsv("/dev/zero"); }).find("/dev/zero: not a regular file"), std::string::npos);
}

}  // namespace
}  // namespace bacsim::core
