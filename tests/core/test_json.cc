// core/json.h: the layout and numbers JsonText writes (byte for byte, as the result files have
// them), string escaping, round trips through ParseJson, and the errors of ParseJson and JsonFields.
#include "bacsim/core/json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace bacsim::core {
namespace {

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Json, DefaultLayoutIsOneMemberPerLineWithArraysOfScalarsOnOneLine) {
  Json j;
  j["format"] = "x";
  j["n"] = 3;
  j["list"] = {1.5, 2.0, 0.1};
  j["nested"] = Json::array({Json::array({1, 2, 3}), Json::array({4, 5, 6})});
  j["empty_list"] = Json::array();
  j["empty_map"] = Json::object();
  j["inner"] = {{"b", true}, {"a", nullptr}};  // members in the order given, not sorted
  j["rows"] = Json::array({{{"k", 1}}});
  EXPECT_EQ(JsonText(j),
            "{\n"
            "  \"format\": \"x\",\n"
            "  \"n\": 3,\n"
            "  \"list\": [1.5, 2, 0.1],\n"
            "  \"nested\": [[1, 2, 3], [4, 5, 6]],\n"
            "  \"empty_list\": [],\n"
            "  \"empty_map\": {\n"
            "  },\n"
            "  \"inner\": {\n"
            "    \"b\": true,\n"
            "    \"a\": null\n"
            "  },\n"
            "  \"rows\": [\n"
            "    {\n"
            "      \"k\": 1\n"
            "    }\n"
            "  ]\n"
            "}\n");
}

TEST(Json, StyleKeysPutValuesAndItemsOnOneLineAndWrapNamedMembers) {
  Json j;
  j["axes"] = Json::array({{{"key", "a"}, {"values", {"1", "2"}}}, {{"key", "b"}, {"values", Json::array()}}});
  j["points"] = Json::array();
  j["points"].push_back({{"index", 0}, {"values", {{"a", "1"}}}, {"failure", nullptr}, {"tail", "t"}});
  j["points"].push_back({{"index", 1}, {"values", Json::object()}, {"failure", "f"}, {"tail", "u"}});
  j["none"] = Json::array();
  j["blocks"] = Json::array();
  JsonStyle style;
  style.one_line = {"axes"};
  style.one_line_items = {"points"};
  style.wrap_before = {"failure"};
  style.block_when_empty = {"blocks"};
  EXPECT_EQ(JsonText(j, style),
            "{\n"
            "  \"axes\": [{\"key\": \"a\", \"values\": [\"1\", \"2\"]}, {\"key\": \"b\", \"values\": []}],\n"
            "  \"points\": [\n"
            "    {\"index\": 0, \"values\": {\"a\": \"1\"},\n"
            "     \"failure\": null, \"tail\": \"t\"},\n"
            "    {\"index\": 1, \"values\": {},\n"
            "     \"failure\": \"f\", \"tail\": \"u\"}\n"
            "  ],\n"
            "  \"none\": [],\n"
            "  \"blocks\": [\n"
            "  ]\n"
            "}\n");
}

TEST(Json, NumbersAreWrittenByTheNumberFormatter) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  Json j =
      Json::array({0.1, 1e-07, 3.0, -0.0, 1e21, 123456789.125, nan, inf, -inf, -7, uint64_t{18446744073709551615u}});
  // Shortest round trip (ExactNumber), integers as integers, non-finite as null.
  EXPECT_EQ(JsonText(j), "[0.1, 1e-07, 3, -0, 1e+21, 123456789.125, null, null, null, -7, 18446744073709551615]\n");
  JsonStyle six;
  six.significant = 6;  // timings.json's seconds
  EXPECT_EQ(JsonText(Json::array({1.23456789, 0.000123456789, 1234567.0, 12.0}), six),
            "[1.23457, 0.000123457, 1.23457e+06, 12]\n");
  JsonStyle seventeen;
  seventeen.significant = 17;  // stage_a.json's offset
  EXPECT_EQ(JsonText(Json::array({0.1, 0.0073}), seventeen), "[0.10000000000000001, 0.0073000000000000001]\n");
}

TEST(Json, StringsEscapeQuotesBackslashesAndControlCharactersAndKeepUtf8) {
  EXPECT_EQ(JsonString("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(JsonString("l1\nl2\r\t"), "\"l1\\nl2\\r\\t\"");
  EXPECT_EQ(JsonString(std::string("\x01\x08\x0c\x1f\x7f", 5)), "\"\\u0001\\u0008\\u000c\\u001f\x7f\"");
  EXPECT_EQ(JsonString(std::string("nul\0end", 7)), "\"nul\\u0000end\"");
  EXPECT_EQ(JsonString("gr\xc3\xbc\xc3\x9f"
                       "e \xe2\x86\x92 \xf0\x9f\x99\x82"),
            "\"gr\xc3\xbc\xc3\x9f"
            "e \xe2\x86\x92 \xf0\x9f\x99\x82\"");
  EXPECT_EQ(JsonString("t\xff"
                       "q"),
            "\"t\\ufffdq\"");  // not UTF-8: U+FFFD
  EXPECT_EQ(JsonString("\xc0\xaf|\xed\xa0\x80|\xe2\x86"), "\"\\ufffd\\ufffd|\\ufffd\\ufffd\\ufffd|\\ufffd\\ufffd\"");
  // What JsonString writes, nlohmann reads back as the same string (a valid UTF-8 one).
  const std::string s = "q\"\\/\n\x01\x1f ok \xc3\xa9\xe2\x82\xac\xf0\x9f\x99\x82";
  EXPECT_EQ(ParseJson(JsonString(s), "s").get<std::string>(), s);
  EXPECT_EQ(ParseJson(JsonString("bad\xff"), "s").get<std::string>(), "bad\xef\xbf\xbd");
}

TEST(Json, WhatIsWrittenReadsBackTheSame) {
  Json j;
  j["text"] = "line\nbreak \xc3\xa9 \"quoted\"";
  j["doubles"] = {0.1, 1.0 / 3.0, 6.02214076e23, 5e-324, -2.5, 1e-300};
  j["int"] = -42;
  j["big"] = uint64_t{12345678901234567890u};
  j["flags"] = {true, false};
  j["none"] = nullptr;
  j["z_first"] = {{"z", 1}, {"a", {{"deep", Json::array({Json::array({1}), Json::array()})}}}};
  const Json back = ParseJson(JsonText(j), "round trip");
  EXPECT_EQ(back, j);
  EXPECT_EQ(JsonText(back), JsonText(j));  // the same bytes, key order included
  EXPECT_EQ(back["doubles"][1].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(back["z_first"].begin().key(), "z");
}

TEST(Json, ASyntaxErrorNamesTheSourceLineAndColumn) {
  std::string e = MessageOf([] { ParseJson("{\n  \"a\": 1,\n  \"b\": }\n", "f.json"); });
  EXPECT_EQ(e.rfind("f.json:3:8: ", 0), 0u) << e;
  EXPECT_NE(e.find("unexpected '}'"), std::string::npos) << e;
  e = MessageOf([] { ParseJson("{\"scenario\": [1, 2", "grid.json"); });
  EXPECT_EQ(e.rfind("grid.json:1:19: ", 0), 0u) << e;
  EXPECT_NE(e.find("unexpected end of input"), std::string::npos) << e;
  e = MessageOf([] { ParseJson("", "empty.json"); });
  EXPECT_EQ(e.rfind("empty.json:1:1: ", 0), 0u) << e;
  e = MessageOf([] { ParseJson("[1]\n[2]", "two.json"); });
  EXPECT_EQ(e.rfind("two.json:2:1: ", 0), 0u) << e;
  e = MessageOf([] { ParseJson("[1, 1e999]", "big.json"); });
  EXPECT_EQ(e, "big.json: number overflow parsing '1e999'");
  e = MessageOf([] { ReadJsonFile("/nonexistent/dir/x.json"); });
  EXPECT_NE(e.find("/nonexistent/dir/x.json"), std::string::npos) << e;
}

TEST(Json, FieldsNameTheFileAndTheKeyPath) {
  const Json doc = ParseJson(
      R"({"s": "x", "n": 2.5, "i": 7, "neg": -1, "b": true, "o": {"list": [{"k": "v"}, {"k": 3}]},
          "strs": ["a", 1], "big": 3000000000})",
      "doc.json");
  const JsonFields f(doc, "doc.json");
  EXPECT_EQ(f.String("s"), "x");
  EXPECT_EQ(f.Number("n"), 2.5);
  EXPECT_EQ(f.Number("i"), 7.0);
  EXPECT_EQ(f.Integer("i"), 7);
  EXPECT_TRUE(f.Bool("b"));
  EXPECT_TRUE(f.Has("o"));
  EXPECT_FALSE(f.Has("absent"));
  EXPECT_EQ(MessageOf([&] { f.String("absent"); }), "doc.json: 'absent': missing");
  EXPECT_EQ(MessageOf([&] { f.String("n"); }), "doc.json: 'n': is a number, expected a string");
  EXPECT_EQ(MessageOf([&] { f.Integer("n"); }), "doc.json: 'n': is a number, expected an integer");
  EXPECT_EQ(MessageOf([&] { f.Integer("i", 0, 5); }), "doc.json: 'i': 7 is outside [0, 5]");
  EXPECT_EQ(MessageOf([&] { f.Integer("big"); }), "doc.json: 'big': 3000000000 is outside [-2147483648, 2147483647]");
  EXPECT_EQ(MessageOf([&] { f.Unsigned("neg"); }), "doc.json: 'neg': -1 is negative, expected an unsigned integer");
  EXPECT_EQ(MessageOf([&] { f.Bool("s"); }), "doc.json: 's': is a string, expected true or false");
  EXPECT_EQ(MessageOf([&] { f.Object("s"); }), "doc.json: 's' is a string, expected an object");
  const std::vector<JsonFields> list = f.Object("o").Objects("list");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].String("k"), "v");
  EXPECT_EQ(MessageOf([&] { list[1].String("k"); }), "doc.json: 'o.list[1].k': is an integer, expected a string");
  EXPECT_EQ(MessageOf([&] { f.Strings("strs"); }), "doc.json: 'strs[1]': is an integer, expected a string");
  EXPECT_EQ(MessageOf([&] { JsonFields(ParseJson("[1]", "a.json"), "a.json"); }),
            "a.json: the top level is an array, expected an object");
}

}  // namespace
}  // namespace bacsim::core
