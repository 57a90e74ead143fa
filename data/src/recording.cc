#include "bacsim/data/recording.h"
#include "bacsim/fusion/number_text.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "bacsim/data/csv.h"
#include "bacsim/data/text_io.h"

namespace bacsim::data {

namespace fs = std::filesystem;

namespace {

constexpr double kRadPerDeg = M_PI / 180.0;
constexpr double kMaxPlausibleRate = 10.0;  // [rad/s] 95th percentile of |w| of hand/vehicle motion

std::string Num(double v) { return fusion::ReadableNumber(v, 6); }

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : line) {
    if (ch == ',') {
      out.push_back(Trim(cur));
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(Trim(cur));
  return out;
}

// A number, or NaN for "nan"/empty-free non-finite spellings; false when it is not a number.
bool ParseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

struct Table {
  std::string file;
  std::string header;                      // first line when it is not all numbers, else ""
  std::vector<int> line;                   // 1-based line numbers of the data rows
  std::vector<std::vector<std::string>> fields;
};

// Through the one CSV reader: a first line that is a comment or not all numbers is the header.
Table ReadTable(const std::string& path) {
  CsvOptions o;
  o.trim = true;
  const CsvFile csv = ReadCsv(path, o);
  Table t;
  t.file = path;
  t.header = Trim(csv.header);
  for (const CsvRow& r : csv.rows) {
    t.line.push_back(r.line);
    t.fields.push_back(r.cells);
  }
  return t;
}

[[noreturn]] void Fail(const std::string& file, int line, const std::string& what) {
  throw std::runtime_error(file + ":" + std::to_string(line) + ": " + what);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Stamps as read: integer ns (mav0 files) or seconds as doubles (free CSV logs).
struct Stamped {
  std::vector<int64_t> t_ns;    // when integer ns
  std::vector<double> t_s;      // absolute [s] otherwise
  std::vector<std::vector<double>> values;
  std::vector<int> line;
};

enum class TimeUnit { kNs, kSeconds, kDetect };

// Parses every row (columns must be one of `allowed` counts, first `used` values kept), applies
// the sample rule and the unit checks of the time column.
Stamped ParseRows(const Table& t, const std::vector<size_t>& allowed, TimeUnit unit, double max_rate_hz,
                  SampleCounts* counts) {
  SampleCounts c;
  c.rows = static_cast<int>(t.fields.size());
  std::string allowed_s;
  for (size_t k = 0; k < allowed.size(); ++k) allowed_s += (k ? " or " : "") + std::to_string(allowed[k]);
  if (unit == TimeUnit::kDetect) {
    const std::string h0 = t.header.empty() ? "" : SplitFields(t.header)[0];
    if (h0.find("[ns]") != std::string::npos || h0.find("_ns") != std::string::npos) unit = TimeUnit::kNs;
    else if (h0.find("[s]") != std::string::npos) unit = TimeUnit::kSeconds;
  }
  // Raw parse.
  std::vector<long double> raw_t;
  std::vector<std::vector<double>> vals;
  std::vector<int> lines;
  bool all_integer = true;
  for (size_t r = 0; r < t.fields.size(); ++r) {
    const auto& f = t.fields[r];
    if (r > 0 && f.size() != t.fields[0].size())
      Fail(t.file, t.line[r], "expected " + std::to_string(t.fields[0].size()) + " columns (as the first row), got " +
                                  std::to_string(f.size()));
    if (std::find(allowed.begin(), allowed.end(), f.size()) == allowed.end())
      Fail(t.file, t.line[r], "expected " + allowed_s + " columns, got " + std::to_string(f.size()));
    const std::string& ts = f[0];
    char* end = nullptr;
    const long double tv = std::strtold(ts.c_str(), &end);
    if (ts.empty() || end != ts.c_str() + ts.size()) Fail(t.file, t.line[r], "timestamp '" + ts + "' is not a number");
    if (ts.find_first_of(".eE") != std::string::npos) all_integer = false;
    std::vector<double> v(f.size() - 1);
    for (size_t k = 1; k < f.size(); ++k)
      if (!ParseDouble(f[k], &v[k - 1])) Fail(t.file, t.line[r], "column " + std::to_string(k + 1) + " '" + f[k] + "' is not a number");
    raw_t.push_back(tv);
    vals.push_back(std::move(v));
    lines.push_back(t.line[r]);
  }
  if (raw_t.size() < 2) throw std::runtime_error(t.file + ": fewer than 2 data rows");
  std::vector<double> d;
  for (size_t r = 0; r + 1 < raw_t.size(); ++r)
    if (raw_t[r + 1] > raw_t[r]) d.push_back(static_cast<double>(raw_t[r + 1] - raw_t[r]));
  const double med = Median(d);
  if (unit == TimeUnit::kDetect) {
    if (med > 0.0 && med < 1.0) unit = TimeUnit::kSeconds;
    else if (med >= 1e5 && all_integer) unit = TimeUnit::kNs;
    else
      throw std::runtime_error(t.file + ": cannot tell the time unit: median stamp spacing " + Num(med) +
                               " is neither seconds (< 1) nor integer ns (>= 1e5; microseconds?); put [s] or "
                               "[ns] in the header's first field");
  }
  if (unit == TimeUnit::kNs) {
    if (!all_integer) throw std::runtime_error(t.file + ": timestamps must be integer nanoseconds");
    const double rate = med > 0.0 ? 1e9 / med : 0.0;
    if (rate > max_rate_hz) {
      throw std::runtime_error(t.file + ": median stamp spacing " + Num(med) + " ns is a rate of " + Num(rate) +
                               " Hz: the timestamps look like microseconds (or seconds), not ns (x1000 would give " +
                               Num(rate / 1000.0) + " Hz)");
    }
  }
  Stamped out;
  bool have_last = false;
  long double last = 0.0L;
  for (size_t r = 0; r < raw_t.size(); ++r) {
    bool finite = true;
    for (double v : vals[r]) finite = finite && std::isfinite(v);
    const bool drop = !finite || (have_last && raw_t[r] <= last);
    if (drop && c.first_dropped_line == 0) c.first_dropped_line = lines[r];
    if (!finite) {
      ++c.nan_rows;
      continue;
    }
    if (have_last && raw_t[r] == last) {
      ++c.duplicates;
      continue;
    }
    if (have_last && raw_t[r] < last) {
      ++c.non_monotonic;
      continue;
    }
    have_last = true;
    last = raw_t[r];
    if (unit == TimeUnit::kNs) out.t_ns.push_back(static_cast<int64_t>(raw_t[r]));
    else out.t_s.push_back(static_cast<double>(raw_t[r]));
    out.values.push_back(vals[r]);
    out.line.push_back(lines[r]);
  }
  c.kept = static_cast<int>(out.values.size());
  if (c.kept < 2) throw std::runtime_error(t.file + ": fewer than 2 usable rows (" + Describe(c) + ")");
  const double unit_s = unit == TimeUnit::kNs ? 1e-9 : 1.0;
  for (size_t r = 0; r + 1 < out.values.size(); ++r) {
    const double dt = unit == TimeUnit::kNs ? (out.t_ns[r + 1] - out.t_ns[r]) * unit_s : out.t_s[r + 1] - out.t_s[r];
    if (dt > 2.5 * med * unit_s) ++c.gaps;
    c.max_gap_s = std::max(c.max_gap_s, dt);
  }
  if (counts) *counts = c;
  return out;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

Eigen::Matrix3d QuaternionRow(const std::vector<double>& v, size_t at, const std::string& file, int line) {
  const Eigen::Quaterniond q(v[at], v[at + 1], v[at + 2], v[at + 3]);
  const double n = q.norm();
  if (std::abs(n - 1.0) > 1e-2) {
    Fail(file, line, "quaternion norm " + Num(n) + " is not 1: the columns are not a unit quaternion q_w, q_x, q_y, "
                     "q_z (Euler angles? positions?)");
  }
  return q.normalized().toRotationMatrix();
}

double YamlNumber(const YAML::Node& n, const std::string& key, const std::string& file) {
  try {
    return n[key].as<double>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error(file + ": key " + key + ": not a number");
  }
}

YAML::Node LoadYaml(const std::string& path) {
  std::string text = ReadTextFile(path);
  if (text.rfind("%YAML:", 0) == 0) text = text.substr(text.find('\n') == std::string::npos ? text.size() : text.find('\n'));
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

void ReadImuYaml(const std::string& path, RecordedImu* imu) {
  const YAML::Node y = LoadYaml(path);
  imu->has_sensor_yaml = true;
  if (y["T_BS"]) {
    const YAML::Node T = y["T_BS"];
    const YAML::Node data = T.IsMap() ? T["data"] : T;
    if (!data || !data.IsSequence() || data.size() != 16)
      throw std::runtime_error(path + ": key T_BS: needs data: [16 numbers, row-major 4x4]");
    Eigen::Matrix4d M;
    for (int k = 0; k < 16; ++k) {
      try {
        M(k / 4, k % 4) = data[k].as<double>();
      } catch (const YAML::Exception&) {
        throw std::runtime_error(path + ": key T_BS: element " + std::to_string(k) + " is not a number");
      }
    }
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
    if (orth > 1e-5 || R.determinant() < 0.0 || (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
      throw std::runtime_error(path + ": key T_BS: not a rigid transform (|R^T R - I| = " + Num(orth) + ", det R = " +
                               Num(R.determinant()) + ", last row must be 0 0 0 1)");
    }
    imu->T_BS = M;
  }
  if (y["rate_hz"]) imu->rate_hz = YamlNumber(y, "rate_hz", path);
  if (y["gyroscope_noise_density"]) imu->gyroscope_noise_density = YamlNumber(y, "gyroscope_noise_density", path);
  if (y["gyroscope_random_walk"]) imu->gyroscope_random_walk = YamlNumber(y, "gyroscope_random_walk", path);
  if (y["accelerometer_noise_density"])
    imu->accelerometer_noise_density = YamlNumber(y, "accelerometer_noise_density", path);
  if (y["accelerometer_random_walk"]) imu->accelerometer_random_walk = YamlNumber(y, "accelerometer_random_walk", path);
  for (const char* key : {"gyroscope_noise_density", "gyroscope_random_walk", "rate_hz"})
    if (y[key] && !(YamlNumber(y, key, path) >= 0.0)) throw std::runtime_error(path + ": key " + key + ": negative");
}

// Orientation rows: quaternion at column `q_at` (0-based among the values after the stamp).
RecordedAttitude AttitudeFromRows(const Stamped& rows, const std::string& file, const std::string& source,
                                  size_t q_at, bool cov, int64_t epoch_ns) {
  RecordedAttitude a;
  a.source = source;
  a.file = file;
  a.t_ns = rows.t_ns;
  a.line = rows.line;
  for (size_t r = 0; r < rows.values.size(); ++r) {
    a.t_s.push_back(rows.t_ns.empty() ? rows.t_s[r] : static_cast<double>(rows.t_ns[r] - epoch_ns) * 1e-9);
    a.R_w_m.push_back(QuaternionRow(rows.values[r], q_at, file, rows.line[r]));
    if (q_at >= 3) a.p_w_m.emplace_back(rows.values[r][0], rows.values[r][1], rows.values[r][2]);
    if (cov && rows.values[r].size() >= q_at + 10) {
      const auto& v = rows.values[r];
      Eigen::Matrix3d P;
      P << v[q_at + 4], v[q_at + 5], v[q_at + 6], v[q_at + 5], v[q_at + 7], v[q_at + 8], v[q_at + 6], v[q_at + 8],
          v[q_at + 9];
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(P);
      if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all())
        Fail(file, rows.line[r], "covariance is not positive definite");
      a.cov.push_back(P);
    }
  }
  if (!a.cov.empty() && a.cov.size() != a.t_s.size()) a.cov.clear();
  return a;
}

}  // namespace

std::string Describe(const SampleCounts& c) {
  std::ostringstream os;
  os << c.rows << " rows";
  if (c.nan_rows) os << ", " << c.nan_rows << " non-finite dropped";
  if (c.duplicates) os << ", " << c.duplicates << " duplicate stamps dropped";
  if (c.non_monotonic) os << ", " << c.non_monotonic << " non-monotonic stamps dropped";
  if (c.gaps) os << ", " << c.gaps << " gaps (longest " << Num(c.max_gap_s) << " s)";
  return os.str();
}

void CheckRateUnits(const RateLog& log, const std::string& file) {
  std::vector<double> speed;
  for (const auto& w : log.w) speed.push_back(w.norm());
  const double p95 = Percentile(speed, 0.95);
  if (p95 > kMaxPlausibleRate) {
    const double scaled = p95 * kRadPerDeg;
    if (scaled <= kMaxPlausibleRate && scaled > 0.01) {
      throw std::runtime_error(file + ": the rates look like deg/s, not rad/s: 95th percentile of |w| is " + Num(p95) +
                               " (" + Num(scaled) + " rad/s if deg/s, a plausible motion); convert to rad/s");
    }
    throw std::runtime_error(file + ": implausible rates: 95th percentile of |w| is " + Num(p95) +
                             " rad/s (hand-held or vehicle motion stays below " + Num(kMaxPlausibleRate) + ")");
  }
}

RateLog ReadGyroCsv(const std::string& path, SampleCounts* counts) {
  const Table t = ReadTable(path);
  std::vector<size_t> allowed;
  for (size_t k = 4; k <= 16; ++k) allowed.push_back(k);
  const Stamped rows = ParseRows(t, allowed, TimeUnit::kDetect, 2e4, counts);
  RateLog log;
  for (size_t r = 0; r < rows.values.size(); ++r) {
    log.t_s.push_back(rows.t_ns.empty() ? rows.t_s[r]
                                        : static_cast<double>(rows.t_ns[r] / 1000000000) +
                                              static_cast<double>(rows.t_ns[r] % 1000000000) * 1e-9);
    log.w.emplace_back(rows.values[r][0], rows.values[r][1], rows.values[r][2]);
  }
  CheckRateUnits(log, path);
  return log;
}

RecordedAttitude ReadAttitudeCsv(const std::string& path) {
  const Table t = ReadTable(path);
  SampleCounts c;
  const Stamped rows = ParseRows(t, {5, 11}, TimeUnit::kDetect, 2e3, &c);
  RecordedAttitude a = AttitudeFromRows(rows, path, "attitude", 0, true, 0);
  if (!rows.t_ns.empty())
    for (size_t r = 0; r < a.t_s.size(); ++r)
      a.t_s[r] = static_cast<double>(rows.t_ns[r] / 1000000000) + static_cast<double>(rows.t_ns[r] % 1000000000) * 1e-9;
  a.counts = c;
  return a;
}

Recording ReadRecording(const std::string& dir) {
  Recording rec;
  rec.dir = dir;
  const fs::path mav0 = fs::path(dir) / "mav0";
  if (!fs::is_directory(mav0)) throw std::runtime_error(dir + ": no mav0/ folder (EuRoC/ASL layout expected)");
  // IMUs: imu0, imu1, ... until the first missing one.
  std::vector<Stamped> imu_rows;
  for (int k = 0;; ++k) {
    const fs::path folder = mav0 / ("imu" + std::to_string(k));
    if (!fs::is_directory(folder)) break;
    RecordedImu imu;
    imu.name = "imu" + std::to_string(k);
    imu.file = (folder / "data.csv").string();
    if (!fs::exists(imu.file)) throw std::runtime_error(imu.file + ": missing");
    imu_rows.push_back(ParseRows(ReadTable(imu.file), {4, 7}, TimeUnit::kNs, 2e4, &imu.counts));
    if (fs::exists(folder / "sensor.yaml")) ReadImuYaml((folder / "sensor.yaml").string(), &imu);
    rec.imus.push_back(std::move(imu));
  }
  if (rec.imus.empty()) throw std::runtime_error((mav0 / "imu0").string() + ": missing (no IMU in the recording)");
  rec.epoch_ns = imu_rows[0].t_ns.front();
  for (size_t i = 0; i < rec.imus.size(); ++i) {
    RecordedImu& imu = rec.imus[i];
    const Stamped& rows = imu_rows[i];
    imu.t_ns = rows.t_ns;
    imu.line = rows.line;
    for (size_t r = 0; r < rows.values.size(); ++r) {
      imu.gyro.t_s.push_back(static_cast<double>(rows.t_ns[r] - rec.epoch_ns) * 1e-9);
      imu.gyro.w.emplace_back(rows.values[r][0], rows.values[r][1], rows.values[r][2]);
      if (rows.values[r].size() == 6) imu.accel.emplace_back(rows.values[r][3], rows.values[r][4], rows.values[r][5]);
    }
    if (!imu.accel.empty() && imu.accel.size() != imu.gyro.t_s.size()) imu.accel.clear();
    CheckRateUnits(imu.gyro, imu.file);
    if (!(imu.rate_hz > 0.0)) {
      std::vector<double> dt;
      for (size_t r = 0; r + 1 < imu.gyro.t_s.size(); ++r) dt.push_back(imu.gyro.t_s[r + 1] - imu.gyro.t_s[r]);
      imu.rate_hz = 1.0 / Median(dt);
    }
  }
  // Reference: the first source present.
  struct Source {
    const char* name;
    std::vector<size_t> columns;
    size_t q_at;
    bool cov;
  };
  const std::vector<Source> sources = {{"attitude0", {5, 11}, 0, true},
                                       {"vicon0", {8}, 3, false},
                                       {"state_groundtruth_estimate0", {8, 17}, 3, false}};
  for (const Source& s : sources) {
    const fs::path f = mav0 / s.name / "data.csv";
    if (!fs::exists(f)) continue;
    SampleCounts c;
    const Stamped rows = ParseRows(ReadTable(f.string()), s.columns, TimeUnit::kNs, 2e3, &c);
    RecordedAttitude a = AttitudeFromRows(rows, f.string(), s.name, s.q_at, s.cov, rec.epoch_ns);
    a.counts = c;
    if (std::string(s.name) == "state_groundtruth_estimate0") rec.ground_truth = a;
    if (rec.reference.empty()) {
      const fs::path y = mav0 / s.name / "sensor.yaml";
      if (fs::exists(y)) {
        const YAML::Node n = LoadYaml(y.string());
        if (n["sigma_rad"]) a.sigma_rad = YamlNumber(n, "sigma_rad", y.string());
        if (n["sigma_rad"] && !(a.sigma_rad > 0.0)) throw std::runtime_error(y.string() + ": key sigma_rad: must be > 0");
      }
      rec.reference = a;
    }
  }
  return rec;
}

}  // namespace bacsim::data
