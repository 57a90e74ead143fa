// The one JSON writer and reader of bacsim. Documents are built as nlohmann::ordered_json (members
// in the order they are set) and written by JsonText, which prints every number through
// number_text.h and every string through JsonString, in the layout a JsonStyle names; files are
// read back by ParseJson / ReadJsonFile and their members taken through JsonFields, whose errors
// name the file and the key.
#pragma once

#include <climits>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bacsim/core/text_io.h"

namespace bacsim::core {

using Json = nlohmann::ordered_json;

// The layout of a written document. By default an object is written one member per line,
// indented by 2 per level ("{\n  \"a\": 1,\n  \"b\": 2\n}"; an empty one "{\n<indent>}"), an array
// that holds no object on one line ("[1, 2]", "[[1, 2], [3]]", "[]"), an array holding an object
// one element per line. The key lists change that for the members of those names, wherever they
// are in the document:
struct JsonStyle {
  // Numbers as ExactNumber (0) or as ReadableNumber with this many significant digits. Integers
  // are written as integers, a non-finite double as null.
  int significant = 0;
  std::vector<std::string> one_line;          // the value, whatever it holds, on one line
  std::vector<std::string> one_line_items;    // an array each of whose elements is on one line
  std::vector<std::string> wrap_before;       // in a one-line object: this member starts a new
                                              // line, indented one past the object's line
  std::vector<std::string> block_when_empty;  // an empty array as "[\n<indent>]"
};

// s as a JSON string literal, quotes included: ", \ and control characters escaped (\n, \r, \t,
// else \u00XX), UTF-8 as it is; a byte that is not UTF-8 is written as \ufffd, so that the JSON is
// valid whatever s holds.
std::string JsonString(const std::string& s);

// The document as text, ending in a line break.
std::string JsonText(const Json& doc, const JsonStyle& style = {});

// JsonText written atomically (WriteAtomically).
void WriteJsonFile(const std::string& path, const Json& doc, const JsonStyle& style = {},
                   Parent parent = Parent::kMustExist);

// The JSON document in text; a syntax error throws std::runtime_error
// "source:LINE:COLUMN: what" (line and column from 1).
Json ParseJson(const std::string& text, const std::string& source);

// ReadTextFile(path), then ParseJson(text, path).
Json ReadJsonFile(const std::string& path);

// The members of a JSON object, taken by type. The object belongs to a document that must outlive
// this view. Every error is a std::runtime_error naming the file and the key's path in the
// document: "run.json: 'seed': a string, expected an unsigned integer", "sweep.json:
// 'points[2].name': missing".
class JsonFields {
 public:
  // Throws unless value is an object; path is the object's place in the document ("" the top).
  JsonFields(const Json& value, std::string file, std::string path = "");
  bool Has(const std::string& key) const;
  const Json& At(const std::string& key) const;  // present, of any type
  std::string String(const std::string& key) const;
  double Number(const std::string& key) const;  // finite: null is refused
  long long Integer(const std::string& key, long long lo = INT_MIN, long long hi = INT_MAX) const;
  uint64_t Unsigned(const std::string& key) const;
  bool Bool(const std::string& key) const;
  JsonFields Object(const std::string& key) const;
  std::vector<JsonFields> Objects(const std::string& key) const;   // an array of objects
  std::vector<std::string> Strings(const std::string& key) const;  // an array of strings
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;
  const std::string& file() const { return file_; }

 private:
  std::string Where(const std::string& key) const;
  const Json* value_;
  std::string file_, path_;
};

}  // namespace bacsim::core
