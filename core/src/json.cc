#include "bacsim/core/json.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "bacsim/core/number_text.h"

namespace bacsim::core {
namespace {

bool Listed(const std::vector<std::string>& keys, const std::string& key) {
  return !key.empty() && std::find(keys.begin(), keys.end(), key) != keys.end();
}

bool HoldsObject(const Json& v) {
  if (v.is_object()) return true;
  if (!v.is_array()) return false;
  return std::any_of(v.begin(), v.end(), [](const Json& e) { return HoldsObject(e); });
}

// JsonText's walk over the document: one method per layout.
class Writer {
 public:
  explicit Writer(const JsonStyle& style) : style_(style) {}
  std::string out;

  // v, the value of member `key` ("" for an array element), starting on a line indented by
  // `indent`; one_line when a container around it is written on one line.
  void Value(const Json& v, const std::string& key, int indent, bool one_line) {
    if (v.is_object()) {
      one_line ? LineObject(v, indent) : BlockObject(v, indent);
    } else if (v.is_array()) {
      const bool block = !one_line && (HoldsObject(v) || (v.empty() && Listed(style_.block_when_empty, key)));
      block ? BlockArray(v, key, indent) : LineArray(v, indent);
    } else {
      Scalar(v);
    }
  }

 private:
  void Indent(int n) { out.append(static_cast<size_t>(n), ' '); }

  void Key(const std::string& key) {
    out += JsonString(key);
    out += ": ";
  }

  void BlockObject(const Json& v, int indent) {
    out += '{';
    bool first = true;
    for (const auto& [key, member] : v.items()) {
      out += first ? "\n" : ",\n";
      first = false;
      Indent(indent + 2);
      Key(key);
      Value(member, key, indent + 2, Listed(style_.one_line, key));
    }
    out += '\n';
    Indent(indent);
    out += '}';
  }

  void BlockArray(const Json& v, const std::string& key, int indent) {
    out += '[';
    bool first = true;
    for (const Json& e : v) {
      out += first ? "\n" : ",\n";
      first = false;
      Indent(indent + 2);
      Value(e, "", indent + 2, Listed(style_.one_line_items, key));
    }
    out += '\n';
    Indent(indent);
    out += ']';
  }

  void LineObject(const Json& v, int indent) {
    out += '{';
    bool first = true;
    for (const auto& [key, member] : v.items()) {
      if (!first && Listed(style_.wrap_before, key)) {
        out += ",\n";
        Indent(indent + 1);
      } else if (!first) {
        out += ", ";
      }
      first = false;
      Key(key);
      Value(member, key, indent + 1, true);
    }
    out += '}';
  }

  void LineArray(const Json& v, int indent) {
    out += '[';
    bool first = true;
    for (const Json& e : v) {
      if (!first) out += ", ";
      first = false;
      Value(e, "", indent, true);
    }
    out += ']';
  }

  void Scalar(const Json& v) {
    switch (v.type()) {
      case Json::value_t::string:
        out += JsonString(v.get_ref<const std::string&>());
        break;
      case Json::value_t::boolean:
        out += v.get<bool>() ? "true" : "false";
        break;
      case Json::value_t::number_integer:
        out += std::to_string(v.get<int64_t>());
        break;
      case Json::value_t::number_unsigned:
        out += std::to_string(v.get<uint64_t>());
        break;
      case Json::value_t::number_float:
        Float(v.get<double>());
        break;
      case Json::value_t::null:
        out += "null";
        break;
      default:
        throw std::invalid_argument(std::string("JsonText: a ") + v.type_name() + " value cannot be written");
    }
  }

  void Float(double x) {
    if (!std::isfinite(x)) {
      out += "null";
    } else {
      out += style_.significant > 0 ? ReadableNumber(x, style_.significant) : ExactNumber(x);
    }
  }

  const JsonStyle& style_;
};

// nlohmann's message without its "[json.exception.parse_error.101] parse error at line L, column C: "
// prefix.
std::string ParseWhat(const std::string& message) {
  size_t at = message.find("column ");
  if (at != std::string::npos) at = message.find(": ", at);
  if (at == std::string::npos) {
    at = message.find("] ");
    return at == std::string::npos ? message : message.substr(at + 2);
  }
  return message.substr(at + 2);
}

const char* TypeName(const Json& v) {
  switch (v.type()) {
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
      return "an integer";
    case Json::value_t::number_float:
      return "a number";
    case Json::value_t::null:
      return "null";
    default:
      return "a value";
  }
}

}  // namespace

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (size_t at = 0; at < s.size(); ++at) {
    const unsigned char c = static_cast<unsigned char>(s[at]);
    if (c >= 0x80) {  // UTF-8 as it is; a byte that is not UTF-8 becomes U+FFFD: the JSON stays valid
      const size_t n = Utf8Length(s, at);
      if (n == 0) {
        out += "\\ufffd";
      } else {
        out.append(s, at, n);
        at += n - 1;
      }
      continue;
    }
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  return out + "\"";
}

std::string JsonText(const Json& doc, const JsonStyle& style) {
  Writer w(style);
  w.Value(doc, "", 0, false);
  return w.out + "\n";
}

void WriteJsonFile(const std::string& path, const Json& doc, const JsonStyle& style, Parent parent) {
  WriteAtomically(path, JsonText(doc, style), parent);
}

Json ParseJson(const std::string& text, const std::string& source) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    // The line and column of byte e.byte (counted from 1; past the end at an early end of text).
    const size_t end = std::min<size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    const size_t line = 1 + static_cast<size_t>(std::count(text.begin(), text.begin() + end, '\n'));
    const size_t line_start = text.rfind('\n', end == 0 ? 0 : end - 1);
    const size_t column = end - (line_start == std::string::npos || end == 0 ? 0 : line_start + 1) + 1;
    throw std::runtime_error(source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " +
                             ParseWhat(e.what()));
  } catch (const Json::exception& e) {  // a number beyond a double's range, ...
    throw std::runtime_error(source + ": " + ParseWhat(e.what()));
  }
}

Json ReadJsonFile(const std::string& path) { return ParseJson(ReadTextFile(path), path); }

JsonFields::JsonFields(const Json& value, std::string file, std::string path)
    : value_(&value), file_(std::move(file)), path_(std::move(path)) {
  if (!value.is_object())
    throw std::runtime_error(file_ + ": " + (path_.empty() ? "the top level" : "'" + path_ + "'") + " is " +
                             TypeName(value) + ", expected an object");
}

std::string JsonFields::Where(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

void JsonFields::Fail(const std::string& key, const std::string& what) const {
  throw std::runtime_error(file_ + ": '" + Where(key) + "': " + what);
}

bool JsonFields::Has(const std::string& key) const { return value_->contains(key); }

const Json& JsonFields::At(const std::string& key) const {
  const auto it = value_->find(key);
  if (it == value_->end()) Fail(key, "missing");
  return *it;
}

std::string JsonFields::String(const std::string& key) const {
  const Json& v = At(key);
  if (!v.is_string()) Fail(key, std::string("is ") + TypeName(v) + ", expected a string");
  return v.get<std::string>();
}

double JsonFields::Number(const std::string& key) const {
  const Json& v = At(key);
  if (!v.is_number()) Fail(key, std::string("is ") + TypeName(v) + ", expected a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) Fail(key, "is not a finite number");  // 1e999 reads as inf
  return x;
}

long long JsonFields::Integer(const std::string& key, long long lo, long long hi) const {
  const Json& v = At(key);
  if (!v.is_number_integer()) Fail(key, std::string("is ") + TypeName(v) + ", expected an integer");
  const std::string range = " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(LLONG_MAX))
    Fail(key, std::to_string(v.get<uint64_t>()) + range);
  const long long x = v.get<long long>();
  if (x < lo || x > hi) Fail(key, std::to_string(x) + range);
  return x;
}

uint64_t JsonFields::Unsigned(const std::string& key) const {
  const Json& v = At(key);
  if (!v.is_number_unsigned()) {
    const bool negative = v.is_number_integer();
    Fail(key, negative ? std::to_string(v.get<long long>()) + " is negative, expected an unsigned integer"
                       : std::string("is ") + TypeName(v) + ", expected an unsigned integer");
  }
  return v.get<uint64_t>();
}

bool JsonFields::Bool(const std::string& key) const {
  const Json& v = At(key);
  if (!v.is_boolean()) Fail(key, std::string("is ") + TypeName(v) + ", expected true or false");
  return v.get<bool>();
}

JsonFields JsonFields::Object(const std::string& key) const { return JsonFields(At(key), file_, Where(key)); }

std::vector<JsonFields> JsonFields::Objects(const std::string& key) const {
  const Json& v = At(key);
  if (!v.is_array()) Fail(key, std::string("is ") + TypeName(v) + ", expected an array of objects");
  std::vector<JsonFields> out;
  for (size_t i = 0; i < v.size(); ++i) out.emplace_back(v[i], file_, Where(key) + "[" + std::to_string(i) + "]");
  return out;
}

std::vector<std::string> JsonFields::Strings(const std::string& key) const {
  const Json& v = At(key);
  if (!v.is_array()) Fail(key, std::string("is ") + TypeName(v) + ", expected an array of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string())
      Fail(key + "[" + std::to_string(i) + "]", std::string("is ") + TypeName(v[i]) + ", expected a string");
    out.push_back(v[i].get<std::string>());
  }
  return out;
}

}  // namespace bacsim::core
