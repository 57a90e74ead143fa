#include "bacsim/scenario/scenario.h"
#include "bacsim/core/number_text.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <map>
#include <sstream>
#include <filesystem>
#include <stdexcept>

#include "bacsim/data/data_dir.h"
#include "bacsim/scenario/limits.h"
#include "bacsim/scenario/strict_yaml.h"
#include "bacsim/core/text_io.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/core/so3.h"

namespace bacsim::scenario {

namespace {

using core::Mat3;
using core::Vec3;
constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------------
// One list of key -> field bindings per section, walked by a Reader (strict parse onto the
// current values) or a Writer (resolved YAML). A field added to a struct needs one line here.

enum class Check { kAny, kNonNegative, kPositive };

class Reader {
 public:
  explicit Reader(StrictMap* map) : m_(map) {}
  template <class T>
  void operator()(const char* key, T& value, Check check = Check::kAny) {
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, Vec3>) {
      if (check == Check::kNonNegative) return void(m_->ReadNonNegative(key, &value));
      if (check == Check::kPositive) return void(m_->ReadPositive(key, &value));
    } else if constexpr (std::is_same_v<T, int>) {
      if (check == Check::kPositive) return void(m_->ReadPositive(key, &value));
    }
    m_->Read(key, &value);
  }
  void Choice(const char* key, std::string& value, std::initializer_list<const char*> options) {
    std::string v = value;
    if (!m_->Read(key, &v)) return;
    std::string list;
    for (const char* o : options) {
      if (v == o) {
        value = v;
        return;
      }
      list += std::string(list.empty() ? "" : ", ") + o;
    }
    m_->Fail(key, "must be one of " + list + ", got '" + v + "'");
  }
  // A choice parsed once into its enum value; the names are ToString's of `all`.
  template <class E, size_t N>
  void Enum(const char* key, E& value, const std::array<E, N>& all) {
    std::string v;
    if (!m_->Read(key, &v)) return;
    std::string list;
    for (E e : all) {
      if (v == ToString(e)) {
        value = e;
        return;
      }
      list += std::string(list.empty() ? "" : ", ") + ToString(e);
    }
    m_->Fail(key, "must be one of " + list + ", got '" + v + "'");
  }
  // BAC-2's IMUs, "i,j" (0-based) or "" in the file; each must be one of the n_imus IMUs read so
  // far (the rig of this file or its base).
  void Bac2Imus(const char* key, std::vector<int>& value, int n_imus) {
    std::string v;
    if (!m_->Read(key, &v)) return;
    try {
      value = fusion::ParseBac2Imus(v);
    } catch (const std::invalid_argument& e) {
      m_->Fail(key, e.what());
    }
    for (int i : value)
      if (i >= n_imus)
        m_->Fail(key, "IMU " + std::to_string(i) + " does not exist: the rig has " + std::to_string(n_imus) +
                          " IMUs, imu0..imu" + std::to_string(n_imus - 1) +
                          (n_imus == 2 ? " (with two IMUs BAC itself is BAC-2: give \"\")" : ""));
  }
  template <class F>
  void Section(const char* key, F&& visit) {
    if (!m_->Has(key)) return;
    StrictMap child = m_->Map(key);
    Reader r(&child);
    visit(r);
    child.Finish();
  }
  StrictMap& Map() { return *m_; }

 private:
  StrictMap* m_;
};

// Shortest decimal form that reads back as the same double.
std::string Num(double x) {
  std::string s = core::ExactNumber(x);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // keep it a float in YAML
  return s;
}

class Writer {
 public:
  explicit Writer(YAML::Emitter* e) : e_(*e) {}
  template <class T>
  void operator()(const char* key, const T& value, Check = Check::kAny) {
    e_ << YAML::Key << key << YAML::Value;
    Emit(value);
  }
  void Choice(const char* key, const std::string& value, std::initializer_list<const char*>) { (*this)(key, value); }
  template <class E, size_t N>
  void Enum(const char* key, const E& value, const std::array<E, N>&) {
    (*this)(key, std::string(ToString(value)));
  }
  void Bac2Imus(const char* key, const std::vector<int>& value, int) { (*this)(key, fusion::Bac2ImusToString(value)); }
  template <class F>
  void Section(const char* key, F&& visit) {
    e_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    visit(*this);
    e_ << YAML::EndMap;
  }
  void Emit(double x) { e_ << Num(x); }
  void Emit(int x) { e_ << x; }
  void Emit(bool x) { e_ << x; }
  void Emit(std::uint64_t x) { e_ << x; }
  void Emit(const std::string& s) { e_ << YAML::DoubleQuoted << s; }
  void Emit(const Vec3& v) {
    if (v.x() == v.y() && v.y() == v.z()) return Emit(v.x());
    e_ << YAML::Flow << YAML::BeginSeq << Num(v.x()) << Num(v.y()) << Num(v.z()) << YAML::EndSeq;
  }
  void Emit(const Mat3& M) {
    e_ << YAML::Flow << YAML::BeginSeq;
    for (int r = 0; r < 3; ++r)
      e_ << YAML::Flow << YAML::BeginSeq << Num(M(r, 0)) << Num(M(r, 1)) << Num(M(r, 2)) << YAML::EndSeq;
    e_ << YAML::EndSeq;
  }
  YAML::Emitter& Out() { return e_; }

 private:
  YAML::Emitter& e_;
};

// Section bindings. V is Reader or Writer; S the (const for Writer) struct.

template <class V, class S>
void VisitMotion(V& v, S& m) {
  v.Choice("kind", m.kind, {"handheld", "calibration", "static"});
  v("rate_rms_dps", m.rate_rms_dps, Check::kNonNegative);
  v("bandwidth_hz", m.bandwidth_hz, Check::kPositive);
  v("max_tilt_deg", m.max_tilt_deg, Check::kNonNegative);
  v("translation_rms_m", m.translation_rms_m, Check::kNonNegative);
  v("pivot_fraction", m.pivot_fraction, Check::kNonNegative);
}

template <class V, class S>
void VisitCamera(V& v, S& c) {
  v("rate_hz", c.rate_hz, Check::kPositive);
  v("width_px", c.width_px, Check::kPositive);
  v("height_px", c.height_px, Check::kPositive);
  v("fovy_deg", c.fovy_deg, Check::kPositive);
  v("pixel_noise_sigma", c.pixel_noise_sigma, Check::kNonNegative);
  v("motion_blur_s", c.motion_blur_s, Check::kNonNegative);
  v("time_offset_s", c.time_offset_s);
  v("render", c.render);
  v("synthetic_noise_deg", c.synthetic_noise_deg, Check::kNonNegative);
  v("tracking", c.tracking);
}

template <class V, class S>
void VisitScreen(V& v, S& s) {
  v("distance_m", s.distance_m, Check::kPositive);
  v("tag_size_m", s.tag_size_m, Check::kPositive);
  v("rows", s.rows, Check::kPositive);
  v("cols", s.cols, Check::kPositive);
  v("gap_m", s.gap_m, Check::kNonNegative);
  v("margin_m", s.margin_m, Check::kNonNegative);
}

template <class V, class S>
void VisitProtocol(V& v, S& p, int n_imus) {
  v("tracks", p.tracks, Check::kPositive);
  v("aided_s", p.aided_s, Check::kPositive);
  v("open_loop_s", p.open_loop_s, Check::kPositive);
  v("calibration_s", p.calibration_s, Check::kPositive);
  v("bac_window", p.bac_window, Check::kPositive);
  v("max_condition", p.max_condition, Check::kPositive);
  v.Enum("criterion", p.criterion, fusion::kBacCriteria);
  v.Enum("score_against", p.score_against, fusion::kScoreAgainsts);
  v.Bac2Imus("bac2_imus", p.bac2_imus, n_imus);
  v.Enum("stage_a", p.stage_a, kStageAs);
  v.Enum("rate_hold", p.rate_hold, fusion::kRateHolds);
  v.Enum("reference_weighting", p.reference_weighting, fusion::kReferenceWeightings);
}

template <class V, class S>
void VisitGaussMarkov(V& v, S& g) {
  v("sigma", g.sigma, Check::kNonNegative);
  v("tau_s", g.tau_s, Check::kPositive);
}

template <class V, class S>
void VisitRegime(V& v, S& r) {
  v("sigma", r.sigma, Check::kNonNegative);
  v("mean_dwell_s", r.mean_dwell_s, Check::kPositive);
}

template <class V, class S>
void VisitTemperature(V& v, S& t) {
  v("t0_degc", t.t0_degc);
  v("ramp_degc_per_s", t.ramp_degc_per_s);
  v("amplitude_degc", t.amplitude_degc);
  v("period_s", t.period_s, Check::kPositive);
  v("phase_rad", t.phase_rad);
  v("reference_degc", t.reference_degc);
}

// The error terms of one IMU except C (scale_error / cross_axis / C), the preset and the schedule,
// which need more than a binding.
template <class V, class S>
void VisitImuErrors(V& v, S& p) {
  v("gyroscope_noise_density", p.gyroscope_noise_density, Check::kNonNegative);
  v("gyroscope_random_walk", p.gyroscope_random_walk, Check::kNonNegative);
  v.Section("bias_gm", [&](V& s) { VisitGaussMarkov(s, p.bias_gm); });
  v("gyroscope_bias", p.gyroscope_bias);
  v("turn_on_bias", p.turn_on_bias, Check::kNonNegative);
  v("allow_full_c", p.allow_full_c);
  v("scale_nonlinearity", p.scale_nonlinearity);
  v("g_sensitivity", p.g_sensitivity);
  v("bias_temp_coeff", p.bias_temp_coeff);
  v("scale_temp_coeff", p.scale_temp_coeff);
  v.Section("temperature", [&](V& s) { VisitTemperature(s, p.temperature); });
  v("quantisation_lsb", p.quantisation_lsb, Check::kNonNegative);
  v("saturation_range", p.saturation_range, Check::kNonNegative);
  v.Section("bias_drift", [&](V& s) { VisitGaussMarkov(s, p.bias_drift); });
  v.Section("scale_drift", [&](V& s) { VisitGaussMarkov(s, p.scale_drift); });
  v.Section("bias_regime", [&](V& s) { VisitRegime(s, p.bias_regime); });
  v.Section("scale_regime", [&](V& s) { VisitRegime(s, p.scale_regime); });
  v("accelerometer_noise_density", p.accel.noise_density, Check::kNonNegative);
  v("accelerometer_random_walk", p.accel.random_walk, Check::kNonNegative);
  v("accelerometer_bias", p.accel.bias);
  v("accelerometer_turn_on_bias", p.accel.turn_on_bias, Check::kNonNegative);
  v("accelerometer_C", p.accel.C);
}

// ---------------------------------------------------------------------------------------------
// Reading.

// Line of a dotted term ("bias_gm.tau_s", "schedule[1].t_s") inside an IMU's map, or the map's.
int LineOfTerm(const YAML::Node& imu, const std::string& term) {
  YAML::Node n = imu;
  int line = imu.Mark().line + 1;
  std::stringstream ss(term);
  std::string part;
  while (std::getline(ss, part, '.')) {
    int index = -1;
    const size_t br = part.find('[');
    if (br != std::string::npos) {
      index = std::stoi(part.substr(br + 1));
      part = part.substr(0, br);
    }
    if (!n.IsMap()) break;
    bool found = false;
    for (const auto& kv : n)
      if (kv.first.Scalar() == part) {
        line = kv.first.Mark().line + 1;
        n = kv.second;
        found = true;
        break;
      }
    if (!found) break;
    if (index >= 0) {
      if (!n.IsSequence() || index >= static_cast<int>(n.size())) break;
      n = n[index];
      line = n.Mark().line + 1;
    }
  }
  return line;
}

// Error terms of one IMU map (an entry of `imus` or `imu_defaults`) applied onto *p. A `preset`
// key first replaces every error term by the preset's, then the other keys override.
void ReadImuErrors(StrictMap& m, noise::ImuErrorParams* p) {
  std::string preset;
  if (m.Read("preset", &preset)) {
    try {
      *p = noise::Preset(preset);
    } catch (const std::invalid_argument& e) {
      m.Fail("preset", e.what());
    }
  }
  Reader r(&m);
  VisitImuErrors(r, *p);

  // C: the matrix itself, or built from the sensor-side scale errors and cross-axis couplings.
  const bool has_c = m.Has("C");
  const bool has_parts = m.Has("scale_error") || m.Has("cross_axis");
  if (has_c && has_parts) m.Fail("C", "give either C or scale_error/cross_axis, not both");
  if (has_c) m.Read("C", &p->C);
  if (has_parts) {
    Vec3 scale = Vec3::Zero(), cross = Vec3::Zero();
    m.Read("scale_error", &scale);
    m.Read("cross_axis", &cross);
    for (int a = 0; a < 3; ++a)
      if (!(scale[a] > -1.0)) m.Fail("scale_error", "must be > -1 on every axis");
    p->C = noise::CFromScaleAndCrossAxis(scale, cross);
  }

  if (m.Has("schedule")) {
    p->schedule.clear();
    for (StrictMap& step : m.MapList("schedule")) {
      noise::ScheduleStep s;
      step.Read("t_s", &s.t_s);
      step.Read("bias", &s.bias);
      step.Read("scale", &s.scale);
      step.Finish();
      p->schedule.push_back(s);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Constraints between fields and upper bounds (limits.h), checked on the scenario as read so far
// (a base and what overrides it) so that nothing fails after the work has started. Errors name
// the file and the line of the key in this file (of its section, or of the top, when the value
// came from a base).

// A number in an error message: whole numbers in full, others in %g form.
std::string Fmt(double x) {
  return std::isfinite(x) && x == std::floor(x) && std::abs(x) < 1e15 ? core::ReadableNumber(x, 15)
                                                                      : core::ReadableNumber(x);
}

class Constraints {
 public:
  Constraints(const YAML::Node& root, std::string file) : root_(root), file_(std::move(file)) {}
  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    std::ostringstream os;
    os << file_ << ":" << LineOfTerm(root_, path) << ": '" << path << "': " << what;
    throw std::invalid_argument(os.str());
  }
  void AtMost(const std::string& path, double value, double max, const std::string& why) const {
    if (!(value <= max)) Fail(path, "must be <= " + Fmt(max) + " (" + why + "), got " + Fmt(value));
  }
  void AtLeast(const std::string& path, double value, double min, const std::string& why) const {
    if (!(value >= min)) Fail(path, "must be >= " + Fmt(min) + " (" + why + "), got " + Fmt(value));
  }

 private:
  YAML::Node root_;
  std::string file_;
};

bool ValidImuName(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

void CheckMotion(const Constraints& k, const std::string& sec, const sim::MotionParams& m, double imu_rate_hz) {
  if (!(m.max_tilt_deg > 0.0 && m.max_tilt_deg < 90.0))
    k.Fail(sec + ".max_tilt_deg", "must be in (0, 90) deg, got " + Fmt(m.max_tilt_deg));
  if (!(m.pivot_fraction >= 0.0 && m.pivot_fraction <= 1.0))
    k.Fail(sec + ".pivot_fraction",
           "must be in [0, 1] (0: about the camera, 1: about the screen), got " + Fmt(m.pivot_fraction));
  k.AtMost(sec + ".bandwidth_hz", m.bandwidth_hz, 0.25 * imu_rate_hz,
           "a quarter of imu_rate_hz: the motion must be sampled well by the IMUs");
  k.AtMost(sec + ".rate_rms_dps", m.rate_rms_dps, 1000.0, "hand-held motion; gyros saturate at 2000 deg/s");
  k.AtMost(sec + ".translation_rms_m", m.translation_rms_m, 0.2, "hand-held motion near the screen");
}

void CheckImuErrors(const Constraints& k, const std::string& at, const noise::ImuErrorParams& e) {
  const auto dwell = [&](const std::string& key, const Vec3& v) {
    for (int a = 0; a < 3; ++a)
      k.AtLeast(at + "." + key, v[a], limits::kMinDwellS,
                "a shorter dwell is white noise, and a switch per sample exceeds the time budget");
  };
  dwell("bias_regime.mean_dwell_s", e.bias_regime.mean_dwell_s);
  dwell("scale_regime.mean_dwell_s", e.scale_regime.mean_dwell_s);
  k.AtMost(at + ".schedule", static_cast<double>(e.schedule.size()), 10000.0, "steps per IMU");
  try {
    fusion::CheckPlausibleC(e.C, "");
  } catch (const std::invalid_argument& ex) {
    std::string what = ex.what();
    if (!what.empty() && what[0] == ' ') what.erase(0, 1);
    k.Fail(at + ".C", what);
  }
}

void CheckScenario(const Scenario& sc, const YAML::Node& root, const std::string& file) {
  using namespace limits;
  const Constraints k(root, file);
  k.AtMost("imu_rate_hz", sc.imu_rate_hz, kMaxImuRateHz, "the fastest MEMS gyro output rate");
  k.AtMost("imus", static_cast<double>(sc.imus.size()), kMaxImus, "IMUs the rig model holds");
  for (size_t i = 0; i < sc.imus.size(); ++i) {
    const ScenarioImu& imu = sc.imus[i];
    const std::string at = "imus[" + std::to_string(i) + "]";
    if (!ValidImuName(imu.name)) k.Fail(at + ".name", "must be letters, digits, '_' or '-', got '" + imu.name + "'");
    k.AtMost(at + ".position_m", imu.position_m.norm(), 1.0, "distance from the camera on a hand-held rig [m]");
    CheckImuErrors(k, at, imu.errors);
  }
  CheckMotion(k, "motion", sc.motion, sc.imu_rate_hz);
  CheckMotion(k, "calibration_motion", sc.calibration_motion, sc.imu_rate_hz);

  const sim::CameraParams& c = sc.camera;
  k.AtMost("camera.rate_hz", c.rate_hz, std::min(kMaxCameraRateHz, sc.imu_rate_hz),
           "a machine-vision camera, and no faster than the IMUs");
  for (const auto& [key, px] :
       {std::pair<const char*, int>{"camera.width_px", c.width_px}, {"camera.height_px", c.height_px}}) {
    k.AtLeast(key, px, 16, "the smallest image the tag detector works on");
    k.AtMost(key, px, kMaxImagePx, "an 8192 x 8192 px frame is 256 MB");
  }
  if (!(c.fovy_deg > 1.0 && c.fovy_deg < 170.0))
    k.Fail("camera.fovy_deg", "must be in (1, 170) deg, got " + Fmt(c.fovy_deg));
  k.AtMost("camera.synthetic_noise_deg", c.synthetic_noise_deg, 10.0, "a reference worse than that is not one");
  k.AtMost("camera.pixel_noise_sigma", c.pixel_noise_sigma, 255.0, "grey levels 0-255");
  k.AtMost("camera.motion_blur_s", c.motion_blur_s, 1.0 / c.rate_hz, "an exposure fits in a frame period");
  k.AtMost("camera.time_offset_s", std::abs(c.time_offset_s), 1.0, "camera-IMU offset [s], absolute");
  const sim::ScreenParams& s = sc.screen;
  k.AtMost("screen.rows", static_cast<double>(s.rows) * s.cols, 587.0, "rows x cols tags of the tag36h11 family");
  k.AtMost("screen.distance_m", s.distance_m, 10.0, "a screen seen by a hand-held camera [m]");

  const Protocol& p = sc.protocol;
  k.AtMost("protocol.tracks", p.tracks, kMaxTracks, "a day of CPU at ~1 s per track");
  for (const auto& [key, v] : {std::pair<const char*, double>{"protocol.aided_s", p.aided_s},
                               {"protocol.open_loop_s", p.open_loop_s},
                               {"protocol.calibration_s", p.calibration_s}})
    k.AtMost(key, v, kMaxTrackSeconds, "simulated seconds per track");
  k.AtMost("protocol.open_loop_s", p.aided_s + p.open_loop_s, kMaxTrackSeconds,
           "aided_s + open_loop_s, simulated seconds per track");
  const double samples = sc.imu_rate_hz * std::max(p.aided_s + p.open_loop_s, p.calibration_s);
  if (!(samples <= kMaxSamplesPerTrack)) {
    k.Fail("imu_rate_hz", "imu_rate_hz x track length = " + Fmt(samples) + " samples per track, more than " +
                              Fmt(kMaxSamplesPerTrack) + " (the memory budget of a track, ~2 GB)");
  }
  k.AtLeast("protocol.open_loop_s", p.open_loop_s, kHorizonStepS, "one step of the scored horizon grid");
  // Stage B needs references; BAC's window counts aided references, the first frame excluded
  // (it may precede the first IMU sample once the time offset is applied).
  const double aided_frames = std::floor(p.aided_s * c.rate_hz);
  k.AtLeast("protocol.aided_s", aided_frames, 10.0, "aided_s x camera.rate_hz: stage B needs 10 references");
  k.AtLeast("protocol.calibration_s", std::floor(p.calibration_s * c.rate_hz), 10.0,
            "calibration_s x camera.rate_hz: stage A needs 10 references");
  const std::string window_problem =
      fusion::BacWindowProblem(p.bac_window, fusion::GuaranteedAidedReferences(p.aided_s, c.rate_hz));
  if (!window_problem.empty()) k.Fail("protocol.bac_window", window_problem);
  if (!(p.max_condition > 1.0))
    k.Fail("protocol.max_condition",
           "must be > 1 (the condition number of a composition is >= 1), got " + Fmt(p.max_condition));
}

struct ReadContext {
  std::vector<std::string> chain;  // files being read (cycle guard)
};

void ReadScenarioFile(const std::string& path, Scenario* sc, ReadContext* ctx);

std::string DirOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

// Entry i of 'imus': imu_defaults, or the base scenario's IMU it names (base_imu), with its own
// keys over them; checked against the IMUs read before it.
ScenarioImu ReadImuEntry(StrictMap& m, size_t i, const std::string& file, const noise::ImuErrorParams& defaults,
                         const std::vector<ScenarioImu>& base_imus, const std::vector<ScenarioImu>& imus) {
  ScenarioImu imu;
  imu.errors = defaults;
  std::string from;
  if (m.Read("base_imu", &from)) {
    bool found = false;
    for (const auto& b : base_imus)
      if (b.name == from) {
        imu = b;
        found = true;
      }
    if (!found) m.Fail("base_imu", "no IMU named '" + from + "' in the base scenario");
  }
  if (imu.name.empty()) imu.name = "imu" + std::to_string(i);
  m.Read("name", &imu.name);
  m.Read("mounting_rpy_deg", &imu.mounting_rpy_deg);
  m.Read("position_m", &imu.position_m);
  ReadImuErrors(m, &imu.errors);
  m.Finish();
  if (imu.name.empty()) m.Fail("name", "must not be empty");
  for (const auto& other : imus)
    if (other.name == imu.name) m.Fail("name", "repeats the IMU name '" + imu.name + "'");
  try {
    noise::Validate(imu.errors, imu.name);
  } catch (const noise::ParamError& e) {
    std::ostringstream os;
    os << file << ":" << LineOfTerm(m.Yaml(), e.term()) << ": '" << m.Path(e.term()) << "': " << e.what();
    throw std::invalid_argument(os.str());
  }
  return imu;
}

// imu_defaults and the 'imus' list into sc->imus (a file without 'imus' keeps its base's).
void ReadImus(StrictMap& top, const std::string& file, Scenario* sc) {
  const std::vector<ScenarioImu> base_imus = sc->imus;
  noise::ImuErrorParams defaults;
  const bool has_defaults = top.Has("imu_defaults");
  if (has_defaults) {
    StrictMap d = top.Map("imu_defaults");
    ReadImuErrors(d, &defaults);
    d.Finish();
  }
  if (top.Has("imus")) {
    std::vector<ScenarioImu> imus;
    std::vector<StrictMap> entries = top.MapList("imus");
    if (entries.empty()) top.Fail("imus", "needs at least one IMU");
    for (size_t i = 0; i < entries.size(); ++i)
      imus.push_back(ReadImuEntry(entries[i], i, file, defaults, base_imus, imus));
    sc->imus = imus;
  } else if (has_defaults) {
    top.Fail("imu_defaults", "applies to the imus of the same file, but it has no 'imus'");
  }
  if (sc->imus.empty()) top.Fail("imus", "missing required section (a list of at least one IMU)");
}

void ReadScenarioNode(const YAML::Node& root, const std::string& file, const std::string& base_dir, Scenario* sc,
                      ReadContext* ctx) {
  if (!root || root.IsNull()) throw std::invalid_argument(file + ":1: the scenario is empty");
  StrictMap top(root, file, "");

  std::string base;
  if (top.Read("base", &base)) {
    const std::string base_path = (!base.empty() && base[0] == '/') ? base : base_dir + "/" + base;
    try {
      ReadScenarioFile(base_path, sc, ctx);
    } catch (const std::invalid_argument& e) {
      top.Fail("base", std::string("in the base scenario: ") + e.what());
    } catch (const std::runtime_error& e) {
      top.Fail("base", e.what());
    }
  }

  top.Read("name", &sc->name);
  top.Read("description", &sc->description);
  top.Read("seed", &sc->seed);
  top.ReadPositive("imu_rate_hz", &sc->imu_rate_hz);
  ReadImus(top, file, sc);

  Reader r(&top);
  r.Section("motion", [&](Reader& s) { VisitMotion(s, sc->motion); });
  r.Section("calibration_motion", [&](Reader& s) { VisitMotion(s, sc->calibration_motion); });
  r.Section("camera", [&](Reader& s) { VisitCamera(s, sc->camera); });
  r.Section("screen", [&](Reader& s) { VisitScreen(s, sc->screen); });
  r.Section("protocol", [&](Reader& s) { VisitProtocol(s, sc->protocol, static_cast<int>(sc->imus.size())); });
  top.Finish();
  CheckScenario(*sc, root, file);
}

YAML::Node LoadYaml(const std::string& text, const std::string& file) {
  // A scenario is UTF-8 text (YAML's encoding): its name, description and IMU names go into
  // run.json, summary.json and the report, which a byte that is not UTF-8 would make invalid.
  const size_t bad = core::InvalidUtf8At(text);
  if (bad != std::string::npos) {
    const size_t line_start = text.rfind('\n', bad == 0 ? 0 : bad - 1);
    const size_t column = bad - (line_start == std::string::npos ? 0 : line_start + 1) + 1;
    char byte[8];
    std::snprintf(byte, sizeof byte, "0x%02x", static_cast<unsigned char>(text[bad]));
    std::ostringstream os;
    os << file << ":" << 1 + std::count(text.begin(), text.begin() + static_cast<long>(bad), '\n')
       << ": not UTF-8 text (byte " << byte << " in column " << column << "); a scenario is UTF-8";
    throw std::invalid_argument(os.str());
  }
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    std::ostringstream os;
    os << file << ":" << e.mark.line + 1 << ": YAML syntax error: " << e.msg;
    throw std::invalid_argument(os.str());
  }
}

void ReadScenarioFile(const std::string& path, Scenario* sc, ReadContext* ctx) {
  for (const auto& f : ctx->chain)
    if (f == path) throw std::invalid_argument(path + ": scenario includes itself through 'base'");
  if (ctx->chain.size() > static_cast<size_t>(limits::kMaxBaseChain))
    throw std::invalid_argument(path + ": 'base' chain too deep");
  const std::string text = core::ReadTextFile(path, limits::kMaxScenarioFileBytes);
  ctx->chain.push_back(path);
  ReadScenarioNode(LoadYaml(text, path), path, DirOf(path), sc, ctx);
  ctx->chain.pop_back();
}

}  // namespace

Mat3 ScenarioImu::R_m_i() const {
  const Vec3 a = mounting_rpy_deg * (kPi / 180.0);
  return core::Rz(a.z()) * core::Ry(a.y()) * core::Rx(a.x());
}

fusion::GyroCalibration ScenarioImu::TrueCalibration() const {
  fusion::GyroCalibration c;
  c.C = errors.C;
  c.R_m_i = R_m_i();
  return c;
}

sim::MotionParams Scenario::DefaultCalibrationMotion() {
  sim::MotionParams m;
  m.kind = "calibration";
  return m;
}

Scenario LoadScenario(const std::string& path) {
  Scenario sc;
  ReadContext ctx;
  ReadScenarioFile(path, &sc, &ctx);
  sc.source_file = path;
  return sc;
}

Scenario ParseScenario(const std::string& yaml_text, const std::string& file, const std::string& base_dir) {
  Scenario sc;
  ReadContext ctx;
  ReadScenarioNode(LoadYaml(yaml_text, file), file, base_dir, &sc, &ctx);
  sc.source_file = file;
  return sc;
}

std::string ResolvedScenarioYaml(const Scenario& sc) {
  YAML::Emitter e;
  Writer w(&e);
  e << YAML::BeginMap;
  w("name", sc.name);
  w("description", sc.description);
  w("seed", sc.seed);
  w("imu_rate_hz", sc.imu_rate_hz);
  e << YAML::Key << "imus" << YAML::Value << YAML::BeginSeq;
  for (const ScenarioImu& imu : sc.imus) {
    e << YAML::BeginMap;
    w("name", imu.name);
    w("mounting_rpy_deg", imu.mounting_rpy_deg);
    w("position_m", imu.position_m);
    VisitImuErrors(w, imu.errors);
    w("C", imu.errors.C);
    e << YAML::Key << "schedule" << YAML::Value;
    if (imu.errors.schedule.empty()) e << YAML::Flow;
    e << YAML::BeginSeq;
    for (const noise::ScheduleStep& s : imu.errors.schedule) {
      e << YAML::Flow << YAML::BeginMap;
      w("t_s", s.t_s);
      w("bias", s.bias);
      w("scale", s.scale);
      e << YAML::EndMap;
    }
    e << YAML::EndSeq << YAML::EndMap;
  }
  e << YAML::EndSeq;
  w.Section("motion", [&](Writer& s) { VisitMotion(s, sc.motion); });
  w.Section("calibration_motion", [&](Writer& s) { VisitMotion(s, sc.calibration_motion); });
  w.Section("camera", [&](Writer& s) { VisitCamera(s, sc.camera); });
  w.Section("screen", [&](Writer& s) { VisitScreen(s, sc.screen); });
  w.Section("protocol", [&](Writer& s) { VisitProtocol(s, sc.protocol, static_cast<int>(sc.imus.size())); });
  e << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("ResolvedScenarioYaml: " + e.GetLastError());
  return std::string("# Resolved scenario: every default filled in.\n") + e.c_str() + "\n";
}

void WriteResolvedScenario(const Scenario& scenario, const std::string& path) {
  core::WriteAtomically(path, ResolvedScenarioYaml(scenario));
}

std::string ScenarioDir() {
  const std::string data = data::FindDataDir("scenarios");
  return data.empty() ? "" : data + "/scenarios";
}

namespace {
// Whether a file of that name exists, of any kind (stat only: opening a FIFO would block; what it
// is, is ReadTextFile's check).
bool Exists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(std::filesystem::symlink_status(path, ec));
}
}  // namespace

std::string FindScenarioFile(const std::string& name_or_path) {
  if (Exists(name_or_path)) return name_or_path;
  std::string looked;
  const std::string data = data::FindDataDir("scenarios", &looked);
  if (data.empty())
    throw std::invalid_argument("no scenario '" + name_or_path +
                                "': no such file, and no shipped scenarios found (looked for " + looked +
                                "; set BACSIM_DATA_DIR to a folder holding scenarios/)");
  const std::string shipped = data + "/scenarios/" + name_or_path + ".yaml";
  if (Exists(shipped)) return shipped;
  throw std::invalid_argument("no scenario '" + name_or_path + "' (tried '" + name_or_path + "' and '" + shipped +
                              "')");
}

}  // namespace bacsim::scenario
