#include "bacsim/data/recording.h"
#include "bacsim/core/quantile.h"
#include "bacsim/core/number_text.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "bacsim/core/csv.h"
#include "bacsim/core/text_io.h"

namespace bacsim::data {
using core::CsvFile;
using core::CsvOptions;
using core::CsvRow;
using core::ParseCsv;
using core::ReadCsv;
using core::ReadTextFile;

namespace fs = std::filesystem;

namespace {

constexpr double kRadPerDeg = M_PI / 180.0;
constexpr double kMaxPlausibleRate = 10.0;  // [rad/s] 95th percentile of |w| of hand/vehicle motion

std::string Num(double v) { return core::ReadableNumber(v, 6); }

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
  std::string header;     // first line when it is not all numbers, else ""
  int header_line = 0;    // its 1-based line, 0 = none
  std::vector<int> line;  // 1-based line numbers of the data rows
  std::vector<std::vector<std::string>> fields;
};

Table TableOf(const CsvFile& csv) {
  Table t;
  t.file = csv.path;
  t.header = Trim(csv.header);
  t.header_line = csv.header_line;
  for (const CsvRow& r : csv.rows) {
    t.line.push_back(r.line);
    t.fields.push_back(r.cells);
  }
  return t;
}

CsvOptions TableCsvOptions() {
  CsvOptions o;
  o.trim = true;
  return o;
}

// Through the one CSV reader: a first line that is a comment or not all numbers is the header.
Table ReadTable(const std::string& path) { return TableOf(ReadCsv(path, TableCsvOptions())); }

bool AllNumbers(const std::vector<std::string>& f) {
  double v = 0.0;
  for (const std::string& x : f)
    if (!ParseDouble(x, &v)) return false;
  return true;
}

// Whitespace-separated text (TUM): the first line that is neither blank nor a '#' comment has no
// comma and more than one field.
bool IsWhitespaceSeparated(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::string s = Trim(line);
    if (s.empty() || s[0] == '#') continue;
    return s.find(',') == std::string::npos && s.find_first_of(" \t") != std::string::npos;
  }
  return false;
}

// Whitespace-separated rows: blank and '#' lines skipped; a first line that is not all numbers is
// the header.
Table SplitWhitespace(const std::string& text, const std::string& path) {
  Table t;
  t.file = path;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string s = Trim(line);
    if (s.empty() || s[0] == '#') continue;
    std::vector<std::string> f;
    std::istringstream ls(s);
    for (std::string w; ls >> w;) f.push_back(w);
    if (t.fields.empty() && t.header.empty() && !AllNumbers(f)) {
      t.header = s;
      t.header_line = n;
      continue;
    }
    t.line.push_back(n);
    t.fields.push_back(std::move(f));
  }
  return t;
}

[[noreturn]] void Fail(const std::string& file, int line, const std::string& what) {
  throw std::runtime_error(file + ":" + std::to_string(line) + ": " + what);
}

enum class TimeUnit { kNs, kSeconds, kDetect };

// Stamps as read: integer ns (mav0 files) or seconds as doubles (free CSV logs); unwrapped.
struct Stamped {
  std::vector<int64_t> t_ns;  // when integer ns
  std::vector<double> t_s;    // absolute [s] otherwise
  std::vector<std::vector<double>> values;
  std::vector<int> line;
};

// What ParseRows checks a file against.
struct RowRule {
  std::vector<size_t> columns;  // allowed column counts (the stamp included)
  TimeUnit unit = TimeUnit::kDetect;
  double max_rate_hz = 2e4;  // [Hz] a median rate above it: the stamps look like microseconds
  double rate_hz = 0.0;      // [Hz] the nominal rate (sensor.yaml), 0 = the median spacing
  std::string rate_from;     // the file rate_hz was read from, for messages
};

// The time unit the header's first field names ([ns] or _ns, [s]); unit when it is not kDetect or
// the header names none.
TimeUnit HeaderTimeUnit(const Table& t, TimeUnit unit) {
  if (unit != TimeUnit::kDetect) return unit;
  const std::string h0 = t.header.empty() ? "" : SplitFields(t.header)[0];
  if (h0.find("[ns]") != std::string::npos || h0.find("_ns") != std::string::npos) return TimeUnit::kNs;
  if (h0.find("[s]") != std::string::npos) return TimeUnit::kSeconds;
  return unit;
}

// Every row as parsed, before the sample rule.
struct RawRows {
  std::vector<long double> t;  // the stamps in the file's unit
  std::vector<std::vector<double>> values;
  std::vector<int> line;
  bool all_integer = true;  // no stamp has a '.', 'e' or 'E'
};

// Parses every row of t: as many columns as the first row, one of allowed, numbers throughout.
RawRows ParseRawRows(const Table& t, const std::vector<size_t>& allowed) {
  std::string allowed_s;
  for (size_t k = 0; k < allowed.size(); ++k) allowed_s += (k ? " or " : "") + std::to_string(allowed[k]);
  RawRows raw;
  for (size_t r = 0; r < t.fields.size(); ++r) {
    const auto& f = t.fields[r];
    if (r > 0 && f.size() != t.fields[0].size())
      Fail(t.file, t.line[r],
           "expected " + std::to_string(t.fields[0].size()) + " columns (as the first row), got " +
               std::to_string(f.size()));
    if (std::find(allowed.begin(), allowed.end(), f.size()) == allowed.end())
      Fail(t.file, t.line[r], "expected " + allowed_s + " columns, got " + std::to_string(f.size()));
    const std::string& ts = f[0];
    char* end = nullptr;
    const long double tv = std::strtold(ts.c_str(), &end);
    if (ts.empty() || end != ts.c_str() + ts.size()) Fail(t.file, t.line[r], "timestamp '" + ts + "' is not a number");
    if (!std::isfinite(tv)) Fail(t.file, t.line[r], "timestamp '" + ts + "' is not a finite number");
    if (ts.find_first_of(".eE") != std::string::npos) raw.all_integer = false;
    std::vector<double> v(f.size() - 1);
    for (size_t k = 1; k < f.size(); ++k)
      if (!ParseDouble(f[k], &v[k - 1]))
        Fail(t.file, t.line[r], "column " + std::to_string(k + 1) + " '" + f[k] + "' is not a number");
    raw.t.push_back(tv);
    raw.values.push_back(std::move(v));
    raw.line.push_back(t.line[r]);
  }
  return raw;
}

// The median of the increasing spacings of raw_t (in its unit), 0 when none increases.
double MedianSpacing(const std::vector<long double>& raw_t) {
  std::vector<double> d;
  for (size_t r = 0; r + 1 < raw_t.size(); ++r)
    if (raw_t[r + 1] > raw_t[r]) d.push_back(static_cast<double>(raw_t[r + 1] - raw_t[r]));
  return d.empty() ? 0.0 : core::UpperMedian(d);
}

// The time unit of file's stamps: unit, or when kDetect the one the median spacing med tells;
// integer ns must be integers at a rate at most max_rate_hz.
TimeUnit StampUnit(const std::string& file, TimeUnit unit, double med, bool all_integer, double max_rate_hz) {
  if (unit == TimeUnit::kDetect) {
    if (med > 0.0 && med < 1.0)
      unit = TimeUnit::kSeconds;
    else if (med >= 1e5 && all_integer)
      unit = TimeUnit::kNs;
    else
      throw std::runtime_error(file + ": cannot tell the time unit: median stamp spacing " + Num(med) +
                               " is neither seconds (< 1) nor integer ns (>= 1e5; microseconds?); put [s] or "
                               "[ns] in the header's first field");
  }
  if (unit == TimeUnit::kNs) {
    if (!all_integer) throw std::runtime_error(file + ": timestamps must be integer nanoseconds");
    const double rate = med > 0.0 ? 1e9 / med : 0.0;
    if (rate > max_rate_hz) {
      throw std::runtime_error(file + ": median stamp spacing " + Num(med) + " ns is a rate of " + Num(rate) +
                               " Hz: the timestamps look like microseconds (or seconds), not ns (x1000 would give " +
                               Num(rate / 1000.0) + " Hz)");
    }
  }
  return unit;
}

// The nominal period into c: sensor.yaml's rate_hz when given, else the median spacing
// median_s [s]; a warning when they disagree by more than a quarter.
void SetNominalPeriod(const std::string& file, const RowRule& rule, double median_s, SampleCounts* c) {
  const bool from_rate = rule.rate_hz > 0.0 && std::isfinite(rule.rate_hz);
  c->period_s = from_rate ? 1.0 / rule.rate_hz : median_s;
  c->period_from_rate_hz = from_rate;
  c->median_interval_s = median_s;
  if (from_rate && std::abs(median_s - c->period_s) > 0.25 * c->period_s) {
    c->warnings.push_back(file + ": median stamp spacing " + Num(median_s) + " s is not the nominal period " +
                          Num(c->period_s) + " s (rate_hz " + Num(rule.rate_hz) + " of " + rule.rate_from +
                          "); gaps are counted in the nominal period");
  }
}

// The sample rule and the wrap rule: the rows kept (stamps unwrapped), the dropped and wrapped
// ones counted in c (its period_s set), a warning naming file when the clock wrapped.
Stamped KeepSamples(const std::string& file, const RawRows& raw, TimeUnit unit, SampleCounts* c) {
  const double unit_s = unit == TimeUnit::kNs ? 1e-9 : 1.0;
  // A 32-bit microsecond clock's wrap in the file's unit, and how far from it a jump back may be.
  const long double wrap = unit == TimeUnit::kNs ? static_cast<long double>(kClockWrapNs) : 4294.967296L;
  const long double wrap_tolerance = 4.0L * static_cast<long double>(c->period_s / unit_s) + 0.01L * wrap;
  Stamped out;
  bool have_last = false;
  long double last = 0.0L;
  long double unwrap = 0.0L;  // added to every raw stamp: the wraps so far
  for (size_t r = 0; r < raw.t.size(); ++r) {
    long double tr = raw.t[r] + unwrap;
    if (have_last && tr < last && std::abs((last - tr) - wrap) <= wrap_tolerance) {
      unwrap += wrap;
      tr += wrap;
      ++c->wraps;
      if (c->first_wrap_line == 0) c->first_wrap_line = raw.line[r];
    }
    bool finite = true;
    for (double v : raw.values[r]) finite = finite && std::isfinite(v);
    const bool drop = !finite || (have_last && tr <= last);
    if (drop && c->first_dropped_line == 0) c->first_dropped_line = raw.line[r];
    if (!finite) {
      ++c->nan_rows;
      continue;
    }
    if (have_last && tr == last) {
      ++c->duplicates;
      continue;
    }
    if (have_last && tr < last) {
      ++c->non_monotonic;
      continue;
    }
    have_last = true;
    last = tr;
    if (unit == TimeUnit::kNs)
      out.t_ns.push_back(static_cast<int64_t>(tr));
    else
      out.t_s.push_back(static_cast<double>(tr));
    out.values.push_back(raw.values[r]);
    out.line.push_back(raw.line[r]);
  }
  if (c->wraps > 0) {
    c->warnings.push_back(file + ":" + std::to_string(c->first_wrap_line) +
                          ": the clock wrapped (a 32-bit microsecond counter, 4294.967296 s)" +
                          (c->wraps > 1 ? ", " + std::to_string(c->wraps) + " times from here" : std::string()) +
                          "; unwrapped");
  }
  return out;
}

// The gaps (intervals over 1.5 nominal periods), the samples missing in them and the longest
// interval of the kept rows out, into c.
void CountGaps(const Stamped& out, TimeUnit unit, SampleCounts* c) {
  const double unit_s = unit == TimeUnit::kNs ? 1e-9 : 1.0;
  for (size_t r = 0; r + 1 < out.values.size(); ++r) {
    const double dt = unit == TimeUnit::kNs ? (out.t_ns[r + 1] - out.t_ns[r]) * unit_s : out.t_s[r + 1] - out.t_s[r];
    if (c->period_s > 0.0 && dt > 1.5 * c->period_s) {
      ++c->gaps;
      c->missing += std::llround(dt / c->period_s) - 1;
    }
    c->max_interval_s = std::max(c->max_interval_s, dt);
  }
}

// Parses every row (columns must be one of rule.columns), applies the sample rule, the wrap rule
// and the unit checks of the time column.
Stamped ParseRows(const Table& t, const RowRule& rule, SampleCounts* counts) {
  SampleCounts c;
  c.rows = static_cast<int>(t.fields.size());
  TimeUnit unit = HeaderTimeUnit(t, rule.unit);
  const RawRows raw = ParseRawRows(t, rule.columns);
  if (raw.t.size() < 2) throw std::runtime_error(t.file + ": fewer than 2 data rows");
  const double med = MedianSpacing(raw.t);
  unit = StampUnit(t.file, unit, med, raw.all_integer, rule.max_rate_hz);
  const double unit_s = unit == TimeUnit::kNs ? 1e-9 : 1.0;
  SetNominalPeriod(t.file, rule, med * unit_s, &c);
  Stamped out = KeepSamples(t.file, raw, unit, &c);
  c.kept = static_cast<int>(out.values.size());
  if (c.kept < 2) throw std::runtime_error(t.file + ": fewer than 2 usable rows (" + Describe(c) + ")");
  CountGaps(out, unit, &c);
  if (counts) *counts = c;
  return out;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// The quaternion at value `at` (0-based among the values after the stamp): q_w, q_x, q_y, q_z, or
// with w_last q_x, q_y, q_z, q_w.
Eigen::Matrix3d QuaternionRow(const std::vector<double>& v, size_t at, bool w_last, const std::string& file, int line) {
  const Eigen::Quaterniond q = w_last ? Eigen::Quaterniond(v[at + 3], v[at], v[at + 1], v[at + 2])
                                      : Eigen::Quaterniond(v[at], v[at + 1], v[at + 2], v[at + 3]);
  const double n = q.norm();
  if (std::abs(n - 1.0) > 1e-2) {
    Fail(file, line,
         "quaternion norm " + Num(n) + " is not 1: the columns are not a unit quaternion " +
             (w_last ? "q_x, q_y, q_z, q_w" : "q_w, q_x, q_y, q_z") + " (Euler angles? positions?)");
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
  if (text.rfind("%YAML:", 0) == 0)
    text = text.substr(text.find('\n') == std::string::npos ? text.size() : text.find('\n'));
  YAML::Node n;
  try {
    n = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  // A sensor.yaml is a map of keys (or empty); indexing a scalar or a list would throw yaml-cpp's
  // message without the file's name.
  if (!n.IsMap() && !n.IsNull())
    throw std::runtime_error(path + ":" + std::to_string(n.Mark().line + 1) + ": not a map of keys (" +
                             (n.IsSequence() ? "a list" : "a bare value") + " at the top level)");
  return n;
}

constexpr double kMaxTimeOffsetS = 1e6;  // [s] a declared clock offset beyond it is not one

// A stream's declared clock offset to imu0 (key time_offset_s), checked.
double YamlTimeOffset(const YAML::Node& y, const std::string& path) {
  const double v = YamlNumber(y, "time_offset_s", path);
  if (!std::isfinite(v) || std::abs(v) > kMaxTimeOffsetS) {
    throw std::runtime_error(path + ": key time_offset_s: " + Num(v) +
                             " is not a clock offset (a finite number of "
                             "seconds within +-" +
                             Num(kMaxTimeOffsetS) + ")");
  }
  return v;
}

// rate_hz: a finite number >= 0 (0 = not given).
double YamlRate(const YAML::Node& y, const std::string& path) {
  const double v = YamlNumber(y, "rate_hz", path);
  if (!(v >= 0.0)) throw std::runtime_error(path + ": key rate_hz: negative");
  if (!std::isfinite(v)) throw std::runtime_error(path + ": key rate_hz: not finite");
  return v;
}

// `time_base`: this is imu0's sensor.yaml, whose time_offset_s must be 0 or absent.
void ReadImuYaml(const std::string& path, bool time_base, RecordedImu* imu) {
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
      throw std::runtime_error(path + ": key T_BS: not a rigid transform (|R^T R - I| = " + Num(orth) +
                               ", det R = " + Num(R.determinant()) + ", last row must be 0 0 0 1)");
    }
    imu->T_BS = M;
  }
  if (y["rate_hz"]) imu->rate_hz = YamlRate(y, path);
  if (y["gyroscope_noise_density"]) imu->gyroscope_noise_density = YamlNumber(y, "gyroscope_noise_density", path);
  if (y["gyroscope_random_walk"]) imu->gyroscope_random_walk = YamlNumber(y, "gyroscope_random_walk", path);
  if (y["accelerometer_noise_density"])
    imu->accelerometer_noise_density = YamlNumber(y, "accelerometer_noise_density", path);
  if (y["accelerometer_random_walk"]) imu->accelerometer_random_walk = YamlNumber(y, "accelerometer_random_walk", path);
  for (const char* key : {"gyroscope_noise_density", "gyroscope_random_walk"})
    if (y[key] && !(YamlNumber(y, key, path) >= 0.0)) throw std::runtime_error(path + ": key " + key + ": negative");
  if (y["time_offset_s"]) {
    imu->time_offset_s = YamlTimeOffset(y, path);
    if (time_base && imu->time_offset_s != 0.0) {
      throw std::runtime_error(path + ": key time_offset_s: " + Num(imu->time_offset_s) + " s, but " + imu->name +
                               " is the recording's time base (t_stream = t_imu0 + time_offset_s): its offset must "
                               "be 0 or absent");
    }
  }
}

// An orientation source's sensor.yaml: rate_hz, sigma_rad, time_offset_s.
void ReadSourceYaml(const std::string& path, RecordedAttitude* a) {
  const YAML::Node n = LoadYaml(path);
  a->has_sensor_yaml = true;
  if (n["rate_hz"]) a->rate_hz = YamlRate(n, path);
  if (n["sigma_rad"]) a->sigma_rad = YamlNumber(n, "sigma_rad", path);
  if (n["sigma_rad"] && !(a->sigma_rad > 0.0)) throw std::runtime_error(path + ": key sigma_rad: must be > 0");
  if (n["time_offset_s"]) a->time_offset_s = YamlTimeOffset(n, path);
}

// Where an orientation log holds what (ReadAttitudeCsv's layouts, see recording.h).
struct Layout {
  const char* name = "";
  size_t q_at = 0;        // first quaternion value, 0-based among the values after the stamp
  bool w_last = false;    // q_x, q_y, q_z, q_w instead of q_w, q_x, q_y, q_z
  bool position = false;  // values 0..2 are p_x, p_y, p_z [m]
  bool cov = false;       // values q_at + 4 .. q_at + 9 are the covariance
};

// The quaternion component a header field names, 'w', 'x', 'y' or 'z', else 0: q_w, q_RS_w, qw
// (case ignored; a leading '#' and a trailing unit in [...] dropped).
char QuaternionComponent(std::string f) {
  if (!f.empty() && f[0] == '#') f = f.substr(1);
  if (f.find('[') != std::string::npos) f = f.substr(0, f.find('['));
  f = Trim(f);
  for (char& ch : f) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (f.size() < 2 || f[0] != 'q' || std::string("wxyz").find(f.back()) == std::string::npos) return 0;
  const std::string mid = f.substr(1, f.size() - 2);
  return mid.empty() || (mid.front() == '_' && mid.back() == '_') ? f.back() : 0;
}

// The layout of a table of `columns` columns (the stamp included), checked against its header.
Layout LayoutOf(const Table& t, size_t columns, bool tum) {
  Layout l;
  if (tum)
    l = {"tum", 3, true, true, false};
  else if (columns == 5)
    l = {"attitude", 0, false, false, false};
  else if (columns == 11)
    l = {"attitude_cov", 0, false, false, true};
  else if (columns == 8)
    l = {"pose", 3, false, true, false};
  else if (columns == 17)
    l = {"euroc_groundtruth", 3, false, true, false};
  else
    throw std::runtime_error(t.file + ": " + std::to_string(columns) + " columns: no orientation layout");
  if (tum || t.header.empty()) return l;
  const std::vector<std::string> f = SplitFields(t.header);
  int at[4] = {-1, -1, -1, -1};  // the columns (0-based, the stamp is 0) the header names w, x, y, z
  for (size_t k = 0; k < f.size(); ++k) {
    const char comp = QuaternionComponent(f[k]);
    const int i = comp ? static_cast<int>(std::string("wxyz").find(comp)) : -1;
    if (i >= 0 && at[i] < 0) at[i] = static_cast<int>(k);
  }
  if (at[0] < 0 || at[1] < 0 || at[2] < 0 || at[3] < 0) return l;  // the header does not name it
  const bool wxyz = at[1] == at[0] + 1 && at[2] == at[0] + 2 && at[3] == at[0] + 3;
  const bool xyzw = at[2] == at[1] + 1 && at[3] == at[1] + 2 && at[0] == at[1] + 3;
  const int first = static_cast<int>(l.q_at) + 1;
  if ((!wxyz && !xyzw) || (wxyz ? at[0] : at[1]) != first) {
    Fail(t.file, t.header_line,
         "the header names the quaternion q_w, q_x, q_y, q_z at columns " + std::to_string(at[0] + 1) + ", " +
             std::to_string(at[1] + 1) + ", " + std::to_string(at[2] + 1) + ", " + std::to_string(at[3] + 1) +
             "; the " + std::to_string(columns) + "-column layout (" + l.name + ") has it at columns " +
             std::to_string(first + 1) + " to " + std::to_string(first + 4) +
             ", in the order w, x, y, z or x, y, z, w");
  }
  l.w_last = xyzw;
  return l;
}

// Absolute [s] of an integer-ns stamp, without the rounding of 1e-9 * (a ~1e18 integer).
double AbsoluteSeconds(int64_t t_ns) {
  return static_cast<double>(t_ns / 1000000000) + static_cast<double>(t_ns % 1000000000) * 1e-9;
}

// Orientation rows in layout `l`; t_s relative to epoch_ns when given, else absolute.
void AttitudeFromRows(const Stamped& rows, const Layout& l, const std::optional<int64_t>& epoch_ns,
                      RecordedAttitude* a) {
  a->layout = l.name;
  a->t_ns = rows.t_ns;
  a->line = rows.line;
  const size_t q_at = l.q_at;
  for (size_t r = 0; r < rows.values.size(); ++r) {
    const auto& v = rows.values[r];
    if (rows.t_ns.empty())
      a->t_s.push_back(rows.t_s[r]);
    else if (epoch_ns)
      a->t_s.push_back(static_cast<double>(rows.t_ns[r] - *epoch_ns) * 1e-9);
    else
      a->t_s.push_back(AbsoluteSeconds(rows.t_ns[r]));
    a->R_w_m.push_back(QuaternionRow(v, q_at, l.w_last, a->file, rows.line[r]));
    if (l.position) a->p_w_m.emplace_back(v[0], v[1], v[2]);
    if (l.cov) {
      Eigen::Matrix3d P;
      P << v[q_at + 4], v[q_at + 5], v[q_at + 6], v[q_at + 5], v[q_at + 7], v[q_at + 8], v[q_at + 6], v[q_at + 8],
          v[q_at + 9];
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(P);
      if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all())
        Fail(a->file, rows.line[r], "covariance is not positive definite");
      a->cov.push_back(P);
    }
  }
}

}  // namespace

std::string Describe(const SampleCounts& c) {
  std::ostringstream os;
  os << c.rows << " rows";
  if (c.nan_rows) os << ", " << c.nan_rows << " non-finite dropped";
  if (c.duplicates) os << ", " << c.duplicates << " duplicate stamps dropped";
  if (c.non_monotonic) os << ", " << c.non_monotonic << " non-monotonic stamps dropped";
  if (c.wraps)
    os << ", the clock wrapped " << (c.wraps == 1 ? std::string("once") : std::to_string(c.wraps) + " times")
       << " (unwrapped)";
  if (c.gaps) {
    os << ", " << c.gaps << (c.gaps == 1 ? " gap (" : " gaps (") << c.missing
       << (c.missing == 1 ? " sample" : " samples") << " missing, longest " << Num(c.max_interval_s) << " s)";
  } else {
    os << ", no gap (longest interval " << Num(c.max_interval_s) << " s)";
  }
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
  RowRule rule;
  for (size_t k = 4; k <= 16; ++k) rule.columns.push_back(k);
  rule.unit = TimeUnit::kDetect;
  rule.max_rate_hz = 2e4;
  const Stamped rows = ParseRows(t, rule, counts);
  RateLog log;
  for (size_t r = 0; r < rows.values.size(); ++r) {
    log.t_s.push_back(rows.t_ns.empty() ? rows.t_s[r] : AbsoluteSeconds(rows.t_ns[r]));
    log.w.emplace_back(rows.values[r][0], rows.values[r][1], rows.values[r][2]);
  }
  CheckRateUnits(log, path);
  return log;
}

RecordedAttitude ReadAttitudeCsv(const std::string& path, const AttitudeReadOptions& options) {
  // A source folder DIR or DIR/data.csv: the sensor.yaml beside it, the folder's name as source.
  fs::path file = path, yaml;
  RecordedAttitude a;
  a.source = file.filename().string();
  if (fs::is_directory(file)) {
    const fs::path folder = file.filename().empty() ? file.parent_path() : file;
    file = folder / "data.csv";
    yaml = folder / "sensor.yaml";
    a.source = fs::absolute(folder).lexically_normal().filename().string();
    if (!fs::exists(file)) {
      throw std::runtime_error(file.string() + ": missing (" + path +
                               " is a folder: a source folder such as "
                               "mav0/attitude0 holds data.csv)");
    }
  } else if (file.filename() == "data.csv") {
    yaml = file.parent_path() / "sensor.yaml";
    a.source = fs::absolute(file).lexically_normal().parent_path().filename().string();
  }
  a.file = file.string();
  RowRule rule;
  if (!yaml.empty() && fs::exists(yaml)) {
    ReadSourceYaml(yaml.string(), &a);
    rule.rate_hz = a.rate_hz;
    rule.rate_from = yaml.string();
  }
  const std::string text = ReadTextFile(a.file);
  const bool tum = IsWhitespaceSeparated(text);
  const Table t = tum ? SplitWhitespace(text, a.file) : TableOf(ParseCsv(text, a.file, TableCsvOptions()));
  if (tum)
    rule.columns = {8};
  else if (!options.columns.empty())
    rule.columns = options.columns;
  else
    rule.columns = {5, 8, 11, 17};
  rule.unit = options.epoch_ns ? TimeUnit::kNs : tum ? TimeUnit::kSeconds : TimeUnit::kDetect;
  rule.max_rate_hz = 2e3;
  const Stamped rows = ParseRows(t, rule, &a.counts);
  AttitudeFromRows(rows, LayoutOf(t, t.fields[0].size(), tum), options.epoch_ns, &a);
  return a;
}

Recording ReadRecording(const std::string& dir) {
  Recording rec;
  rec.dir = dir;
  const fs::path mav0 = fs::path(dir) / "mav0";
  if (!fs::is_directory(mav0)) throw std::runtime_error(dir + ": no mav0/ folder (EuRoC/ASL layout expected)");
  // IMUs: imu0, imu1, ... until the first missing one; sensor.yaml first (its rate_hz is the
  // nominal period of the sample rule).
  std::vector<Stamped> imu_rows;
  for (int k = 0;; ++k) {
    const fs::path folder = mav0 / ("imu" + std::to_string(k));
    if (!fs::is_directory(folder)) break;
    RecordedImu imu;
    imu.name = "imu" + std::to_string(k);
    imu.file = (folder / "data.csv").string();
    if (!fs::exists(imu.file)) throw std::runtime_error(imu.file + ": missing");
    RowRule rule;
    rule.columns = {4, 7};
    rule.unit = TimeUnit::kNs;
    rule.max_rate_hz = 2e4;
    if (fs::exists(folder / "sensor.yaml")) {
      ReadImuYaml((folder / "sensor.yaml").string(), k == 0, &imu);
      rule.rate_hz = imu.rate_hz;
      rule.rate_from = (folder / "sensor.yaml").string();
    }
    imu_rows.push_back(ParseRows(ReadTable(imu.file), rule, &imu.counts));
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
      imu.rate_hz = 1.0 / (dt.empty() ? 0.0 : core::UpperMedian(dt));
    }
    rec.warnings.insert(rec.warnings.end(), imu.counts.warnings.begin(), imu.counts.warnings.end());
  }
  // Reference: the first source present; ground truth: state_groundtruth_estimate0. Each through
  // the one orientation reader, with its own sensor.yaml.
  struct Source {
    const char* name;
    std::vector<size_t> columns;
  };
  const std::vector<Source> sources = {
      {"attitude0", {5, 11}}, {"vicon0", {8}}, {"state_groundtruth_estimate0", {8, 17}}};
  const auto present = [&](const Source& s) { return fs::exists(mav0 / s.name / "data.csv"); };
  const auto read = [&](const Source& s) {
    AttitudeReadOptions o;
    o.epoch_ns = rec.epoch_ns;
    o.columns = s.columns;
    RecordedAttitude a = ReadAttitudeCsv((mav0 / s.name).string(), o);
    a.source = s.name;
    rec.warnings.insert(rec.warnings.end(), a.counts.warnings.begin(), a.counts.warnings.end());
    return a;
  };
  for (const Source& s : sources) {
    if (!present(s)) continue;
    rec.reference = read(s);
    break;
  }
  const Source& truth = sources.back();
  if (present(truth)) rec.ground_truth = rec.reference.source == truth.name ? rec.reference : read(truth);
  return rec;
}

}  // namespace bacsim::data
