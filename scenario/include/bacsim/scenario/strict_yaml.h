// Strict reading of YAML maps: every key a parser asks for is registered, every key it reads is
// marked, and Finish() rejects the keys nobody read (typos) with the file, the 1-based line, the
// full key path and the nearest known key. Values of the wrong type are errors at their line.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace bacsim::scenario {

class StrictMap {
 public:
  // node must be a map (else an error at its line); path is the key path of node ("" at the top,
  // "imus[1]", "imus[1].bias_gm").
  StrictMap(const YAML::Node& node, std::string file, std::string path);

  // Each reader registers key as known; when present it parses the value into *out, marks the key
  // read and returns true; when absent it leaves *out untouched and returns false.
  bool Read(const std::string& key, double* out);
  bool Read(const std::string& key, int* out);
  bool Read(const std::string& key, bool* out);
  bool Read(const std::string& key, std::string* out);
  bool Read(const std::string& key, std::uint64_t* out);
  bool Read(const std::string& key, Eigen::Vector3d* out);  // a number (all axes) or [x, y, z]
  bool Read(const std::string& key, Eigen::Matrix3d* out);  // [[row 0], [row 1], [row 2]]

  // Readers with a range check at the value's line.
  bool ReadNonNegative(const std::string& key, double* out);
  bool ReadNonNegative(const std::string& key, Eigen::Vector3d* out);
  bool ReadPositive(const std::string& key, double* out);
  bool ReadPositive(const std::string& key, Eigen::Vector3d* out);
  bool ReadPositive(const std::string& key, int* out);

  // Registers key; true when present (does not mark it read).
  bool Has(const std::string& key);
  // The map under key (registered and marked read); an error when it is not a map.
  StrictMap Map(const std::string& key);
  // The maps of a sequence under key, with paths key[0], key[1], ...
  std::vector<StrictMap> MapList(const std::string& key);
  // The raw node under key, marked read.
  YAML::Node Node(const std::string& key);

  // 1-based line of key (of the map itself when key is absent or empty).
  int Line(const std::string& key = "") const;
  std::string Path(const std::string& key) const;  // "imus[1].tau_s"
  const std::string& File() const { return file_; }
  const YAML::Node& Yaml() const { return node_; }

  // "file:line: 'path.key': message" as std::invalid_argument.
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;
  // Throws for the first key (in file order) that was not read, suggesting the nearest known key.
  void Finish() const;

 private:
  YAML::Node Value(const std::string& key);  // registers, marks read; null node when absent
  template <class T>
  T Scalar(const std::string& key, const YAML::Node& v, const char* what) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> known_;
  std::set<std::string> read_;
};

// The nearest of `candidates` to `key` by edit distance, or "" when none is close.
std::string NearestKey(const std::string& key, const std::set<std::string>& candidates);

}  // namespace bacsim::scenario
