#include "bacsim/scenario/strict_yaml.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::scenario {

namespace {

int LineOf(const YAML::Node& n) { return n.Mark().line + 1; }  // YAML::Mark::line is 0-based

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string NearestKey(const std::string& key, const std::set<std::string>& candidates) {
  std::string best;
  size_t best_d = std::max<size_t>(2, key.size() / 3) + 1;
  for (const auto& c : candidates) {
    const size_t d = EditDistance(key, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

StrictMap::StrictMap(const YAML::Node& node, std::string file, std::string path)
    : node_(node), file_(std::move(file)), path_(std::move(path)) {
  if (!node_.IsMap()) {
    std::ostringstream os;
    os << file_ << ":" << LineOf(node_) << ": '" << (path_.empty() ? "(top level)" : path_)
       << "': expected a map of keys";
    throw std::invalid_argument(os.str());
  }
  std::set<std::string> seen;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) {
      std::ostringstream os;
      os << file_ << ":" << LineOf(kv.first) << ": '" << path_ << "': keys must be plain names";
      throw std::invalid_argument(os.str());
    }
    if (!seen.insert(kv.first.Scalar()).second) {
      std::ostringstream os;
      os << file_ << ":" << LineOf(kv.first) << ": duplicate key '" << Path(kv.first.Scalar()) << "'";
      throw std::invalid_argument(os.str());
    }
  }
}

std::string StrictMap::Path(const std::string& key) const {
  if (key.empty()) return path_;
  return path_.empty() ? key : path_ + "." + key;
}

int StrictMap::Line(const std::string& key) const {
  if (!key.empty())
    for (const auto& kv : node_)
      if (kv.first.Scalar() == key) return LineOf(kv.first);
  return LineOf(node_);
}

void StrictMap::Fail(const std::string& key, const std::string& message) const {
  std::ostringstream os;
  os << file_ << ":" << Line(key) << ": '" << (Path(key).empty() ? "(top level)" : Path(key)) << "': " << message;
  throw std::invalid_argument(os.str());
}

void StrictMap::Finish() const {
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (read_.count(key)) continue;
    std::ostringstream os;
    os << file_ << ":" << LineOf(kv.first) << ": unknown key '" << Path(key) << "'";
    const std::string near = NearestKey(key, known_);
    if (!near.empty()) os << "; did you mean '" << near << "'?";
    throw std::invalid_argument(os.str());
  }
}

// Lookups go through a const node: a non-const operator[] would insert the missing key.
bool StrictMap::Has(const std::string& key) {
  known_.insert(key);
  const YAML::Node& n = node_;
  return static_cast<bool>(n[key]);
}

YAML::Node StrictMap::Value(const std::string& key) {
  known_.insert(key);
  const YAML::Node& n = node_;
  const YAML::Node v = n[key];
  if (v) read_.insert(key);
  return v;
}

template <class T>
T StrictMap::Scalar(const std::string& key, const YAML::Node& v, const char* what) const {
  if (!v.IsScalar()) Fail(key, std::string("expected ") + what);
  try {
    return v.as<T>();
  } catch (const YAML::Exception&) {
    Fail(key, std::string("expected ") + what + ", got '" + v.Scalar() + "'");
  }
}

bool StrictMap::Read(const std::string& key, double* out) {
  const YAML::Node v = Value(key);
  if (!v) return false;
  const double x = Scalar<double>(key, v, "a number");
  if (!std::isfinite(x)) Fail(key, "must be finite");
  *out = x;
  return true;
}

bool StrictMap::Read(const std::string& key, int* out) {
  const YAML::Node v = Value(key);
  if (!v) return false;
  *out = Scalar<int>(key, v, "an integer");
  return true;
}

bool StrictMap::Read(const std::string& key, bool* out) {
  const YAML::Node v = Value(key);
  if (!v) return false;
  *out = Scalar<bool>(key, v, "true or false");
  return true;
}

bool StrictMap::Read(const std::string& key, std::string* out) {
  const YAML::Node v = Value(key);
  if (!v) return false;
  if (v.IsNull()) {
    *out = "";
    return true;
  }
  *out = Scalar<std::string>(key, v, "a string");
  return true;
}

bool StrictMap::Read(const std::string& key, std::uint64_t* out) {
  const YAML::Node v = Value(key);
  if (!v) return false;
  const std::string s = v.IsScalar() ? v.Scalar() : "";
  if (s.empty() || s[0] == '-') Fail(key, "expected a non-negative integer");
  *out = Scalar<std::uint64_t>(key, v, "a non-negative integer");
  return true;
}

bool StrictMap::Read(const std::string& key, Eigen::Vector3d* out) {
  const YAML::Node v = Value(key);
  if (!v) return false;
  const char* what = "a number or a list of 3 numbers [x, y, z]";
  Eigen::Vector3d r;
  if (v.IsScalar()) {
    r.setConstant(Scalar<double>(key, v, what));
  } else if (v.IsSequence() && v.size() == 3) {
    for (int a = 0; a < 3; ++a) r[a] = Scalar<double>(key, v[a], what);
  } else {
    Fail(key, std::string("expected ") + what);
  }
  if (!r.allFinite()) Fail(key, "must be finite");
  *out = r;
  return true;
}

bool StrictMap::Read(const std::string& key, Eigen::Matrix3d* out) {
  const YAML::Node v = Value(key);
  if (!v) return false;
  const char* what = "a 3x3 matrix as 3 rows [[a, b, c], [d, e, f], [g, h, i]]";
  if (!v.IsSequence() || v.size() != 3) Fail(key, std::string("expected ") + what);
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r) {
    if (!v[r].IsSequence() || v[r].size() != 3) Fail(key, std::string("expected ") + what);
    for (int c = 0; c < 3; ++c) M(r, c) = Scalar<double>(key, v[r][c], what);
  }
  if (!M.allFinite()) Fail(key, "must be finite");
  *out = M;
  return true;
}

bool StrictMap::ReadNonNegative(const std::string& key, double* out) {
  double x = 0.0;
  if (!Read(key, &x)) return false;
  if (x < 0.0) Fail(key, "must be >= 0, got " + std::to_string(x));
  *out = x;
  return true;
}

bool StrictMap::ReadNonNegative(const std::string& key, Eigen::Vector3d* out) {
  Eigen::Vector3d x;
  if (!Read(key, &x)) return false;
  for (int a = 0; a < 3; ++a)
    if (x[a] < 0.0) Fail(key, std::string("must be >= 0, axis ") + "xyz"[a] + " is " + std::to_string(x[a]));
  *out = x;
  return true;
}

bool StrictMap::ReadPositive(const std::string& key, double* out) {
  double x = 0.0;
  if (!Read(key, &x)) return false;
  if (!(x > 0.0)) Fail(key, "must be > 0, got " + std::to_string(x));
  *out = x;
  return true;
}

bool StrictMap::ReadPositive(const std::string& key, Eigen::Vector3d* out) {
  Eigen::Vector3d x;
  if (!Read(key, &x)) return false;
  for (int a = 0; a < 3; ++a)
    if (!(x[a] > 0.0)) Fail(key, std::string("must be > 0, axis ") + "xyz"[a] + " is " + std::to_string(x[a]));
  *out = x;
  return true;
}

bool StrictMap::ReadPositive(const std::string& key, int* out) {
  int x = 0;
  if (!Read(key, &x)) return false;
  if (x <= 0) Fail(key, "must be > 0, got " + std::to_string(x));
  *out = x;
  return true;
}

StrictMap StrictMap::Map(const std::string& key) {
  const YAML::Node v = Value(key);
  if (!v || !v.IsMap()) Fail(key, "expected a map of keys");
  return StrictMap(v, file_, Path(key));
}

std::vector<StrictMap> StrictMap::MapList(const std::string& key) {
  const YAML::Node v = Value(key);
  if (!v || !v.IsSequence()) Fail(key, "expected a list");
  std::vector<StrictMap> out;
  for (size_t i = 0; i < v.size(); ++i) {
    const std::string p = Path(key) + "[" + std::to_string(i) + "]";
    if (!v[i].IsMap()) {
      std::ostringstream os;
      os << file_ << ":" << LineOf(v[i]) << ": '" << p << "': expected a map of keys";
      throw std::invalid_argument(os.str());
    }
    out.emplace_back(v[i], file_, p);
  }
  return out;
}

YAML::Node StrictMap::Node(const std::string& key) { return Value(key); }

}  // namespace bacsim::scenario
